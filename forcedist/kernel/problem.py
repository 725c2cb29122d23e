"""(7.6) at one request in kernel coordinates, and the per-model part that builds it.

At the request's q, K_q(f) of (7.1) is affine in the per-tendon stiffnesses k_t,i(f_i) and in f:
column i of A is the unique entries of P_i^T P_i (P_i row i of P(q)), column i of B those of
d^2 h_i / dq^2 (zero for a constant coupling), w the weight W (off-diagonal entries times
sqrt 2 for a symmetric W, so 0.5 ||r||^2 is the judge's objective). The only nonconvexity is
k_t, one monotone-or-not scalar function per tendon.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.linalg import null_space
from scipy.optimize import nnls

from forcedist.backend import CASADI, Evaluator
from forcedist.formulations.base import StiffnessOptions
from forcedist.model import HandModel
from forcedist.problem import Request
from forcedist.spring_bounds import LawBounds, SymbolicLaw, law_bounds


@dataclass
class Problem:
    """(7.6) at one request in kernel coordinates (see the module docstring)."""

    A: np.ndarray  #: R x m
    B: np.ndarray  #: R x m
    w: np.ndarray  #: R
    kd: np.ndarray  #: R
    f0: np.ndarray  #: m
    W: np.ndarray  #: m x r
    f_min: np.ndarray
    f_max: np.ndarray
    laws: list[LawBounds | SymbolicLaw]

    def __post_init__(self) -> None:
        #: the polytope: lower <= W alpha <= upper, and as C alpha <= h
        self.lower, self.upper = self.f_min - self.f0, self.f_max - self.f0
        self.C = np.vstack([self.W, -self.W])
        self.h = np.concatenate([self.upper, -self.lower])
        self.scale = float(np.max(np.abs(self.h)))
        self.Aw = self.w[:, None] * self.A
        self.Bw = self.w[:, None] * self.B
        self.m, self.r = self.W.shape

    def forces(self, alpha: np.ndarray) -> np.ndarray:
        return self.f0 + self.W @ alpha

    def stiffness(self, f: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(k_t, k_t', k_t'') at forces f."""
        vals = np.array([law.at(x) for law, x in zip(self.laws, f.tolist(), strict=True)])
        return vals[:, 0], vals[:, 1], vals[:, 2]

    def residual(self, alpha: np.ndarray) -> np.ndarray:
        f = self.forces(alpha)
        return self.Aw @ self.stiffness(f)[0] + self.Bw @ f - self.w * self.kd

    def objective(self, alpha: np.ndarray) -> float:
        res = self.residual(alpha)
        return 0.5 * float(res @ res)

    def derivatives(self, alpha: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """(J, grad, Hessian) in alpha."""
        f = self.forces(alpha)
        k, k1, k2 = self.stiffness(f)
        res = self.Aw @ k + self.Bw @ f - self.w * self.kd
        G = (self.Aw * k1 + self.Bw) @ self.W
        curv = k2 * (self.Aw.T @ res)
        H = G.T @ G + self.W.T @ (curv[:, None] * self.W)
        return 0.5 * float(res @ res), G.T @ res, H


def stationarity(prob: Problem, alpha: np.ndarray) -> float:
    """The first-order residual of (7.6) at a feasible point: min over multipliers >= 0 of the
    active rows of |grad + N^T lam| / (1 + |grad|) (NNLS)."""
    _, g, _ = prob.derivatives(alpha)
    active = prob.h - prob.C @ alpha <= 1e-7 * (1 + np.abs(prob.h))
    N = prob.C[active]
    res = nnls(N.T, -g)[1] if N.shape[0] else float(np.linalg.norm(g))
    return res / (1.0 + float(np.linalg.norm(g)))


def is_local_minimum(prob: Problem, alpha: np.ndarray, tol: float = 1e-6) -> bool:
    """Second-order check of a feasible point: the gradient is minus a nonnegative combination
    of the active rows' normals (NNLS residual <= tol (1 + |grad|)), and the Hessian is
    positive semidefinite (to tol relative) on the null space of the strongly active rows."""
    _, g, H = prob.derivatives(alpha)
    slack = prob.h - prob.C @ alpha
    active = slack <= 1e-7 * (1 + np.abs(prob.h))
    scale = 1.0 + float(np.linalg.norm(g))
    N = prob.C[active]
    if N.shape[0]:
        lam, res = nnls(N.T, -g)
    else:
        lam, res = np.zeros(0), float(np.linalg.norm(g))
    if res > tol * scale:
        return False
    strong = N[lam > tol * scale / max(1.0, float(np.abs(N).max(initial=1.0)))]
    basis = null_space(strong) if strong.shape[0] else np.eye(prob.r)
    if basis.shape[1] == 0:
        return True
    reduced = np.linalg.eigvalsh(basis.T @ H @ basis)
    return bool(reduced[0] >= -tol * max(1.0, float(np.abs(np.linalg.eigvalsh(H)).max())))


class KernelForm:
    """The per-model part of :class:`Problem`: the weights and the geometry function
    q -> (P(q), d^2 h / dq^2 as an n^2 x m matrix), built once."""

    def __init__(self, model: HandModel, fopts: StiffnessOptions) -> None:
        self.model = model
        n, m = model.n, model.m
        self.laws = [law_bounds(s) for s in model.springs]
        weight = fopts.weight_matrix(n)
        symmetric = np.allclose(weight, weight.T)
        rows, cols = np.triu_indices(n) if symmetric else np.indices((n, n))
        self.rows, self.cols = rows.ravel(), cols.ravel()
        factor = np.where(symmetric & (self.rows != self.cols), np.sqrt(2.0), 1.0)
        self.w = factor * weight[self.rows, self.cols]
        f, q = ca.SX.sym("f", m), ca.SX.sym("q", n)
        D = model.coupling.derivative_term(CASADI, f, q)
        D = ca.SX.zeros(n, n) if D is None else D
        self.geometry = Evaluator(
            ca.Function(
                "geometry", [q], [model.coupling_matrix(CASADI, q), ca.jacobian(ca.vec(D), f)]
            )
        )

    def problem(self, request: Request) -> Problem:
        """(7.6) at a validated ``request`` in the form of :class:`Problem`."""
        model = self.model
        q = model.q_nominal if request.q is None else request.q
        n, m = model.n, model.m
        P, Dj = self.geometry(q)
        P, Dj = np.reshape(P, (m, n), order="F"), np.reshape(Dj, (n * n, m), order="F")
        A = (P[:, self.rows] * P[:, self.cols]).T
        pinv, W = model.torque_basis(request.q)  # None: at q_nominal, computed once
        return Problem(
            A=A,
            B=Dj[self.cols * n + self.rows],
            w=self.w,
            kd=np.ravel(request.K_des)[self.rows * n + self.cols],
            f0=pinv @ request.tau_des,
            W=W,
            f_min=model.f_min,
            f_max=model.f_max,
            laws=self.laws,
        )


__all__ = ["KernelForm", "Problem", "is_local_minimum", "stationarity"]
