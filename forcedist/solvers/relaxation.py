"""One-shot convex relaxations of (7.6): an affine tendon stiffness law, one QP or one LP.

Method: the source notes that the inversion of (7.2) becomes a matrix problem "if a suitable
tendon stiffness model can be used": k_t(f) = a + b f, exact for exponential springs
f(h) = (a / b)(e^(b h) - 1). Per tendon, (a_i, b_i) is the least-squares fit of the model's own
law k_t,i over [f_min,i, f_max,i] (201 uniform samples, once per model). With that law
K_q(f) = P^T diag(a + b f) P + sum_i f_i d^2h_i/dq^2 (7.1) is affine in f, so the stiffness error
of (7.6) is affine in f, and

- ``qp-affine`` minimises 0.5 ||W o (K_q - K_des)||_F^2 ((7.6) with (7.9)) as one QP (backend
  option ``backend``, a row of the QP table; the QP object is built once per model and reused),
- ``lp-maxnorm`` minimises max_ij |W o (K_q - K_des)| ((7.6) with (7.10), errata 5: absolute
  values) as one LP in epigraph form (min t s.t. -t <= E_ij(f) <= t; scipy's HiGHS), for
  ``norm=max``,

both with the exact torque P^T f = tau_des (errata 1) and the force bounds. A tiny proximal
term (``damping`` relative to J^T J) towards mid-range forces makes the QP strictly convex; the
answer is repaired to exact feasibility. Guarantees: a ``solved`` answer has the torque to 1e-9
Nm and the forces in bounds exactly, and is the optimum of the relaxed problem up to the
proximal term and the backend's tolerance (for exponential springs, of (7.6) itself). Not
guaranteed: optimality for the true law; the judge reports the true nonlinear error of the
answer, which is what the benchmark compares. Measured on 500 seeded
random awiwi-index requests: ``qp-affine`` left a median 3.5e-3 relative excess over IPOPT's
(7.6) optimum (within 1e-4 on 34%); ``lp-maxnorm`` a median 4.3e-2 (90th percentile 0.48)
relative excess of max-norm error over IPOPT's with ``norm=max``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import casadi as ca
import numpy as np

from forcedist.backend import CASADI, Expr, Ops
from forcedist.feasibility import checked_status, minimise_max_abs, repair
from forcedist.formulations.base import Formulation, StiffnessOptions, numeric_params
from forcedist.model import HandModel
from forcedist.problem import Request, Status
from forcedist.qp import (
    QP_BACKENDS,
    QpBackendKey,
    StiffnessLinearisation,
    build_qp,
    model_qp_shape,
    require_norm,
)
from forcedist.solvers.registry import Output, register
from forcedist.symbolic import pack_params

FIT_SAMPLES = 201


@dataclass(frozen=True)
class AffineSpring:
    """k_t(f) = a + b f (N/m): the stiffness law of an exponential spring."""

    a: float
    b: float

    def stiffness(self, ops: Ops, f: Expr) -> Expr:
        return self.a + self.b * f

    def jet(self, ops: Ops, f: Expr) -> tuple[Expr, Expr, Expr]:
        return self.stiffness(ops, f), self.b + 0.0 * f, 0.0 * f


def affine_fit(model: HandModel) -> tuple[np.ndarray, np.ndarray]:
    """(a, b) per tendon: the least-squares line through k_t,i(f) on [f_min,i, f_max,i]."""
    t = np.linspace(0.0, 1.0, FIT_SAMPLES)
    F = model.f_min[:, None] + (model.f_max - model.f_min)[:, None] * t
    f = ca.SX.sym("f", model.m)
    law = ca.Function("k_t", [f], [model.tendon_stiffness(CASADI, f)]).map(FIT_SAMPLES)
    K = np.asarray(law(F))
    b, a = np.array([np.polyfit(F[i], K[i], 1) for i in range(model.m)]).T
    return a, b


def affine_model(model: HandModel) -> HandModel:
    """``model`` with every tendon law replaced by its affine fit."""
    a, b = affine_fit(model)
    springs = tuple(AffineSpring(float(ai), float(bi)) for ai, bi in zip(a, b, strict=True))
    return dataclasses.replace(model, name=f"{model.name} (affine k_t)", springs=springs)


@dataclass(frozen=True)
class LpOptions:
    """``lp-maxnorm`` has no options (HiGHS at its defaults)."""


@dataclass(frozen=True)
class QpOptions:
    backend: QpBackendKey = "proxsuite"  #: the QP backend
    #: weight of the proximal term towards mid-range forces, relative to the mean of diag(J^T J)
    damping: float = 1e-8

    def __post_init__(self) -> None:
        if not self.damping > 0:
            raise ValueError("damping must be > 0")


class _Relaxation:
    """The affine stiffness residual e(f) = e_mid + J (f - f_mid), exact for the fitted law."""

    name: str
    norm: Literal["fro", "max"]

    def __init__(
        self,
        model: HandModel,
        formulation: Formulation,
        fopts: StiffnessOptions,
        options: Any,
    ) -> None:
        require_norm(self.name, fopts, self.norm)
        self.model, self.options = model, options
        self.lin = StiffnessLinearisation(affine_model(model), formulation, fopts)
        self.f_mid = 0.5 * (model.f_min + model.f_max)

    def residual(self, request: Request) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(J, c, P(q)) with the stiffness residual e(f) = J f + c exactly (fitted law)."""
        params = numeric_params(self.model, request.tau_des, request.K_des, request.q)
        _, e, J, _ = self.lin.linearise(self.f_mid, pack_params(params))
        return J, e - J @ self.f_mid, self.model.P(request.q)

    def finish(
        self,
        request: Request,
        P: np.ndarray,
        x: np.ndarray | None,
        relaxed: Callable[[np.ndarray], float],
    ) -> Output:
        model, tau = self.model, request.tau_des
        if x is not None:
            x = repair(model, P, tau, x, model.torque_basis(request.q)[0])
        if x is None:
            return Output(
                f=np.clip(self.f_mid, model.f_min, model.f_max),
                status=Status.NUMERICAL_FAILURE,
                iterations=1,
                info={"reason": "the relaxed problem was not solved"},
            )
        return Output(
            f=x,
            status=checked_status(model, P, tau, x, Status.SOLVED),
            iterations=1,
            info={"relaxed_objective": float(relaxed(x))},
        )


@register(
    "qp-affine",
    formulations=("7.6",),
    options=QpOptions,
    summary="one QP on (7.6) with an affine fit of k_t(f) (exact for exponential springs)",
    requires=QP_BACKENDS["proxsuite"].requires,
)
class AffineQp(_Relaxation):
    name, norm = "qp-affine", "fro"

    def __init__(
        self,
        model: HandModel,
        formulation: Formulation,
        fopts: StiffnessOptions,
        options: QpOptions,
    ) -> None:
        super().__init__(model, formulation, fopts, options)
        self.qp = build_qp(options.backend, model_qp_shape(model, model.n * model.n + model.m))

    def solve(self, request: Request, warm_start: np.ndarray | None) -> Output:
        J, c, P = self.residual(request)
        root_mu = np.sqrt(self.options.damping * np.sum(J * J) / self.model.m)
        x = self.qp.solve(
            np.vstack([J, root_mu * np.eye(self.model.m)]),
            np.concatenate([c, -root_mu * self.f_mid]),
            P.T,
            request.tau_des,
            self.f_mid if warm_start is None else warm_start,
        )

        def relaxed(f: np.ndarray) -> float:
            r = J @ f + c
            return float(0.5 * r @ r)

        return self.finish(request, P, x, relaxed)


@register(
    "lp-maxnorm",
    formulations=("7.6",),
    options=LpOptions,
    summary="one LP on (7.6) with the max-norm (7.10) and an affine fit of k_t(f) (norm=max)",
    requires=("scipy",),
)
class MaxNormLp(_Relaxation):
    name, norm = "lp-maxnorm", "max"

    def solve(self, request: Request, warm_start: np.ndarray | None) -> Output:
        J, c, P = self.residual(request)
        model = self.model
        x = minimise_max_abs(J, c, P.T, request.tau_des, model.f_min, model.f_max)
        return self.finish(request, P, x, lambda f: np.max(np.abs(J @ f + c)))


__all__ = [
    "FIT_SAMPLES",
    "AffineQp",
    "AffineSpring",
    "LpOptions",
    "MaxNormLp",
    "QpOptions",
    "affine_fit",
    "affine_model",
]
