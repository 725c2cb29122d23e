"""What a formulation is: data plus one symbolic definition, written against :class:`Ops`.

A formulation turns the decision variable x (the forces f, or the kernel coordinates alpha of
(7.7)) into :class:`Terms`; :func:`objective` composes them the same way for every backend.
Stiffness errors enter squared (0.5 ||W o E||_F^2 for (7.9), which has the same minimisers as the
printed norm and is smooth at E = 0) or as max |W o E|_ij for (7.10); solvers that need
smoothness handle (7.10) in epigraph form through :attr:`Terms.stiffness`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any, Literal

import numpy as np

from forcedist.backend import Expr, Ops
from forcedist.errors import FieldError
from forcedist.model import HandModel
from forcedist.validate import real, real_array

Norm = Literal["fro", "max"]


@dataclass(frozen=True)
class Params:
    """The request data a formulation reads (numeric arrays or CasADi symbols).
    ``f0`` and ``basis`` are pinv(P^T) tau_des and the kernel basis W of P(q)^T for (7.7)."""

    tau_des: Expr
    K_des: Expr
    q: Expr
    f0: Expr
    basis: Expr


@dataclass(frozen=True)
class Terms:
    forces: Expr  #: f as a function of x
    stiffness: Expr  #: the weighted stiffness error W o (K_q(f) - K_des), n x n
    stiffness_weight: float  #: beta_1 or gamma_1
    penalty: Expr  #: the other smooth terms (torque penalty, boundary potentials); 0 if none
    torque_equality: bool  #: P^T f = tau_des is a hard constraint (7.6)
    hard_bounds: bool  #: f in [f_min, f_max] is a hard constraint


@dataclass(frozen=True)
class StiffnessOptions:
    """Options every formulation shares: the matrix norm and the element-wise weight W
    (errata 6: beta_1 of (7.6) read as W o (K_q - K_des); all ones by default)."""

    norm: Norm = "fro"
    weight: tuple[tuple[float, ...], ...] | None = None

    def __post_init__(self) -> None:
        if self.weight is not None:
            W = real_array(self.weight, np.shape(self.weight), "option 'weight'")
            if W.ndim != 2 or np.any(W < 0):
                raise FieldError("option 'weight'", "must be a matrix of numbers >= 0")

    def weight_matrix(self, n: int) -> np.ndarray:
        """W (n x n); a :class:`FieldError` when the weight given has another shape."""
        if self.weight is None:
            return np.ones((n, n))
        W = np.asarray(self.weight, float)
        if W.shape != (n, n):
            raise FieldError(
                "option 'weight'", f"must be {n} x {n} for this model, got {list(W.shape)}"
            )
        return W

    def nonnegative(self, *names: str) -> None:
        """Refuse negative values of the named weights (for the subclasses' checks)."""
        for name in names:
            real(getattr(self, name), f"option {name!r}", minimum=0.0)


@dataclass(frozen=True)
class Formulation:
    key: str  #: the equation number, "7.5"
    name: str  #: a short alias, "weighted"
    summary: str
    variable: Literal["f", "alpha"]
    options: type[StiffnessOptions]
    terms: Callable[[Ops, HandModel, Expr, Params, Any], Terms]

    def variable_size(self, model: HandModel) -> int:
        return model.m if self.variable == "f" else model.kernel_dim

    def make_options(self, values: dict[str, Any] | None = None) -> StiffnessOptions:
        """Options from a mapping; unknown keys raise ``KeyError`` naming them."""
        values = dict(values or {})
        known = {f.name for f in fields(self.options)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise KeyError(unknown[0])
        return self.options(**values)


def stiffness_residual(
    ops: Ops, model: HandModel, f: Expr, p: Params, opts: StiffnessOptions
) -> Expr:
    """W o (K_q(f, q) - K_des), the stiffness error of (7.4)-(7.7)."""
    W = ops.const(opts.weight_matrix(model.n))
    return W * (model.joint_stiffness(ops, f, p.q) - p.K_des)


def objective(ops: Ops, terms: Terms, norm: Norm) -> Expr:
    """The scalar cost: weight * (0.5 ||E||_F^2 or max |E_ij|) + penalty."""
    E = terms.stiffness
    size = ops.sum(E * E) * 0.5 if norm == "fro" else ops.max(ops.abs(E))
    return terms.stiffness_weight * size + terms.penalty


def numeric_params(
    model: HandModel, tau_des: np.ndarray, K_des: np.ndarray, q: np.ndarray | None
) -> Params:
    """Params as numpy arrays for one request (f0 and the basis at q)."""
    pinv, basis = model.torque_basis(q)  # q None: the basis at q_nominal, computed once
    q = model.q_nominal if q is None else q
    return Params(tau_des=tau_des, K_des=K_des, q=q, f0=pinv @ tau_des, basis=basis)


__all__ = [
    "Formulation",
    "Norm",
    "Params",
    "StiffnessOptions",
    "Terms",
    "numeric_params",
    "objective",
    "stiffness_residual",
]
