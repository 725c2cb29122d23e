"""The local search's parts on the 3-tendon finger's request with two minima (one kernel
coordinate; the ends of the polytope are the minima, J = 3.664 and 3.439, a maximum between):
the local-minimum test at its tolerances, the incumbent's rules for distinct minima, the starts
of the local searches, and the SQP with the alphaBB term against a dense scan of the function
it minimises."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import forcedist.kernel.local as kernel_local
from forcedist.kernel import Incumbent, is_local_minimum, local_searches, local_sqp, root_box
from forcedist.models import get_model
from forcedist.sampling import random_requests
from forcedist.solve import make_solver

FINGER = str(Path(__file__).resolve().parents[2] / "examples" / "finger-3t" / "hand.toml")


@pytest.fixture(scope="module")
def finger():
    """The problem, its root box and the maximum of J between the two minima."""
    model = get_model(FINGER)
    req = random_requests(model, 4, seed=0)[3].validated(model.n)
    prob = make_solver("global", model).impl.problem(req)
    lo, hi, extremes = root_box(prob)
    top = minimize_scalar(
        lambda a: -prob.objective(np.array([a])),
        bounds=(lo[0] + 1e-3, hi[0] - 1e-3),
        method="bounded",
        options={"xatol": 1e-10},
    ).x
    return prob, lo, hi, extremes, np.array([top])


def test_the_local_minimum_test_at_its_tolerances(finger):
    """5 inside the upper end no row is active: the first-order test is |g| <= tol (1 + |g|),
    so it passes at 1.01 times |g| / (1 + |g|) and fails at 0.99 times (the curvature there,
    -0.0084, within both tolerances). At the maximum (g = 0) the curvature test is
    H >= -tol max(1, |H|): |H| = 0.0014 passes at tol 0.002 and fails at 0.001; with J
    scaled by 1e4 (|H| = 13.8 > 1) it is relative: passes at tol 1.1, fails at 0.9."""
    prob, _, hi, _, top = finger
    inside = hi - 5.0
    _, g, H = prob.derivatives(inside)
    assert -0.01 < H[0, 0] < 0 and abs(g[0]) > 0.05
    edge = abs(g[0]) / (1 + abs(g[0]))
    assert is_local_minimum(prob, inside, 1.01 * edge)
    assert not is_local_minimum(prob, inside, 0.99 * edge)
    curvature = prob.derivatives(top)[2][0, 0]
    assert -0.002 < curvature < -0.001
    assert is_local_minimum(prob, top, 0.002)
    assert not is_local_minimum(prob, top, 0.001)
    steep = dataclasses.replace(prob, w=100.0 * prob.w)
    assert steep.derivatives(top)[2][0, 0] == pytest.approx(1e4 * curvature)
    assert is_local_minimum(steep, top, 1.1)
    assert not is_local_minimum(steep, top, 0.9)


def test_the_incumbent_keeps_the_best_point_and_distinct_minima(finger):
    """Minima are one when their forces are within tol or their values within 1e-6 relative
    (1e-9 absolute below 1e-3); the best point is the first of equal values; a point that
    is not a local minimum (the maximum), or not offered as one, is a candidate only."""
    prob, lo, hi, _, top = finger

    def kept(*offers, tol=1e-5):
        inc = Incumbent()
        for alpha, value in offers:
            inc.offer(prob, alpha, value, tol)
        return inc

    same_value = kept((hi, 3.0), (lo, 3.0))
    assert len(same_value.minima) == 1 and same_value.value == 3.0
    assert same_value.alpha is hi
    assert len(kept((hi, 3.0), (hi, 4.0), tol=0.0).minima) == 1
    assert len(kept((hi, 3.0), (lo, 4.0), tol=0.0).minima) == 2
    assert len(kept((hi, 10.0), (lo, 10.0 + 5e-6)).minima) == 1
    assert len(kept((hi, 10.0), (lo, 10.0 + 2e-5)).minima) == 2
    assert len(kept((hi, 0.01), (lo, 0.01 + 1e-7)).minima) == 2
    assert len(kept((hi, 1e-4), (lo, 1e-4 + 5e-10)).minima) == 1
    assert len(kept((hi, 1e-4), (lo, 1e-4 + 2e-9)).minima) == 2
    best = kept((hi, 3.0), (lo, 2.0))
    assert best.value == 2.0 and best.alpha is lo
    assert [v for v, _ in best.minima] == [3.0, 2.0]
    np.testing.assert_array_equal(best.minima[1][1], prob.forces(lo))
    candidate = kept((hi, 3.0), (top, 1.0))
    assert candidate.value == 1.0 and len(candidate.minima) == 1
    inc = Incumbent()
    inc.offer(prob, lo, 2.0, 1e-5, minimum=False)
    assert inc.value == 2.0 and inc.minima == []


def test_the_local_searches_start_where_documented(finger, monkeypatch):
    """The given starts, the centre of the extreme points, the extreme points, and the same
    pulled 10 % to the centre, in that order."""
    prob, lo, hi, extremes, _ = finger
    seen = []
    monkeypatch.setattr(kernel_local, "local_sqp", lambda p, a0, *rest: seen.append(a0))
    start = np.array([100.0])
    inc = local_searches(prob, lo, hi, extremes, [start], 1e-5)
    centre = 0.5 * (extremes[0] + extremes[1])
    expected = [start, centre, *extremes, *(0.9 * p + 0.1 * centre for p in extremes)]
    assert len(seen) == len(expected) == 6
    for got, want in zip(seen, expected, strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-15)
    assert inc.alpha is None


def test_the_sqp_with_the_alphabb_term_minimises_it(finger):
    """J + gamma/2 (a - lo)(a - hi) with gamma = 1.5 max(0, -min J''): convex on the box, its
    minimum inside; from either end and the middle the SQP reaches the scan's minimum, and
    returns that function's value and gradient (zero there)."""
    prob, lo, hi, _, _ = finger
    alpha = np.linspace(lo[0], hi[0], 2001)
    curvature = min(prob.derivatives(np.array([a]))[2][0, 0] for a in alpha)
    gamma = -1.5 * curvature
    assert gamma > 0.05

    def convexified(a):
        return prob.objective(a) + 0.5 * gamma * float((a - lo) @ (a - hi))

    scan = np.array([convexified(np.array([a])) for a in alpha])
    assert 0 < scan.argmin() < len(alpha) - 1
    for a0 in (lo, hi, 0.5 * (lo + hi)):
        out = local_sqp(prob, a0, lo, hi, gamma)
        assert out is not None
        a, value, g, lam = out
        assert value == pytest.approx(convexified(a), rel=1e-12)
        assert value <= scan.min() + 1e-9
        assert abs(a[0] - alpha[scan.argmin()]) <= 2 * (alpha[1] - alpha[0])
        grad = prob.derivatives(a)[1] + gamma * (a - 0.5 * (lo + hi))
        np.testing.assert_allclose(g, grad, rtol=1e-9, atol=1e-12)
        assert abs(g[0]) <= 1e-6
        np.testing.assert_array_equal(lam, np.zeros(prob.m))


def test_the_sqp_on_a_box_outside_the_polytope_has_no_answer(finger):
    prob, _, hi, _, _ = finger
    assert local_sqp(prob, hi + 1.5, hi + 1.0, hi + 2.0) is None
