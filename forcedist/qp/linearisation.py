"""The linearised stiffness error the QP and SQP solvers share."""

from __future__ import annotations

from typing import Literal

import casadi as ca
import numpy as np

from forcedist.backend import CASADI, Evaluator
from forcedist.errors import FieldError
from forcedist.formulations.base import Formulation, StiffnessOptions, objective
from forcedist.model import HandModel
from forcedist.symbolic import casadi_params


class StiffnessLinearisation:
    """The weighted stiffness residual e(f) = vec(W o (K_q(f, q) - K_des)) of a formulation, its
    Jacobian J = de/df and the formulation's objective, as CasADi functions of (f, request
    parameters), built once per model from the symbolic definitions (model.joint_stiffness,
    model.tendon_stiffness through ``formulation.terms``). Around f_k, linearising k_t(f) gives
    e(f) ~ e(f_k) + J (f - f_k): the stiffness error becomes the convex quadratic
    0.5 ||J f + (e - J f_k)||^2 (Gauss-Newton); exact when e is affine in f. The curvature the
    linearisation drops, S = sum_j e_j d^2 e_j / df^2 (the objective's Hessian minus J^T J;
    indefinite in general), comes with it."""

    def __init__(self, model: HandModel, formulation: Formulation, fopts: StiffnessOptions) -> None:
        params, p = casadi_params(model)
        f = ca.SX.sym("f", model.m)
        terms = formulation.terms(CASADI, model, f, params, fopts)
        e = ca.vec(terms.stiffness)
        cost = objective(CASADI, terms, "fro")
        J = ca.jacobian(e, f)
        S = ca.hessian(cost, f)[0] - J.T @ J
        self._linearise = Evaluator(ca.Function("linearise", [f, p], [cost, e, J, S]))
        self._cost = Evaluator(ca.Function("cost", [f, p], [cost]))
        self._shape = (e.numel(), model.m)

    def linearise(
        self, f: np.ndarray, p: np.ndarray
    ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """(objective, e, J, S) at forces f for the packed request parameters p."""
        cost, e, J, S = self._linearise(f, p)
        m = self._shape[1]
        return cost, np.atleast_1d(e), np.reshape(J, self._shape, order="F"), np.reshape(S, (m, m))

    def cost(self, f: np.ndarray, p: np.ndarray) -> float:
        """The formulation's objective at f."""
        return self._cost(f, p)


def require_norm(solver: str, fopts: StiffnessOptions, norm: Literal["fro", "max"]) -> None:
    """The solvers here minimise one norm each; a mismatch is a user error naming the option."""
    if fopts.norm != norm:
        raise FieldError("norm", f"solver {solver!r} minimises the {norm!r} norm; use norm={norm}")


__all__ = [
    "StiffnessLinearisation",
    "require_norm",
]
