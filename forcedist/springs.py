"""Tendon stiffness laws k_t(f) = df/dh as functions of the tendon force.

Every law is finite, positive and at least C1 on the whole real line (errata 9: barrier and
soft-bound methods leave [f_min, f_max], so the law must be defined there too). Below the
calibrated range a law continues as ``k(f_lo) exp(s (f - f_lo) / k(f_lo))`` with ``s = k'(f_lo)``
(value and slope match; it tends to 0+ for f -> -inf); above it, linearly with the end slope
(or the same exponential form when the end slope is negative).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from scipy.interpolate import CubicHermiteSpline, PchipInterpolator, PPoly

from forcedist.backend import Expr, Ops

Jet = tuple[Expr, Expr, Expr]  #: (k_t, dk_t/df, d2k_t/df2), elementwise


class SpringLaw(Protocol):
    """A tendon stiffness law: ``stiffness(ops, f)`` maps forces (N) to k_t (N/m) elementwise;
    ``jet(ops, f)`` gives k_t and its first two derivatives in f, written out, so that a caller
    needing all three (the exported Newton step) evaluates the law once and differentiates
    nothing (automatic differentiation of a table law's segment lookup costs further calls)."""

    def stiffness(self, ops: Ops, f: Expr) -> Expr: ...

    def jet(self, ops: Ops, f: Expr) -> Jet: ...


def _exp_continuation(ops: Ops, f: Expr, f0: float, k0: float, s0: float) -> Jet:
    """k0 exp(s0 (f - f0) / k0) and its derivatives (rate s0 / k0 times the previous one)."""
    k = k0 * ops.exp(s0 * (f - f0) / k0)
    rate = s0 / k0
    return k, rate * k, rate * rate * k


def _select(ops: Ops, condition: Expr, a: Jet, b: Jet) -> Jet:
    """a where ``condition`` holds, else b, order by order."""
    return (
        ops.where(condition, a[0], b[0]),
        ops.where(condition, a[1], b[1]),
        ops.where(condition, a[2], b[2]),
    )


@dataclass(frozen=True)
class QuadraticSpring:
    """The analytic progressive spring f(h) = k0 h + c h^2 (h >= 0), hence
    k_t(f) = sqrt(k0^2 + 4 c f) for f >= 0; for f < 0 the C1 continuation
    k0 exp(2 c f / k0^2) (value k0 and slope 2 c / k0 at f = 0, as the square root has)."""

    k0: float
    c: float

    def __post_init__(self) -> None:
        if not (self.k0 > 0 and self.c >= 0 and np.isfinite(self.k0) and np.isfinite(self.c)):
            raise ValueError("QuadraticSpring needs k0 > 0 and c >= 0, both finite")

    def stiffness(self, ops: Ops, f: Expr) -> Expr:
        return self._evaluate(ops, f, derivatives=False)[0]

    def jet(self, ops: Ops, f: Expr) -> Jet:
        """k, dk/df = 2 c / k, d2k/df2 = -(dk/df)^2 / k inside; the exponential's below."""
        return self._evaluate(ops, f, derivatives=True)

    def _evaluate(self, ops: Ops, f: Expr, derivatives: bool) -> Jet:
        """The jet; only its value (the derivatives 0) without ``derivatives``."""
        # each branch gets an argument it is defined at, so derivatives are exact at f = 0
        k = ops.sqrt(self.k0**2 + 4.0 * self.c * ops.where(f >= 0.0, f, 0.0))
        below = _exp_continuation(
            ops, ops.where(f < 0.0, f, 0.0), 0.0, self.k0, 2.0 * self.c / self.k0
        )
        if not derivatives:
            return ops.where(f >= 0.0, k, below[0]), 0.0, 0.0
        dk = 2.0 * self.c / k
        return _select(ops, f >= 0.0, (k, dk, -dk * dk / k), below)

    def force(self, h: np.ndarray) -> np.ndarray:
        """Force at elongation h >= 0 (for plant models and tests)."""
        return self.k0 * h + self.c * h**2

    def elongation(self, f: np.ndarray) -> np.ndarray:
        """Elongation at force f >= 0, the inverse of :meth:`force`."""
        if self.c == 0:
            return f / self.k0
        return (np.sqrt(self.k0**2 + 4.0 * self.c * f) - self.k0) / (2.0 * self.c)


@dataclass(frozen=True, eq=False)
class PiecewiseSpring:
    """k_t(f) as a C1 piecewise cubic in f over the calibrated force range [f_lo, f_hi], with the
    continuations described in the module docstring. Built from a polynomial force-elongation law
    (:meth:`from_polynomial`) or from calibration points (:meth:`from_table`)."""

    breaks: np.ndarray
    coeffs: np.ndarray  # scipy PPoly layout (4, len(breaks) - 1)
    source: str = field(default="")

    @classmethod
    def from_ppoly(cls, pp: PPoly, source: str) -> PiecewiseSpring:
        k = pp(pp.x)
        if not np.all(np.isfinite(k)) or np.any(k <= 0):
            raise ValueError("the stiffness must be positive over the calibrated range")
        return cls(breaks=np.asarray(pp.x, float), coeffs=np.asarray(pp.c, float), source=source)

    @classmethod
    def from_polynomial(
        cls, coefficients: list[float], h_max: float, knots: int = 129
    ) -> PiecewiseSpring:
        """f(h) = sum_k a_k h^k on [0, h_max] (``coefficients`` = [a_0, a_1, ...]); it must be
        strictly increasing there. Knot values and slopes are exact: k = f'(h),
        dk/df = f''(h) / f'(h)."""
        poly = np.polynomial.Polynomial(np.asarray(coefficients, float))
        h = np.linspace(0.0, h_max, knots)
        k = poly.deriv(1)(h)
        # f' is smallest at an end or where f'' = 0: checked there, not only at the knots
        turns = np.clip(poly.deriv(2).roots().real, 0.0, h_max)
        if np.any(k <= 0) or np.any(poly.deriv(1)(turns) <= 0):
            raise ValueError("the polynomial f(h) must be strictly increasing on [0, h_max]")
        spline = CubicHermiteSpline(poly(h), k, poly.deriv(2)(h) / k)
        return cls.from_ppoly(spline, f"polynomial {list(coefficients)} on [0, {h_max}] m")

    @classmethod
    def from_table(cls, h: np.ndarray, f: np.ndarray, source: str = "table") -> PiecewiseSpring:
        """Calibration points (h_j, f_j), both strictly increasing. f(h) is interpolated by a
        monotone PCHIP; its slopes k_j at the points are then interpolated in f by a second PCHIP,
        so k_t(f) is C1 and stays between neighbouring calibrated stiffnesses."""
        h = np.asarray(h, float)
        f = np.asarray(f, float)
        if h.ndim != 1 or h.shape != f.shape or len(h) < 3:
            raise ValueError("a table needs at least 3 (h, f) points")
        if np.any(np.diff(h) <= 0) or np.any(np.diff(f) <= 0):
            raise ValueError("h and f must both be strictly increasing")
        k = PchipInterpolator(h, f).derivative()(h)
        return cls.from_ppoly(PchipInterpolator(f, k), source)

    def stiffness(self, ops: Ops, f: Expr) -> Expr:
        return self._evaluate(ops, f, derivatives=False)[0]

    def jet(self, ops: Ops, f: Expr) -> Jet:
        """k and its derivatives from one segment lookup: the cubic's, or the continuation's."""
        return self._evaluate(ops, f, derivatives=True)

    def _evaluate(self, ops: Ops, f: Expr, derivatives: bool) -> Jet:
        """The jet; only its value (the derivatives 0) without ``derivatives``."""
        lo, hi = float(self.breaks[0]), float(self.breaks[-1])
        # outside [lo, hi] the lookup gives an end piece, whose (finite) value is not selected
        inside = ops.piecewise_cubic(f, self.breaks, self.coeffs, derivatives)
        k_lo, s_lo = float(self.coeffs[3, 0]), float(self.coeffs[2, 0])
        dx = hi - float(self.breaks[-2])
        c = self.coeffs[:, -1]
        k_hi = float(((c[0] * dx + c[1]) * dx + c[2]) * dx + c[3])
        s_hi = float((3 * c[0] * dx + 2 * c[1]) * dx + c[2])
        below = _exp_continuation(ops, ops.where(f < lo, f, lo), lo, k_lo, s_lo)
        if s_hi >= 0:
            above = (k_hi + s_hi * (f - hi), s_hi, 0.0)
        else:
            above = _exp_continuation(ops, ops.where(f > hi, f, hi), hi, k_hi, s_hi)
        if not derivatives:
            return ops.where(f < lo, below[0], ops.where(f > hi, above[0], inside)), 0.0, 0.0
        return _select(ops, f < lo, below, _select(ops, f > hi, above, inside))


__all__ = [
    "Jet",
    "PiecewiseSpring",
    "QuadraticSpring",
    "SpringLaw",
]
