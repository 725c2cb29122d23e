"""(7.7): search over the kernel of P^T with boundary potentials.

    f(alpha) = pinv(P^T) tau_des + W_k alpha,     alpha in R^(m - rank P)    (errata 2)
    min_alpha  gamma_1 0.5 ||W o (K_q(f) - K_des)||^2
               + gamma_2 sum_i phi(f_i - f_min,i) + gamma_3 sum_i phi(f_max,i - f_i)

The torque is exact by construction; the bounds are soft. phi is the boundary potential
(errata 4: the text calls it Psi, like the map of (7.2)); its shape is a design parameter
(errata 8), each defined and C1 on the whole real line (errata 9), with d the distance to the
limit and w = ``width``:

- ``exp``:        phi(d) = exp(-d / w)
- ``quadratic``:  phi(d) = max(0, 1 - d / w)^2          (zero beyond the margin w)
- ``log``:        phi(d) = -log(d / w) for d >= w/10, continued by its second-order Taylor
                  expansion below w/10 (so it is finite for d <= 0)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from forcedist.backend import Expr, Ops
from forcedist.formulations.base import (
    Formulation,
    Params,
    StiffnessOptions,
    Terms,
    stiffness_residual,
)
from forcedist.model import HandModel

Potential = Literal["exp", "quadratic", "log"]
POTENTIALS: tuple[Potential, ...] = ("exp", "quadratic", "log")


@dataclass(frozen=True)
class Options(StiffnessOptions):
    gamma1: float = 1.0
    gamma2: float = 1.0
    gamma3: float = 1.0
    potential: Potential = "exp"
    width: float = 1.0  #: N

    def __post_init__(self) -> None:
        if self.potential not in POTENTIALS:
            raise ValueError(f"potential must be one of {', '.join(POTENTIALS)}")
        if not self.width > 0:
            raise ValueError("width must be > 0")


def boundary_potential(ops: Ops, d: Expr, shape: Potential, width: float) -> Expr:
    """phi(d), elementwise, d = distance to the force limit (negative outside)."""
    x = d / width
    if shape == "exp":
        return ops.exp(-x)
    if shape == "quadratic":
        r = ops.maximum(1.0 - x, 0.0)
        return r * r
    x0 = 0.1
    t = ops.minimum(x, x0) - x0
    taylor = -ops.log(x0) - t / x0 + 0.5 * (t / x0) ** 2
    return ops.where(x >= x0, -ops.log(ops.maximum(x, x0)), taylor)


def forces(p: Params, alpha: Expr) -> Expr:
    """f(alpha) = pinv(P^T) tau_des + W_k alpha."""
    return p.f0 + p.basis @ alpha


def terms(ops: Ops, model: HandModel, alpha: Expr, p: Params, opts: Options) -> Terms:
    f = forces(p, alpha)
    lo = boundary_potential(ops, f - ops.const(model.f_min), opts.potential, opts.width)
    hi = boundary_potential(ops, ops.const(model.f_max) - f, opts.potential, opts.width)
    return Terms(
        forces=f,
        stiffness=stiffness_residual(ops, model, f, p, opts),
        stiffness_weight=opts.gamma1,
        penalty=opts.gamma2 * ops.sum(lo) + opts.gamma3 * ops.sum(hi),
        torque_equality=False,
        hard_bounds=False,
    )


FORMULATION = Formulation(
    key="7.7",
    name="kernel",
    summary="kernel search, exact torque, soft bounds (boundary potentials)",
    variable="alpha",
    options=Options,
    terms=terms,
)

__all__ = [
    "FORMULATION",
    "POTENTIALS",
    "Options",
    "Potential",
    "boundary_potential",
    "forces",
    "terms",
]
