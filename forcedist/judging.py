"""The one judge: metrics computed from the returned forces, the same way for every solver."""

from __future__ import annotations

import numpy as np

from forcedist.model import HandModel
from forcedist.problem import Metrics, Request

_NAN_METRICS = Metrics(*(float("inf"),) * 6)


def judge(
    model: HandModel, request: Request, f: np.ndarray, weight: np.ndarray | None = None
) -> Metrics:
    """Torque error, bound violation and stiffness errors of forces ``f`` for ``request``.
    ``weight`` is the element-wise weight W of (7.6) used in ``objective`` (all ones if None).

    Examples:
        >>> import numpy as np
        >>> from forcedist import Request, get_model, judge
        >>> model = get_model("awiwi-index")
        >>> request = Request(tau_des=np.zeros(4), K_des=np.eye(4))
        >>> metrics = judge(model, request, np.full(8, 20.0))  # equal forces: no torque
        >>> metrics.tau_error < 1e-12, metrics.bound_violation
        (True, 0.0)
        >>> judge(model, request, np.full(8, 200.0)).bound_violation  # 80 N above f_max
        80.0
    """
    f = np.asarray(f, dtype=float)
    if f.shape != (model.m,) or not np.all(np.isfinite(f)):
        return _NAN_METRICS
    _, tau, K = model.evaluate(f, request.q)
    E = K - request.K_des
    W = np.ones_like(E) if weight is None else weight
    fro = float(np.linalg.norm(E))
    ref = float(np.linalg.norm(request.K_des))
    return Metrics(
        tau_error=float(np.max(np.abs(tau - request.tau_des))),
        bound_violation=float(max(0.0, np.max(model.f_min - f), np.max(f - model.f_max))),
        stiffness_error=fro,
        stiffness_error_max=float(np.max(np.abs(E))),
        stiffness_error_rel=fro / ref if ref > 0 else float("inf") if fro > 0 else 0.0,
        objective=float(0.5 * np.sum((W * E) ** 2)),
    )


__all__ = [
    "judge",
]
