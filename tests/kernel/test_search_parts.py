"""The parts of the tree search one box at a time, on the 3-tendon finger's request with two
minima (one kernel coordinate, the polytope the interval [lo, hi], the minima at its ends:
J(hi) = 3.439 < J(lo) = 3.664), and on the Awiwi index (four kernel coordinates) where a
Hessian's 2-norm and Frobenius norm differ: the upper bound from the relaxation's point, the
convexity bound's test of its own error, the point-box bound and the certificate at its
tolerance, each at the boundary where its rule decides."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import forcedist.solvers.branch_bound as bb
from forcedist.kernel import Incumbent, linear_dual_bound, local_sqp, root_box
from forcedist.models import get_model
from forcedist.sampling import random_requests
from forcedist.solve import make_solver
from forcedist.solvers.branch_bound import GlobalOptions

FINGER = str(Path(__file__).resolve().parents[2] / "examples" / "finger-3t" / "hand.toml")


def _problem(name: str, index: int):
    model = get_model(name)
    req = random_requests(model, index + 1, seed=0)[index].validated(model.n)
    return make_solver("global", model).impl.problem(req)


def _root(prob):
    root = root_box(prob)
    assert root is not None
    return root[0], root[1]


def _sqp(prob, alpha, lo, hi, gamma=0.0):
    out = local_sqp(prob, alpha, lo, hi, gamma)
    assert out is not None
    return out


@pytest.fixture(scope="module")
def finger():
    """The problem and its root box (the polytope itself: one kernel coordinate)."""
    prob = _problem(FINGER, 3)
    lo, hi = _root(prob)
    assert prob.objective(hi) < prob.objective(lo)
    return prob, lo, hi


def test_the_relaxations_point_is_offered_as_a_point_not_a_minimum(finger):
    """At hi (a local minimum on the polytope's boundary, C alpha - h = 0 there) the local SQP
    gives back J(hi) itself, no improvement: hi is offered as a candidate, not a minimum."""
    prob, lo, hi = finger
    a_rel = hi.copy()
    assert float(np.max(prob.C @ a_rel - prob.h)) == 0.0
    assert _sqp(prob, a_rel, lo, hi)[1] == prob.objective(a_rel)
    inc = Incumbent(value=10.0)
    bb._offer_relaxation(prob, GlobalOptions(), inc, a_rel, (lo, hi))
    assert inc.value == prob.objective(a_rel) and inc.alpha is a_rel
    assert inc.minima == []


def test_a_relaxations_point_outside_the_polytope_is_not_offered(finger):
    """0.01 past hi J is lower than at hi, and the local SQP (from its projection, hi) does not
    reach it: the point violates a row by 0.0069 and is not a candidate."""
    prob, lo, hi = finger
    a_rel = hi + 0.01
    assert prob.objective(a_rel) < prob.objective(hi)
    assert 1e-3 < float(np.max(prob.C @ a_rel - prob.h)) < 1e-2
    inc = Incumbent(value=10.0)
    bb._offer_relaxation(prob, GlobalOptions(), inc, a_rel, (lo, hi))
    assert inc.value == 10.0 and inc.alpha is None


def test_a_relaxation_at_the_cutoff_is_not_tried(finger):
    """J(hi) = v exactly at the cutoff UB - tol / 2 (UB = 2v, tol = abs_gap = 2v, exact in
    binary): the box cannot improve the incumbent by half the gap, nothing is offered."""
    prob, lo, hi = finger
    v = prob.objective(hi)
    opts = GlobalOptions(rel_gap=0.0, abs_gap=2 * v)
    inc = Incumbent(value=2 * v)
    assert bb._cutoff(inc, opts) == v
    bb._offer_relaxation(prob, opts, inc, hi.copy(), (lo, hi))
    assert inc.value == 2 * v and inc.alpha is None


def test_the_convexity_bound_is_tried_only_below_the_margin(finger):
    """On the box [hi - 0.5, hi] (sum w_j^2 = 0.25 exactly) with a margin UB - lb = 1: gamma =
    32 puts the alphaBB error gamma sum w_j^2 / 8 exactly at the margin, and the bound is not
    computed (lb comes back unchanged); gamma = 28.8 puts it at 0.9 of the margin, and lb is the
    convexified minimum plus its linearisation's dual bound, as computed here."""
    prob, _, hi = finger
    box = (hi - 0.5, hi.copy())
    assert float(((box[1] - box[0]) ** 2).sum()) == 0.25
    opts, a_rel = GlobalOptions(), 0.5 * (box[0] + box[1])
    inc = Incumbent(value=-99.0)
    assert bb._convexity_bound(prob, opts, inc, -100.0, a_rel, box, 32.0) == -100.0
    a_hat, val, g, lam = _sqp(prob, a_rel, *box, 28.8)
    expected = val + linear_dual_bound(prob, g, a_hat, lam, *box)
    assert expected > -100.0
    assert bb._convexity_bound(prob, opts, inc, -100.0, a_rel, box, 28.8) == expected
    assert inc.value == -99.0  # J >= 0: nothing below the stand-in incumbent


def test_the_convexity_bounds_minimiser_is_offered_as_a_minimum(finger):
    """With the incumbent at the worse minimum lo, the convexified search of [hi - 0.5, hi]
    (gamma = 1/16: J's slope -0.059 at hi outweighs the alphaBB term's gamma w / 2) reaches
    hi: offered at its true J, and kept as a second distinct minimum."""
    prob, lo, hi = finger
    opts = GlobalOptions()
    inc = Incumbent()
    inc.offer(prob, lo, prob.objective(lo), opts.minimum_tol)
    box = (hi - 0.5, hi.copy())
    bb._convexity_bound(prob, opts, inc, 0.0, 0.5 * (box[0] + box[1]), box, 0.0625)
    assert inc.alpha is not None and inc.value == prob.objective(inc.alpha)
    assert abs(inc.alpha[0] - hi[0]) < 1e-6
    assert [v for v, _ in inc.minima] == [prob.objective(lo), inc.value]


def test_the_point_bound_is_the_centre_less_first_and_second_order():
    """On the Awiwi index (r = 4): J(c) - |g(c)| . rad - ||H(c)||_2 |rad|^2 over a small box
    with unequal sides, the 2-norm of H (not its Frobenius norm), and never below lb."""
    prob = _problem("awiwi-index", 0)
    lo, hi = _root(prob)
    centre = 0.5 * (lo + hi)
    radius = 1e-3 * np.arange(1.0, prob.r + 1)
    J, g, H = prob.derivatives(centre)
    assert np.linalg.norm(H, 2) < 0.99 * np.linalg.norm(H)
    expected = J - float(np.abs(g) @ radius) - float(np.linalg.norm(H, 2)) * float(radius @ radius)
    box = (centre - radius, centre + radius)
    assert bb._point_bound(prob, -math.inf, box) == pytest.approx(expected, rel=1e-12)
    assert bb._point_bound(prob, expected + 1.0, box) == expected + 1.0


def test_a_gap_equal_to_the_tolerance_is_certified():
    """gap = 0.25 = abs_gap exactly (UB 1, LB 0.75): certified; a gap one step above is not."""
    opts = GlobalOptions(rel_gap=0.0, abs_gap=0.25)
    inc = Incumbent(value=1.0)
    info = bb._certificate(inc, opts, 0.75, nodes=3, stopped=False, tiny=0)
    assert info["gap"] == 0.25 and info["certified"] is True
    above = bb._certificate(inc, opts, math.nextafter(0.75, 0.0), nodes=3, stopped=False, tiny=0)
    assert above["certified"] is False
