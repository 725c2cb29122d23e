"""The spring laws of :mod:`forcedist.springs` against their closed forms (the quadratic spring
and its continuation below f = 0, the force-elongation law), the constructors' checks, and the
value-only and jet paths of both laws at the points where their branches meet."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.interpolate import PPoly

from forcedist.backend import CASADI
from forcedist.springs import PiecewiseSpring, QuadraticSpring

K0, C = 1000.0, 4.0e6


def evaluate(law, f, jet: bool = False, ad: bool = False) -> np.ndarray:
    """Rows (k, dk/df, d2k/df2) at the forces f: the law's jet, the value path differentiated
    by CasADi (``ad``), or the value alone."""
    x = ca.SX.sym("f")
    if jet:
        out = [ca.SX(v) for v in law.jet(CASADI, x)]
    else:
        k = law.stiffness(CASADI, x)
        out = [k, ca.gradient(k, x), ca.gradient(ca.gradient(k, x), x)] if ad else [k]
    fn = ca.Function("law", [x], [ca.vertcat(*out)])
    return np.array([np.asarray(fn(v)).ravel() for v in f])


def quadratic_jet(f: float) -> list[float]:
    if f >= 0:
        k = np.sqrt(K0**2 + 4 * C * f)
        return [k, 2 * C / k, -((2 * C / k) ** 2) / k]
    rate = 2 * C / K0**2
    k = K0 * np.exp(rate * f)
    return [k, rate * k, rate**2 * k]


@pytest.mark.parametrize(
    ("k0", "c"),
    [
        (0.0, 1.0),
        (-1.0, 1.0),
        (np.inf, 1.0),
        (np.nan, 1.0),
        (1.0, -1.0),
        (1.0, np.inf),
        (1.0, np.nan),
    ],
)
def test_quadratic_spring_refuses_bad_constants(k0, c):
    with pytest.raises(ValueError, match=r"^QuadraticSpring needs k0 > 0 and c >= 0, both finite$"):
        QuadraticSpring(k0, c)


def test_quadratic_spring_closed_form():
    """sqrt(k0^2 + 4 c f) from f = 0 on (the jet's second derivative there is the square
    root's, negative), k0 exp(2 c f / k0^2) below; value, jet and automatic derivatives."""
    law = QuadraticSpring(K0, C)
    f = np.array([-80.0, -1.0, -1e-9, 0.0, 1e-9, 0.5, 50.0, 120.0])
    expected = np.array([quadratic_jet(x) for x in f])
    np.testing.assert_allclose(evaluate(law, f, jet=True), expected, rtol=1e-12)
    np.testing.assert_allclose(evaluate(law, f, ad=True), expected, rtol=1e-9)
    np.testing.assert_allclose(evaluate(law, f)[:, 0], expected[:, 0], rtol=1e-14)
    assert evaluate(law, [0.0], jet=True)[0, 2] < 0


def test_a_linear_spring():
    soft = QuadraticSpring(0.5, 0.0)  # any k0 > 0, also below 1 N/m
    np.testing.assert_allclose(evaluate(soft, [-5.0, 0.0, 7.0]).ravel(), [0.5] * 3)
    law = QuadraticSpring(K0, 0.0)
    np.testing.assert_allclose(evaluate(law, [-5.0, 0.0, 7.0], jet=True), [[K0, 0, 0]] * 3)
    np.testing.assert_allclose(law.elongation(np.array([0.0, 50.0])), [0.0, 0.05])


def test_force_and_elongation_are_inverse():
    law = QuadraticSpring(K0, C)
    h = np.array([0.0, 1e-4, 2e-3, 5e-3])
    np.testing.assert_allclose(law.force(h), K0 * h + C * h**2, rtol=1e-15)
    np.testing.assert_allclose(law.elongation(law.force(h)), h, rtol=1e-12, atol=1e-18)
    assert law.force(np.array([2e-3]))[0] == pytest.approx(2.0 + 16.0)


def test_piecewise_constructors_check_their_input():
    bad = PPoly(np.array([[0.0], [0.0], [-1.0], [1.0]]), np.array([0.0, 2.0]))  # k(2) = -1
    with pytest.raises(
        ValueError, match=r"^the stiffness must be positive over the calibrated range$"
    ):
        PiecewiseSpring.from_ppoly(bad, "x")
    zero = PPoly(np.array([[0.0], [0.0], [-0.5], [1.0]]), np.array([0.0, 2.0]))  # k(2) = 0
    with pytest.raises(
        ValueError, match=r"^the stiffness must be positive over the calibrated range$"
    ):
        PiecewiseSpring.from_ppoly(zero, "x")
    nan = PPoly(np.array([[0.0], [0.0], [np.nan], [1.0]]), np.array([0.0, 2.0]))
    with pytest.raises(
        ValueError, match=r"^the stiffness must be positive over the calibrated range$"
    ):
        PiecewiseSpring.from_ppoly(nan, "x")
    with pytest.raises(
        ValueError, match=r"^the polynomial f\(h\) must be strictly increasing on \[0, h_max\]$"
    ):
        PiecewiseSpring.from_polynomial([0.0, 20000.0, -1.0e6], 0.011)
    h, f = np.array([0.0, 1e-3, 2e-3, 3e-3]), np.array([0.0, 5.0, 12.0, 30.0])
    for hh, ff in ((h[:2], f[:2]), (h, f[:3]), (h[None], f[None])):
        with pytest.raises(ValueError, match=r"^a table needs at least 3 \(h, f\) points$"):
            PiecewiseSpring.from_table(hh, ff)
    repeated = (h, np.r_[f[:3], f[2]]), (np.r_[h[:3], h[2]], f)
    for hh, ff in ((h[[0, 2, 1, 3]], f), (h, f[[0, 2, 1, 3]]), *repeated):
        with pytest.raises(ValueError, match=r"^h and f must both be strictly increasing$"):
            PiecewiseSpring.from_table(hh, ff)
    law = PiecewiseSpring.from_table(list(h), list(f))
    assert law.source == "table"
    fine = PiecewiseSpring.from_table(h, np.array([0.0, 0.25, 0.5, 0.75]))  # steps below 1 N
    assert fine.breaks.tolist() == [0.0, 0.25, 0.5, 0.75]
    assert PiecewiseSpring.from_table(h[:3], f[:3], "t1.csv").source == "t1.csv"


def test_polynomial_law_knots_and_source():
    """k = f'(h) at the knots (the default 129, or as asked); a softening polynomial that
    stays increasing up to h_max."""
    law = PiecewiseSpring.from_polynomial([0.0, 20000.0, -1.0e6], 0.009)
    assert law.breaks.size == 129
    assert law.source == "polynomial [0.0, 20000.0, -1000000.0] on [0, 0.009] m"
    h = np.linspace(0.0, 0.009, 129)
    np.testing.assert_allclose(law.breaks, 20000.0 * h - 1.0e6 * h**2, rtol=1e-13, atol=1e-12)
    k = evaluate(law, law.breaks, jet=True)
    np.testing.assert_allclose(k[:, 0], 20000.0 - 2.0e6 * h, rtol=1e-12)
    np.testing.assert_allclose(k[:, 1], -2.0e6 / (20000.0 - 2.0e6 * h), rtol=1e-9)
    small = PiecewiseSpring.from_polynomial([0.0, 1000.0, 4.0e6], 0.005, knots=5)
    assert small.breaks.size == 5


def test_piecewise_continuations_meet_the_table_at_its_ends():
    """Below the first break: k(lo) exp(s (f - lo) / k(lo)); above the last: linear with the
    end slope when it is >= 0, else the exponential form. Value-only and jet paths agree,
    and at the ends themselves the jet is the cubic's."""
    rising = PiecewiseSpring.from_polynomial([0.0, 1000.0, 4.0e6], 0.005, knots=9)
    falling = PiecewiseSpring.from_polynomial([0.0, 20000.0, -1.0e6], 0.009, knots=9)
    for law in (rising, falling):
        lo, hi = law.breaks[0], law.breaks[-1]
        at = evaluate(law, [lo, hi], jet=True)
        (k_lo, s_lo, _), (k_hi, s_hi, _) = at
        f = np.array([lo - 30.0, lo - 1.0, hi + 1.0, hi + 30.0])
        jet = evaluate(law, f, jet=True)
        for row, x in zip(jet[:2], f[:2], strict=True):
            e = np.exp(s_lo * (x - lo) / k_lo)
            np.testing.assert_allclose(row, [k_lo * e, s_lo * e, s_lo**2 / k_lo * e], rtol=1e-9)
        for row, x in zip(jet[2:], f[2:], strict=True):
            if s_hi >= 0:
                expected = [k_hi + s_hi * (x - hi), s_hi, 0.0]
            else:
                e = np.exp(s_hi * (x - hi) / k_hi)
                expected = [k_hi * e, s_hi * e, s_hi**2 / k_hi * e]
            np.testing.assert_allclose(row, expected, rtol=1e-9, atol=1e-12)
        grid = np.r_[f, lo, hi, np.linspace(lo, hi, 17)]
        np.testing.assert_allclose(
            evaluate(law, grid)[:, 0], evaluate(law, grid, jet=True)[:, 0], rtol=1e-14
        )
        np.testing.assert_allclose(
            evaluate(law, grid, ad=True), evaluate(law, grid, jet=True), rtol=1e-9, atol=1e-9
        )
        c_lo, c_hi = law.coeffs[:, 0], law.coeffs[:, -1]
        dx = hi - law.breaks[-2]
        assert at[0, 2] == pytest.approx(2 * c_lo[1], rel=1e-12)
        assert at[1, 2] == pytest.approx(6 * c_hi[0] * dx + 2 * c_hi[1], rel=1e-9)
    assert evaluate(rising, [rising.breaks[-1]], jet=True)[0, 1] > 0
    assert evaluate(falling, [falling.breaks[-1]], jet=True)[0, 1] < 0
