"""Sequential QP for (7.6), one solver per row of the QP backend table: ``sqp-<backend>``.

Linearising k_t(f) around the current forces f_k makes the weighted stiffness error of (7.6)
((7.9), W element-wise: errata 6) affine in f, so each iteration solves the convex QP
min 0.5 ||e_k + J_k (f - f_k)||^2 (J_k = de/df from the symbolic definition, CasADi, built once
per model) with the exact torque P(q)^T f = tau_des (errata 1) and the force bounds; by default
(``hessian=convexified``) the QP adds the positive semidefinite part of the curvature the
linearisation drops (S = sum_j e_j d^2e_j/df^2, from k_t''), without which (``gauss-newton``)
steps overshoot where J^T J is nearly singular (the thumb's base tendons) and convergence
crawls; a tiny Levenberg-Marquardt term (``damping``) keeps it strictly convex. The QP answer is
repaired to exact feasibility, the first step (from the warm start or the mid-range forces,
which need not be feasible) is taken whole, and later steps are cut by an Armijo line search on
the true (7.6) objective until the QP predicts a relative decrease below ``tol``. Each backend's
QP object is built in ``__init__`` and reused across iterations and requests (proxsuite updated
in place, Clarabel updated in place, cvxpy DPP-compiled once; qpsolvers
rebuilds inside each call, warm-started where the backend takes ``initvals``). Guaranteed: a
``solved`` answer has the torque to 1e-9 Nm and the forces in bounds exactly (checked on the
returned forces) and is a KKT point of (7.6) to ``tol`` (a fixed point of the QP is one). Not
guaranteed: the global optimum ((7.6) is not convex; it looks unimodal on awiwi-index), a
bounded number of operations (``max_iter``, then ``iteration_limit``), the max-norm (7.10)
(refused; see ``lp-maxnorm``). Measured on 500 seeded random awiwi-index requests: every backend
reached IPOPT's objective within 1e-4 relative, or 1e-9 absolute where the optimum is 0, on all
500. Known limitations: ``sqp-quadprog`` fails ("QP failed") on QPs with degenerate active
constraints: of 20 torques at the corners of the force box, 10 on awiwi-index and 4 on
awiwi-thumb, which sqp-daqp and sqp-proxsuite solved; ``sqp-highs`` prints HiGHS's banner once per
process; the first-order backends (osqp, scs) need tolerances near 1e-11 and are the slowest.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from forcedist.feasibility import checked_status, exactly_feasible, midrange_forces, repair
from forcedist.formulations.base import Formulation, StiffnessOptions, numeric_params
from forcedist.model import HandModel
from forcedist.problem import Request, Status
from forcedist.qp import QP_BACKENDS, StiffnessLinearisation, build_qp, model_qp_shape, require_norm
from forcedist.solvers.registry import Output, register
from forcedist.symbolic import pack_params

Hessian = Literal["convexified", "gauss-newton"]


@dataclass(frozen=True)
class SqpOptions:
    #: ``gauss-newton``: the QP's curvature is J^T J alone (k_t linearised); ``convexified``:
    #: plus the positive semidefinite part of the curvature S that the linearisation drops
    hessian: Hessian = "convexified"
    max_iter: int = 50
    #: converged when the QP's predicted decrease is below tol * (objective + 1e-12)
    tol: float = 1e-10
    #: Levenberg-Marquardt weight, relative to the mean diagonal of J^T J
    damping: float = 1e-8
    armijo: float = 1e-4  #: sufficient decrease constant of the line search
    max_backtracks: int = 30

    def __post_init__(self) -> None:
        if self.max_iter < 1 or self.max_backtracks < 0:
            raise ValueError("max_iter must be >= 1 and max_backtracks >= 0")
        if not (self.tol > 0 and self.damping > 0 and 0 < self.armijo < 1):
            raise ValueError("tol and damping must be > 0, armijo in (0, 1)")


class SequentialQp:
    """Sequential QP on (7.6) with the QP backend named by ``backend`` (set per subclass)."""

    backend: str

    def __init__(
        self,
        model: HandModel,
        formulation: Formulation,
        fopts: StiffnessOptions,
        options: SqpOptions,
    ) -> None:
        require_norm(f"sqp-{self.backend}", fopts, "fro")
        self.model, self.options = model, options
        self.lin = StiffnessLinearisation(model, formulation, fopts)
        self.qp = build_qp(self.backend, model_qp_shape(model, model.n * model.n + model.m))

    def proximal_factor(self, J: np.ndarray, S: np.ndarray) -> np.ndarray:
        """L with L^T L = S_+ + mu I: the QP's curvature beyond J^T J (S_+ only when
        ``convexified``), as least-squares rows L (x - f_k)."""
        mu = self.options.damping * np.sum(J * J) / self.model.m
        if self.options.hessian == "gauss-newton":
            return np.sqrt(mu) * np.eye(self.model.m)
        w, V = np.linalg.eigh(S)
        return np.sqrt(np.maximum(w, 0.0) + mu)[:, None] * V.T

    def solve(self, request: Request, warm_start: np.ndarray | None) -> Output:
        model, opts = self.model, self.options
        params = numeric_params(model, request.tau_des, request.K_des, request.q)
        p = pack_params(params)
        P = model.P(request.q)
        A, tau = P.T, request.tau_des
        pinv = model.torque_basis(request.q)[0]
        f = midrange_forces(model, tau, request.q) if warm_start is None else warm_start
        f = np.clip(f, model.f_min, model.f_max)
        feasible = exactly_feasible(model, P, tau, f)
        info: dict[str, Any] = {"backend": self.backend, "backtracks": 0}
        status, k = Status.ITERATION_LIMIT, 0
        while k < opts.max_iter:
            k += 1
            cost, e, J, S = self.lin.linearise(f, p)
            L = self.proximal_factor(J, S)
            x = self.qp.solve(np.vstack([J, L]), np.concatenate([e - J @ f, -L @ f]), A, tau, f)
            x = None if x is None else repair(model, P, tau, x, pinv)
            if x is None:
                info["reason"] = "QP failed" if feasible else "QP failed from the start point"
                status = Status.NUMERICAL_FAILURE
                break
            d = x - f
            if not feasible:  # the first step, from a start that need not be feasible
                f, feasible = x, True
                continue
            model_e, Ld = e + J @ d, L @ d
            predicted = 0.5 * (e @ e - model_e @ model_e - Ld @ Ld)
            if predicted <= opts.tol * (cost + 1e-12):
                status = Status.SOLVED
                break
            slope = (J.T @ e) @ d
            s = 1.0
            for _ in range(opts.max_backtracks + 1):
                trial = np.clip(f + s * d, model.f_min, model.f_max)  # rounding only
                if self.lin.cost(trial, p) <= cost + opts.armijo * s * slope:
                    break
                s *= 0.5
                info["backtracks"] += 1
            else:
                info["reason"] = "line search failed"
                status = Status.NUMERICAL_FAILURE
                break
            f = trial
        info["objective"] = self.lin.cost(f, p)
        return Output(f=f, status=checked_status(model, P, tau, f, status), iterations=k, info=info)


for _backend in QP_BACKENDS.values():
    register(
        f"sqp-{_backend.key}",
        formulations=("7.6",),
        options=SqpOptions,
        summary=f"sequential QP on (7.6) (k_t linearised, line search), {_backend.summary}",
        requires=_backend.requires,
        optimality="local",
    )(type(f"SequentialQp_{_backend.key}", (SequentialQp,), {"backend": _backend.key}))

__all__ = [
    "Hessian",
    "SequentialQp",
    "SqpOptions",
]
