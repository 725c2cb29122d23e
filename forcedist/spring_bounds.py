"""Ranges of a spring law k_t(f) and of its derivatives over a force interval, for the
convex relaxations of the global solver (:mod:`forcedist.kernel.bounds`).

Every law of :mod:`forcedist.springs` is a chain of elementary pieces on consecutive force
intervals: ``sqrt(a + b f)`` (the quadratic spring for f >= 0), ``k0 exp(g (f - f0))`` (every
continuation, convex), cubics in (f - x_j) (the calibrated range of the piecewise laws) and a
line (above a table). On one piece the extrema of k(f) - s f are at the ends or where
k'(f) = s, which each piece solves in closed form; those of k' at the ends or where k'' = 0
(cubics only); k'' is monotone on every piece. So for any slope s,

    e_lo(s) <= k(f) - s f <= e_hi(s)     for all f in [l, u]

holds with the extremes computed exactly (up to rounding; the band is widened by a relative
``SAFETY``). These bands are what the relaxation uses: with s the secant slope and the end
tangents' slopes they enclose the convex hull of the graph of k over [l, u] (exactly so for a
convex or concave k), and their width shrinks with the square of u - l.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from forcedist.backend import CASADI
from forcedist.springs import PiecewiseSpring, QuadraticSpring, SpringLaw

#: relative widening of every computed range (rounding in the closed forms)
SAFETY = 1e-12


@dataclass(frozen=True)
class Piece:
    """One elementary piece on [lo, hi): ``kind`` is "sqrt" (sqrt(p0 + p1 f)), "exp"
    (p0 exp(p1 (f - p2))), "cubic" (((p0 d + p1) d + p2) d + p3, d = f - p4) or "line"
    (p0 + p1 (f - p2))."""

    kind: str
    lo: float
    hi: float
    p: tuple[float, ...]

    def at(self, f: float) -> tuple[float, float, float]:
        """(k, k', k'') at f."""
        p = self.p
        if self.kind == "sqrt":
            v = math.sqrt(p[0] + p[1] * f)
            return v, 0.5 * p[1] / v, -0.25 * p[1] ** 2 / v**3
        if self.kind == "exp":
            v = p[0] * math.exp(p[1] * (f - p[2]))
            return v, p[1] * v, p[1] ** 2 * v
        if self.kind == "cubic":
            d = f - p[4]
            return (
                ((p[0] * d + p[1]) * d + p[2]) * d + p[3],
                (3 * p[0] * d + 2 * p[1]) * d + p[2],
                6 * p[0] * d + 2 * p[1],
            )
        return p[0] + p[1] * (f - p[2]), p[1], 0.0

    def slope_points(self, s: float) -> list[float]:
        """The forces where k'(f) = s (any, not only inside the piece)."""
        p = self.p
        if self.kind == "sqrt":
            # 0.5 p1 / sqrt(p0 + p1 f) = s
            if s <= 0 or p[1] <= 0:
                return []
            return [((0.5 * p[1] / s) ** 2 - p[0]) / p[1]]
        if self.kind == "exp":
            ratio = s / (p[0] * p[1]) if p[1] != 0 else -1.0
            return [p[2] + math.log(ratio) / p[1]] if ratio > 0 else []
        if self.kind == "cubic":
            return [p[4] + d for d in _real_roots(3 * p[0], 2 * p[1], p[2] - s)]
        return []

    def inflection_points(self) -> list[float]:
        """The forces where k''(f) = 0 (extrema of k')."""
        if self.kind == "cubic" and self.p[0] != 0:
            return [self.p[4] - self.p[1] / (3 * self.p[0])]
        return []


def _real_roots(a: float, b: float, c: float) -> list[float]:
    """Real roots of a x^2 + b x + c."""
    if a == 0:
        return [] if b == 0 else [-c / b]
    disc = b * b - 4 * a * c
    if disc < 0:
        return []
    sq = math.sqrt(disc)
    q = -0.5 * (b + math.copysign(sq, b))
    return [q / a] if q == 0 else [q / a, c / q]


def pieces(law: SpringLaw) -> tuple[Piece, ...]:
    """The elementary pieces of a law, covering the real line in order."""
    if isinstance(law, QuadraticSpring):
        g = 2.0 * law.c / law.k0**2
        return (
            Piece("exp", -np.inf, 0.0, (law.k0, g, 0.0)),
            Piece("sqrt", 0.0, np.inf, (law.k0**2, 4.0 * law.c)),
        )
    if isinstance(law, PiecewiseSpring):
        x, c = law.breaks, law.coeffs
        lo, hi = float(x[0]), float(x[-1])
        k_lo, s_lo = float(c[3, 0]), float(c[2, 0])
        dx = hi - float(x[-2])
        cl = c[:, -1]
        k_hi = float(((cl[0] * dx + cl[1]) * dx + cl[2]) * dx + cl[3])
        s_hi = float((3 * cl[0] * dx + 2 * cl[1]) * dx + cl[2])
        out = [Piece("exp", -np.inf, lo, (k_lo, s_lo / k_lo, lo))]
        out += [
            Piece("cubic", float(x[j]), float(x[j + 1]), (*map(float, c[:, j]), float(x[j])))
            for j in range(len(x) - 1)
        ]
        if s_hi >= 0:
            out.append(Piece("line", hi, np.inf, (k_hi, s_hi, hi)))
        else:
            out.append(Piece("exp", hi, np.inf, (k_hi, s_hi / k_hi, hi)))
        return tuple(out)
    raise TypeError(f"no piece decomposition for spring law {type(law).__name__}")


@dataclass(frozen=True)
class LawBounds:
    """Interval bounds of one law (see the module docstring)."""

    pieces: tuple[Piece, ...]
    starts: list[float] = field(init=False)
    bounded = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "starts", [pc.lo for pc in self.pieces])

    def _piece(self, f: float) -> Piece:
        return self.pieces[max(bisect.bisect_right(self.starts, f) - 1, 0)]

    def at(self, f: float) -> tuple[float, float, float]:
        """(k, k', k'') at force f."""
        return self._piece(f).at(f)

    def _covering(self, lo: float, hi: float) -> list[tuple[Piece, float, float]]:
        first = max(bisect.bisect_right(self.starts, lo) - 1, 0)
        last = max(bisect.bisect_right(self.starts, hi) - 1, 0)
        return [(pc, max(lo, pc.lo), min(hi, pc.hi)) for pc in self.pieces[first : last + 1]]

    def band(self, lo: float, hi: float, s: float) -> tuple[float, float]:
        """(e_lo, e_hi) with e_lo <= k(f) - s f <= e_hi on [lo, hi]."""
        vals = []
        for pc, a, b in self._covering(lo, hi):
            for x in (a, b, *(x for x in pc.slope_points(s) if a < x < b)):
                vals.append(pc.at(x)[0] - s * x)
        return _widen(min(vals), max(vals))

    def derivative_ranges(self, lo: float, hi: float) -> tuple[tuple[float, float], ...]:
        """((k_lo, k_hi), (k'_lo, k'_hi), (k''_lo, k''_hi)) on [lo, hi]."""
        k, d1, d2 = [], [], []
        for pc, a, b in self._covering(lo, hi):
            inner = [x for x in pc.slope_points(0.0) + pc.inflection_points() if a < x < b]
            for j, x in enumerate((a, b, *inner)):
                v, v1, v2 = pc.at(x)
                k.append(v)
                d1.append(v1)
                if j < 2:  # k'' is monotone on a piece: its ends
                    d2.append(v2)
        return _widen(min(k), max(k)), _widen(min(d1), max(d1)), _widen(min(d2), max(d2))


def _widen(lo: float, hi: float) -> tuple[float, float]:
    pad = SAFETY * max(abs(lo), abs(hi))
    return lo - pad, hi + pad


class SymbolicLaw:
    """Any other law (e.g. a fitted one): values and derivatives by CasADi from its symbolic
    definition, no interval bounds (``bounded`` False: the global solver refuses it)."""

    bounded = False

    def __init__(self, law: SpringLaw) -> None:
        self.name = type(law).__name__
        f = ca.SX.sym("f")
        k = law.stiffness(CASADI, f)
        k1 = ca.jacobian(k, f)
        self._fn = ca.Function("k", [f], [k, k1, ca.jacobian(k1, f)])

    def at(self, f: float) -> tuple[float, float, float]:
        return tuple(float(v) for v in self._fn(f))  # type: ignore[return-value]

    def band(self, lo: float, hi: float, s: float) -> tuple[float, float]:
        raise TypeError(f"no interval bounds for spring law {self.name}")

    def derivative_ranges(self, lo: float, hi: float) -> tuple[tuple[float, float], ...]:
        raise TypeError(f"no interval bounds for spring law {self.name}")


def law_bounds(law: SpringLaw) -> LawBounds | SymbolicLaw:
    """Interval bounds of a law of :mod:`forcedist.springs`; any other law as
    :class:`SymbolicLaw`."""
    if isinstance(law, QuadraticSpring | PiecewiseSpring):
        return LawBounds(pieces(law))
    return SymbolicLaw(law)


__all__ = ["SAFETY", "LawBounds", "Piece", "SymbolicLaw", "law_bounds", "pieces"]
