"""The exact minima over a force range or a box of one tendon's term a k(x) + b x of the
certificates' bounds, as CasADi SX expressions for generated code (:func:`law_minimum`: the
Lagrangian bound of :func:`.realtime.dual_bound`, the numeric one being
:func:`forcedist.kernel.certificate.dual_bound`; :func:`box_minimum`: the box search of
:mod:`.box_certificate`), on the pieces of the laws' interval bounds
(:class:`forcedist.spring_bounds.LawBounds`).

min and max are comparisons (:mod:`.sx`, no libm calls), each ordered to give what libm's
fmin and fmax give where a candidate is NaN (it is ignored); measured on awiwi-index, the
feasible random requests' median went from 42,676 to 40,694 instructions per ``fd_solve``
(callgrind), for the same answers."""

from __future__ import annotations

import math

import casadi as ca

from forcedist.exported.sx import maximum, minimum
from forcedist.spring_bounds import SAFETY, LawBounds, Piece, SymbolicLaw


def _piece_value(pc: Piece, x: ca.SX) -> ca.SX:
    """k(x) on one piece (:meth:`Piece.at`) as a CasADi expression."""
    p = pc.p
    if pc.kind == "sqrt":
        return ca.sqrt(maximum(p[0] + p[1] * x, 0.0))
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
        return [(p[2] + ca.log(maximum(k / p[0], 1e-300)) / p[1], (a != 0) * (k > 0))]
    if pc.kind == "cubic":  # a (3 p0 d^2 + 2 p1 d + p2) + b = 0
        A, B, C = 3 * a * p[0], 2 * a * p[1], a * p[2] + b
        disc = B * B - 4 * A * C
        sq = ca.sqrt(maximum(disc, 0.0))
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
        return minimum(a * k_lo, a * k_hi) + minimum(b * lo, b * hi) - SAFETY * scale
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
        low = minimum(v, low)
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
    low = minimum(a * _law_value(covering, lo) + b * lo, a * _law_value(covering, hi) + b * hi)
    for n, (pc, pa, pb) in enumerate(covering):
        points = [(x, ok) for x, ok in _stationary(pc, a, b)]
        if n > 0:  # the join with the previous piece
            points.append((ca.SX(pa), ca.SX(1)))
        for x, ok in points:
            start = maximum(lo, pa)
            inside = ok * (x >= start) * (x <= minimum(hi, pb))
            xs = ca.if_else(inside, x, start)
            low = ca.if_else(inside, minimum(a * _piece_value(pc, xs) + b * xs, low), low)
    return low - SAFETY * scale


__all__ = ["box_minimum", "law_minimum"]
