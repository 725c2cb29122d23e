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

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from forcedist.kernel.problem import Problem
from forcedist.spring_bounds import SAFETY, LawBounds, Piece, SymbolicLaw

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


#: generated code evaluates the exact minima (:func:`law_minimum`, a few candidates per piece)
#: when the laws have at most this many pieces on their force ranges in all (the 3-tendon
#: finger: 128; the sheath hand: 24), else the cheap range bound (a calibrated hand: 630)
MAX_PIECES = 160


def piece_count(laws: list[LawBounds | SymbolicLaw], lo: np.ndarray, hi: np.ndarray) -> int:
    """The pieces of the laws on their force ranges [lo_i, hi_i], in all."""
    return sum(
        len(law._covering(float(a), float(b))) if isinstance(law, LawBounds) else 0
        for law, a, b in zip(laws, lo, hi, strict=True)
    )


def _piece_value(pc: Piece, x: ca.SX) -> ca.SX:
    """k(x) on one piece (:meth:`Piece.at`) as a CasADi expression."""
    p = pc.p
    if pc.kind == "sqrt":
        return ca.sqrt(ca.fmax(p[0] + p[1] * x, 0.0))
    if pc.kind == "exp":
        return p[0] * ca.exp(p[1] * (x - p[2]))
    if pc.kind == "cubic":
        d = x - p[4]
        return ((p[0] * d + p[1]) * d + p[2]) * d + p[3]
    return p[0] + p[1] * (x - p[2])


def _stationary(pc: Piece, a: ca.SX, b: ca.SX) -> list[tuple[ca.SX, ca.SX]]:
    """The points x where a k'(x) + b = 0 on the piece's formula, each with whether it
    exists (before the test that it lies inside the piece)."""
    p = pc.p

    def safe(v: ca.SX) -> ca.SX:
        return ca.if_else(v == 0, 1.0, v)

    if pc.kind == "sqrt":  # 0.5 a p1 / k = -b: k = -0.5 a p1 / b > 0
        k = -0.5 * a * p[1] / safe(b)
        return [((k * k - p[0]) / p[1], (b != 0) * (k > 0))]
    if pc.kind == "exp":  # a p1 k = -b: k = -b / (a p1) > 0
        k = -b / safe(a * p[1])
        return [(p[2] + ca.log(ca.fmax(k / p[0], 1e-300)) / p[1], (a != 0) * (k > 0))]
    if pc.kind == "cubic":  # a (3 p0 d^2 + 2 p1 d + p2) + b = 0
        A, B, C = 3 * a * p[0], 2 * a * p[1], a * p[2] + b
        disc = B * B - 4 * A * C
        sq = ca.sqrt(ca.fmax(disc, 0.0))
        q = -0.5 * (B + ca.if_else(B >= 0, sq, -sq))
        roots = [(q / safe(A), (A != 0) * (disc >= 0)), (C / safe(q), (q != 0) * (disc >= 0))]
        linear = (-C / safe(B), (A == 0) * (B != 0))
        return [(p[4] + d, ok) for d, ok in (*roots, linear)]
    return []


def law_minimum(
    law: LawBounds | SymbolicLaw, lo: float, hi: float, a: ca.SX, b: ca.SX, exact: bool = True
) -> ca.SX:
    """A lower bound of min over [lo, hi] of a k(x) + b x (the bound's terms h_i) as a CasADi
    expression: with ``exact`` the minimum (the ends and stationary points of every piece,
    widened by ``SAFETY`` as :meth:`LawBounds.band`); else min over the ends of a times k's
    range plus min over the ends of b x. -inf for a law without interval bounds."""
    if not isinstance(law, LawBounds):
        return ca.SX(-math.inf)
    covering = law._covering(lo, hi)
    k_lo, k_hi = law.derivative_ranges(lo, hi)[0]
    scale = ca.fabs(a) * max(abs(k_lo), abs(k_hi)) + ca.fabs(b) * max(abs(lo), abs(hi))
    if not exact:
        return ca.fmin(a * k_lo, a * k_hi) + ca.fmin(b * lo, b * hi) - SAFETY * scale
    values = []
    for pc, pa, pb in covering:
        for x in (pa, pb):
            values.append(a * pc.at(x)[0] + b * x)
        first = values[-2]
        for x, ok in _stationary(pc, a, b):
            inside = ok * (x > pa) * (x < pb)
            xs = ca.if_else(inside, x, pa)
            values.append(ca.if_else(inside, a * _piece_value(pc, xs) + b * xs, first))
    low = values[0]
    for v in values[1:]:
        low = ca.fmin(low, v)
    return low - SAFETY * scale


def _law_value(covering: list[tuple[Piece, float, float]], x: ca.SX) -> ca.SX:
    """k(x) for x in the covering's span, on the piece holding x."""
    value = _piece_value(covering[-1][0], x)
    for pc, _, pb in reversed(covering[:-1]):
        value = ca.if_else(x < pb, _piece_value(pc, x), value)
    return value


def box_minimum(
    law: LawBounds, span: tuple[float, float], lo: ca.SX, hi: ca.SX, a: ca.SX, b: ca.SX
) -> ca.SX:
    """A lower bound of min over [lo, hi] of a k(x) + b x for symbolic ends
    span[0] <= lo <= hi <= span[1] (a box of the certificate's search,
    :mod:`forcedist.exported.box_certificate`): the smallest value at the ends, at the joins
    of the pieces and at the stationary points of each piece inside [lo, hi], widened by
    ``SAFETY`` as :func:`law_minimum` (which is the case of fixed ends)."""
    covering = law._covering(*span)
    k_lo, k_hi = law.derivative_ranges(*span)[0]
    scale = ca.fabs(a) * max(abs(k_lo), abs(k_hi)) + ca.fabs(b) * max(map(abs, span))
    low = ca.fmin(a * _law_value(covering, lo) + b * lo, a * _law_value(covering, hi) + b * hi)
    for n, (pc, pa, pb) in enumerate(covering):
        points = [(x, ok) for x, ok in _stationary(pc, a, b)]
        if n > 0:  # the join with the previous piece
            points.append((ca.SX(pa), ca.SX(1)))
        for x, ok in points:
            inside = ok * (x >= ca.fmax(lo, pa)) * (x <= ca.fmin(hi, pb))
            xs = ca.if_else(inside, x, ca.fmax(lo, pa))
            low = ca.if_else(inside, ca.fmin(low, a * _piece_value(pc, xs) + b * xs), low)
    return low - SAFETY * scale


__all__ = [
    "ABS_GAP",
    "ACTIVE_TOL",
    "MAX_PIECES",
    "REL_GAP",
    "RIDGE",
    "Certificate",
    "box_minimum",
    "certify",
    "dual_bound",
    "gap_tolerance",
    "law_minimum",
    "multipliers",
    "piece_count",
]
