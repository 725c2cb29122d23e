"""Sequential QP (Gauss-Newton) for (7.6), one solver per QP backend: ``sqp-<backend>``.

Method: around the current forces f_k the tendon stiffness is linearised,
k_t(f) ~ k_t(f_k) + k_t'(f_k)(f - f_k), so the weighted stiffness error of (7.6) (Frobenius,
(7.9)) becomes affine in f and its square the convex quadratic 0.5 ||e_k + J_k (f - f_k)||^2,
J_k = de/df from the symbolic definition (CasADi, built once per model). Each iteration solves
that QP with the torque equality P(q)^T f = tau_des (errata 1) and the force bounds as hard
constraints, plus a Levenberg-Marquardt term 0.5 mu ||f - f_k||^2 (mu = ``damping`` times the
mean diagonal of J^T J) that makes the QP strictly convex without moving its fixed points; the QP
answer is repaired to exact feasibility (clipped, torque restored on the free tendons); from the
second iterate on, a backtracking (Armijo) line search along f_QP - f_k on the true nonlinear
objective of (7.6) keeps every iterate feasible and the objective decreasing. It stops when the
QP's predicted decrease falls below ``tol`` relative to the objective. The first QP is linearised
at the warm start (or the mid-range torque-exact forces) and taken whole, since that start need
not be feasible. The QP object of each backend is built once in ``__init__`` and reused across
iterations and requests (proxsuite: updated in place and warm-started; Clarabel: data updated
in place; cvxpy: DPP parameters, compiled once; qpsolvers: rebuilt by qpsolvers on each call,
warm-started where the backend accepts ``initvals``).

Guarantees: a ``solved`` answer has the torque to 1e-9 Nm and every force in [f_min, f_max]
exactly (checked on the returned forces), and is a stationary point of (7.6): a fixed point of
the Gauss-Newton QP is a KKT point of (7.6). Not guaranteed: the global optimum (the text does
not prove (7.6) convex; it looks unimodal on awiwi-index); the rate is linear, slower when the
stiffness residual at the optimum is large; the norm (7.10) (``norm=max`` is refused; see
``lp-maxnorm``); accuracy beyond what the backend's tolerance allows. Known limitations,
measured on 500 seeded random awiwi-index requests (see the report of issue 3): none of the
backends fell short of the 1e-4 relative target there unless noted here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from forcedist.feasibility import midrange_forces
from forcedist.model import HandModel
from forcedist.problem import Request, Status
from forcedist.solvers._qp import (
    QP_BACKENDS,
    StiffnessLinearisation,
    build_qp,
    checked_status,
    exactly_feasible,
    model_qp_shape,
    repair,
    require_norm,
)
from forcedist.solvers.registry import Output, register
from forcedist.symbolic import pack_params
from formulations.base import Formulation, StiffnessOptions, numeric_params


@dataclass(frozen=True)
class SqpOptions:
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
    """Gauss-Newton SQP on (7.6) with the QP backend named by ``backend`` (set per subclass)."""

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
        self.eye = np.eye(model.m)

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
        status = Status.ITERATION_LIMIT
        for k in range(1, opts.max_iter + 1):
            cost, e, J = self.lin.linearise(f, p)
            root_mu = np.sqrt(opts.damping * np.sum(J * J) / model.m)
            x = self.qp.solve(
                np.vstack([J, root_mu * self.eye]),
                np.concatenate([e - J @ f, -root_mu * f]),
                A,
                tau,
                f,
            )
            x = None if x is None else repair(model, P, tau, x, pinv)
            if x is None:
                info["reason"] = "QP failed" if feasible else "QP failed from the start point"
                status = Status.NUMERICAL_FAILURE
                break
            d = x - f
            if not feasible:  # the first step, from a start that need not be feasible
                f, feasible = x, True
                continue
            model_e = e + J @ d
            predicted = 0.5 * (e @ e - model_e @ model_e)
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
        summary=f"sequential (Gauss-Newton) QP on (7.6), {_backend.summary}",
        requires=_backend.requires,
    )(type(f"SequentialQp_{_backend.key}", (SequentialQp,), {"backend": _backend.key}))
