"""A cheap certificate of a local answer of (7.6): a sound lower bound on the optimum from the
answer's own residual and multipliers, no search (:func:`certify`).

With y(f) = Aw k_t(f) + Bw f and c = w o vec K_des, J(f) = 0.5 ||y(f) - c||^2. For any nu (R)
and any pi orthogonal to range(W) (so pi^T (f - f0) = 0 on the torque's plane, 7.7), every
feasible f has, from 0.5 ||x||^2 >= nu^T x - 0.5 ||nu||^2 (weak duality),

    J(f) >= -0.5 ||nu||^2 - nu^T c - pi^T f0 + sum_i min_{f_min,i <= x <= f_max,i} h_i(x),
    h_i(x) = rho_i k_i(x) + b_i x

with rho = Aw^T nu, b = Bw^T nu + pi: the tendons separate, and each minimum is rho_i times an
end of the band of k_i(x) - s x (s = -b_i / rho_i; the lower end for rho_i > 0, the upper for
rho_i < 0; :meth:`forcedist.spring_bounds.LawBounds.band`, exact up to its 1e-12 widening). With
nu = r(f^) at any forces f^ the bound reads J(f^) - sum_i (h_i(f^_i) - min h_i) + pi^T (f^ - f0)
(computed so, without cancellation). At a local answer f^ with the choice
pi = -(I - W W^T)(grad_f J + lam) (lam the force rows' signed multipliers) makes the bound equal
J(f^) (to the KKT residuals) exactly when every tendon's term rho_i k_i(x) + b_i x is minimised
at f^_i: always where it is convex (rho_i k_i'' >= 0 on the force range) and f^ is a KKT point;
where it is not (a tendon inside its range whose law bends against the residual) the bound is
below J(f^) by that tendon's share of the relaxation gap, and the answer stays ``local``.

This is the Lagrangian dual of the relaxation that replaces each k_i by the convex hull of its
graph over the force range (the root of the global solver's envelope bound): it cannot certify
more than that relaxation is exact for; measured, the interval tightening of the force ranges
(:func:`.bounds.tighten`), the LP ranges of the forces over the polytope and the convexity
(alphaBB) bound of the feasible box certified no request that it did not (issue 22).
Certified: J(f^) - bound <= :func:`gap_tolerance` (the global solver's rule).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forcedist.kernel.problem import Problem
from forcedist.spring_bounds import LawBounds, SymbolicLaw

#: certified when UB - LB <= max(REL_GAP |UB|, ABS_GAP) (the global solver's defaults)
REL_GAP, ABS_GAP = 1.0e-6, 1.0e-9
#: (N) a tendon this close to a bound is active (:func:`multipliers`)
ACTIVE_TOL = 1.0e-6
#: ridge of the multipliers' least squares (W has orthonormal columns: rows of norm <= 1)
RIDGE = 1.0e-10


def gap_tolerance(upper: float, rel_gap: float = REL_GAP, abs_gap: float = ABS_GAP) -> float:
    """The largest gap certified at the objective ``upper``."""
    return max(rel_gap * abs(upper), abs_gap)


def multipliers(prob: Problem, f: np.ndarray) -> np.ndarray:
    """Signed multipliers of the force rows (+ upper bound, - lower) at the forces f, from f
    alone (what any local method's answer gives; generated code computes the same,
    :func:`forcedist.exported.realtime.dual_bound`): on the tendons within ``ACTIVE_TOL`` of a
    bound, the least-squares solution (ridge ``RIDGE``) of W^T (grad_f J + lam) = 0, elsewhere 0.
    Any multipliers give a valid bound; these make it tight at a KKT point."""
    k, k1, _ = prob.stiffness(f)
    nu = prob.Aw @ k + prob.Bw @ f - prob.w * prob.kd
    grad = (prob.Aw * k1 + prob.Bw).T @ nu
    D = np.diag(((f <= prob.f_min + ACTIVE_TOL) | (f >= prob.f_max - ACTIVE_TOL)).astype(float))
    DW = D @ prob.W
    return np.linalg.solve(DW @ DW.T + RIDGE * np.eye(prob.m), -DW @ (prob.W.T @ grad))


def dual_bound(prob: Problem, f: np.ndarray, lam: np.ndarray) -> float:
    """The lower bound of the module docstring with nu and pi chosen at the forces f (any f:
    the bound is valid for every choice, tight at a KKT point f with multipliers lam)."""
    k, k1, _ = prob.stiffness(f)
    nu = prob.Aw @ k + prob.Bw @ f - prob.w * prob.kd
    rho = prob.Aw.T @ nu
    v = rho * k1 + prob.Bw.T @ nu + lam  # grad_f J + lam
    pi = prob.W @ (prob.W.T @ v) - v
    b = prob.Bw.T @ nu + pi
    slack = 0.0  # sum_i h_i(f_i) - min h_i
    for law, a, bi, lo, hi, x, kx in zip(
        prob.laws, rho, b, prob.f_min, prob.f_max, f, k, strict=True
    ):
        if a != 0.0:  # min of a (k(x) - s x), s = -bi / a
            e_lo, e_hi = law.band(lo, hi, -bi / a)
            low = a * (e_lo if a > 0 else e_hi)
        else:
            low = min(bi * lo, bi * hi)
        slack += a * kx + bi * x - low
    return float(0.5 * nu @ nu - slack + pi @ (f - prob.f0))


@dataclass(frozen=True)
class Certificate:
    lower_bound: float  #: on the (7.6) optimum: at most ``objective``, at least 0
    gap: float  #: objective - lower_bound
    certified: bool  #: gap <= gap_tolerance(objective)


def certify(
    prob: Problem, f: np.ndarray, objective: float, lam: np.ndarray | None = None
) -> Certificate:
    """The certificate of the local answer ``f`` (in bounds) of objective ``objective`` (J at
    f, as the judge computes it); ``lam``: its force rows' signed multipliers, by default
    :func:`multipliers`."""
    lam = multipliers(prob, f) if lam is None else lam
    lower = min(max(dual_bound(prob, f, lam), 0.0), objective)
    gap = objective - lower
    return Certificate(lower, gap, gap <= gap_tolerance(objective))


#: generated code evaluates the exact minima (a few candidates per piece:
#: :func:`forcedist.exported.law_minima.law_minimum`) when the laws have at most this many
#: pieces on their force ranges in all (the 3-tendon finger: 128; the sheath hand: 24), else
#: the cheap range bound (a calibrated hand: 630)
MAX_PIECES = 160


def piece_count(laws: list[LawBounds | SymbolicLaw], lo: np.ndarray, hi: np.ndarray) -> int:
    """The pieces of the laws on their force ranges [lo_i, hi_i], in all."""
    return sum(
        len(law._covering(float(a), float(b))) if isinstance(law, LawBounds) else 0
        for law, a, b in zip(laws, lo, hi, strict=True)
    )


__all__ = [
    "ABS_GAP",
    "ACTIVE_TOL",
    "MAX_PIECES",
    "REL_GAP",
    "RIDGE",
    "Certificate",
    "certify",
    "dual_bound",
    "gap_tolerance",
    "multipliers",
    "piece_count",
]
