"""The three types every solver shares: a request, a result, and the judge's metrics."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np

from forcedist.errors import FieldError


class Status(StrEnum):
    """What a user can act on."""

    SOLVED = "solved"
    #: the desired torque is outside what the force limits allow: the forces returned are in
    #: bounds with the closest torque (max-abs torque error minimised).
    INFEASIBLE_TORQUE = "infeasible_torque"
    ITERATION_LIMIT = "iteration_limit"
    NUMERICAL_FAILURE = "numerical_failure"
    INVALID_INPUT = "invalid_input"


class Optimality(StrEnum):
    """What a result's optimality for its formulation is known to be (written by
    :class:`forcedist.solve.BoundSolver`, never by the solver's own flag alone)."""

    #: the global optimum, with a lower bound and a gap (``Result.lower_bound``, ``gap``)
    CERTIFIED = "certified"
    #: a stationary point: the first-order conditions checked from the forces ((7.6) with the
    #: Frobenius norm), or the solver's own KKT test (other formulations)
    LOCAL = "local"
    #: not claimed: relaxations, torque-only baselines, fixed-iteration methods, failures
    NONE = "none"


@dataclass(frozen=True, eq=False)
class Request:
    """Desired joint torque ``tau_des`` (n, Nm), desired joint stiffness ``K_des`` (n x n,
    symmetric, Nm/rad) and joint position ``q`` (n, rad; None for the model's nominal one)."""

    tau_des: np.ndarray
    K_des: np.ndarray
    q: np.ndarray | None = None
    id: str = ""

    def validated(self, n: int) -> Request:
        """This request as float arrays, or a :class:`FieldError` naming the bad field."""
        tau = _vector(self.tau_des, n, "tau")
        K = np.asarray(self.K_des, dtype=float) if _is_numeric(self.K_des) else None
        if K is None or K.shape != (n, n):
            raise FieldError("K_des", f"must be a {n} x {n} matrix of numbers")
        if not np.all(np.isfinite(K)):
            raise FieldError("K_des", "must be finite (no NaN or Inf)")
        if not np.allclose(K, K.T, rtol=1e-9, atol=1e-12):
            raise FieldError("K_des", "must be symmetric")
        q = None if self.q is None else _vector(self.q, n, "q")
        return Request(tau_des=tau, K_des=0.5 * (K + K.T), q=q, id=self.id)


def _is_numeric(value: Any) -> bool:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return arr.dtype.kind == "f"


def _vector(value: Any, n: int, name: str) -> np.ndarray:
    if isinstance(value, str | bytes) or not _is_numeric(value):
        raise FieldError(name, f"must be a list of {n} numbers")
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,):
        raise FieldError(name, f"must have {n} entries, got shape {list(arr.shape)}")
    if not np.all(np.isfinite(arr)):
        raise FieldError(name, "must be finite (no NaN or Inf)")
    return arr


@dataclass(frozen=True)
class Metrics:
    """Computed by :func:`forcedist.judge.judge` from the returned forces, for every solver."""

    tau_error: float  #: max |P^T f - tau_des| (Nm)
    bound_violation: float  #: max(f_min - f, f - f_max, 0) (N)
    stiffness_error: float  #: ||K_q(f) - K_des||_F (Nm/rad), (7.9)
    stiffness_error_max: float  #: max |K_q(f) - K_des|_ij (Nm/rad), (7.10)
    stiffness_error_rel: float  #: stiffness_error / ||K_des||_F
    objective: float  #: 0.5 ||W o (K_q(f) - K_des)||_F^2, the (7.6) objective

    def feasible(self, tol: float = 1e-6) -> bool:
        """Exact torque and forces in bounds, to ``tol`` (Nm and N)."""
        return self.tau_error <= tol and self.bound_violation <= tol


@dataclass
class Result:
    """What every solver returns. ``status`` and ``info`` are the solver's own word;
    ``metrics`` is the judge's."""

    f: np.ndarray
    status: Status
    iterations: int = 0
    solve_time_us: float = float("nan")
    info: dict[str, Any] = field(default_factory=dict)
    metrics: Metrics | None = None
    error: str = ""
    optimality: Optimality = Optimality.NONE
    #: a proven lower bound on the optimal objective and objective - lower_bound, where known
    lower_bound: float | None = None
    gap: float | None = None

    @property
    def success(self) -> bool:
        """Solved, with the judge confirming exact torque and forces in bounds (1e-6)."""
        return self.status == Status.SOLVED and self.metrics is not None and self.metrics.feasible()


__all__ = [
    "Metrics",
    "Request",
    "Result",
    "Status",
]
