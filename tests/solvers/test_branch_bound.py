"""The parts of the certified global solver (:mod:`forcedist.kernel`,
:mod:`forcedist.solvers.branch_bound`) one by one,
on the small example hands (the 3-tendon finger: one kernel coordinate, two local minima on
ordinary requests; the sheath hand: two): the kernel form against the judge, each bound
against the function it bounds, the local-minimum test, and the tree on its own where the
local searches miss the global minimum.
Measured: 1 s in the full suite (CI, 2026-12-18: 2 cores, two xdist workers, builds cached
by the files before it in its worker)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog, minimize_scalar

import forcedist.qp.dense as dense
import forcedist.solvers.branch_bound as bb
from forcedist.bench.suites import max_torque_along
from forcedist.errors import UsageError
from forcedist.judging import judge
from forcedist.kernel import is_local_minimum, local_minima, root_box, stationarity
from forcedist.models import get_model
from forcedist.problem import Request, Status
from forcedist.sampling import random_requests
from forcedist.solve import make_solver
from forcedist.solvers.branch_bound import GlobalOptions

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
FINGER = str(EXAMPLES / "finger-3t" / "hand.toml")
SHEATH = str(EXAMPLES / "sheath-hand" / "hand.toml")


@pytest.fixture(scope="module")
def finger():
    model = get_model(FINGER)
    return model, make_solver("global", model)


@pytest.fixture(scope="module")
def two_minima(finger):
    """Request 3 of seed 0: two local minima, both at an end of the polytope (J = 3.664 at
    the lower end, the global 3.439 at the upper); the problem and a dense scan of J."""
    model, solver = finger
    req = random_requests(model, 4, seed=0)[3]
    prob = solver.impl.problem(req.validated(model.n))
    lo, hi, _ = root_box(prob)
    alpha = np.linspace(lo[0], hi[0], 2001)
    J = np.array([prob.objective(np.array([a])) for a in alpha])
    return req, prob, alpha, J


def test_the_kernel_form_is_the_judges_objective(finger):
    """J(alpha) is the judge's objective at the forces f0 + W alpha, which give the torque
    exactly; on the thumb at a joint position away from q_nominal (its coupling depends on
    q: the second-derivative term B) and on the finger."""
    thumb = get_model("awiwi-thumb")
    rng = np.random.default_rng(3)
    for model, q_range in ((thumb, 0.4), (finger[0], 0.0)):
        solver = make_solver("global", model)
        for req in random_requests(model, 2, seed=4, q_range=q_range):
            req = req.validated(model.n)
            assert (req.q is not None) == (q_range > 0)
            prob = solver.impl.problem(req)
            _, _, extremes = root_box(prob)
            for _ in range(3):
                alpha = rng.dirichlet(np.ones(len(extremes))) @ np.array(extremes)
                f = prob.forces(alpha)
                m = judge(model, req, f)
                assert m.tau_error <= 1e-9 and m.bound_violation <= 1e-9
                assert prob.objective(alpha) == pytest.approx(m.objective, rel=1e-9)


@pytest.mark.parametrize("symmetric", [True, False])
def test_the_kernel_form_weights_the_entries_as_the_judge(symmetric):
    """With an element-wise weight W (symmetric: each off-diagonal pair once, times sqrt 2;
    otherwise every entry), J is the judge's weighted objective."""
    model = get_model("awiwi-index")
    W = np.array(
        [[1.0, 2.0, 0.5, 1.0], [2.0, 3.0, 1.0, 0.0], [0.5, 1.0, 1.0, 4.0], [1.0, 0.0, 4.0, 2.0]]
    )
    if not symmetric:
        W[0, 1], W[3, 2] = 0.25, 1.5
    solver = make_solver("global", model, options={"weight": W.tolist()})
    req = random_requests(model, 1, seed=6)[0].validated(model.n)
    prob = solver.impl.problem(req)
    _, _, extremes = root_box(prob)
    alpha = np.mean(extremes, axis=0)
    expected = judge(model, req, prob.forces(alpha), W).objective
    assert expected != pytest.approx(judge(model, req, prob.forces(alpha)).objective)
    assert prob.objective(alpha) == pytest.approx(expected, rel=1e-9)


def test_derivatives_are_those_of_the_objective(two_minima):
    """Gradient and Hessian against central differences of J (and of the gradient)."""
    sheath = get_model(SHEATH)
    prob2 = make_solver("global", sheath).impl.problem(random_requests(sheath, 1, seed=1)[0])
    _, _, ext2 = root_box(prob2)
    cases = [(two_minima[1], np.array([90.0])), (prob2, np.mean(ext2, axis=0))]
    for prob, alpha in cases:
        J, g, H = prob.derivatives(alpha)
        assert prob.objective(alpha) == J
        h = 1e-4
        for j in range(prob.r):
            e = np.zeros(prob.r)
            e[j] = h
            fd = (prob.objective(alpha + e) - prob.objective(alpha - e)) / (2 * h)
            assert g[j] == pytest.approx(fd, rel=1e-5, abs=1e-9)
            fd2 = (prob.derivatives(alpha + e)[1] - prob.derivatives(alpha - e)[1]) / (2 * h)
            np.testing.assert_allclose(H[:, j], fd2, rtol=1e-4, atol=1e-8)


def test_root_box_is_the_polytope(two_minima):
    """The kernel coordinate's range: at each end a force is at a bound; beyond it, not
    feasible. Two extreme points per kernel coordinate."""
    _, prob, *_ = two_minima
    lo, hi, points = root_box(prob)
    assert len(points) == 2 and points[0][0] == lo[0] and points[1][0] == hi[0]
    for a, out in ((lo, -1e-6), (hi, 1e-6)):
        f = prob.forces(a)
        slack = np.minimum(f - prob.f_min, prob.f_max - f)
        assert abs(slack.min()) <= 1e-9
        g = prob.forces(a + out)
        assert np.minimum(g - prob.f_min, prob.f_max - g).min() < 0


def test_local_minima_and_the_local_minimum_test(two_minima):
    """The two ends are the local minima (the scan's); between them J has a maximum, which
    is stationary but not a minimum; a point on a convex slope is not stationary."""
    _, prob, alpha, J = two_minima
    assert J[0] == pytest.approx(3.66440187, rel=1e-7) and J[-1] == pytest.approx(3.43924576)
    assert local_minima(prob) == pytest.approx([J[-1], J[0]], rel=1e-9)
    for a in (alpha[0], alpha[-1]):
        assert is_local_minimum(prob, np.array([a]))
        assert stationarity(prob, np.array([a])) <= 1e-9
    top = minimize_scalar(
        lambda a: -prob.objective(np.array([a])),
        bounds=(alpha[1], alpha[-2]),
        method="bounded",
        options={"xatol": 1e-10},
    ).x
    assert stationarity(prob, np.array([top])) <= 1e-6
    assert not is_local_minimum(prob, np.array([top]))
    curvature = np.array([prob.derivatives(np.array([a]))[2][0, 0] for a in alpha])
    convex = np.flatnonzero(curvature[1:-1] > 0) + 1
    assert convex.size
    slope = np.array([alpha[convex[len(convex) // 2]]])
    grad = np.linalg.norm(prob.derivatives(slope)[1])
    assert stationarity(prob, slope) == pytest.approx(grad / (1 + grad), rel=1e-12)
    assert grad > 1e-3
    assert not is_local_minimum(prob, slope)


def test_rows_within_the_tolerance_count_as_active(two_minima):
    """The upper end is a minimum on its bound: a point 0.5 x 1e-7 (1 + |h_i|) inside it is
    still stationary and a minimum (the row is active); one 1e-7 (1.5 + |h_i|) or 1.5 x the
    tolerance inside is not."""
    _, prob, alpha, _ = two_minima
    top = np.array([alpha[-1]])
    i = int(np.argmin(prob.h - prob.C @ top))
    tol = 1e-7 * (1 + abs(prob.h[i]))
    for share, active in ((0.5, True), (1 + 0.5 / (1 + abs(prob.h[i])), False), (1.5, False)):
        a = top - share * tol / abs(prob.C[i, 0])
        slack = prob.h - prob.C @ a
        assert slack[i] == pytest.approx(share * tol, rel=1e-6)
        assert (stationarity(prob, a) <= 1e-9) == active
        assert is_local_minimum(prob, a) == active


def test_the_linear_dual_bound_is_below_the_lps_minimum(two_minima):
    """min g^T (a - alpha) over a box and the polytope (HiGHS) is never below the dual bound,
    whatever the multipliers; with none (lam = 0) and a box inside the polytope it is the
    box's minimum exactly."""
    sheath = get_model(SHEATH)
    prob = make_solver("global", sheath).impl.problem(random_requests(sheath, 1, seed=1)[0])
    lo, hi, extremes = root_box(prob)
    centre = np.mean(extremes, axis=0)
    rng = np.random.default_rng(9)
    tight = 0
    for _ in range(30):
        blo = centre - rng.uniform(0.1, 1.0, prob.r) * (centre - lo)
        bhi = centre + rng.uniform(0.1, 1.0, prob.r) * (hi - centre)
        a0 = centre + 0.1 * rng.uniform(-1, 1, prob.r) * (bhi - blo)
        g = rng.normal(size=prob.r)
        res = linprog(g, A_ub=prob.C, b_ub=prob.h, bounds=list(zip(blo, bhi, strict=True)))
        assert res.status == 0
        exact = float(g @ (res.x - a0))
        for lam in (np.zeros(prob.m), rng.normal(size=prob.m), np.abs(rng.normal(size=prob.m))):
            assert bb.linear_dual_bound(prob, g, a0, lam, blo, bhi) <= exact + 1e-9
        # at HiGHS's multipliers of the force rows (W a <= upper, then -W a <= -lower) the
        # bound is the minimum itself (strong duality)
        duals = res.ineqlin.marginals
        lam = duals[prob.m :] - duals[: prob.m]
        assert bb.linear_dual_bound(prob, g, a0, lam, blo, bhi) == pytest.approx(
            exact, rel=1e-7, abs=1e-9
        )
        tight += bool(np.any(lam != 0))
    assert tight >= 5
    box_lo, box_hi = centre - 1e-3, centre + 1e-3
    g = np.array([1.0, -2.0])
    expected = float(g @ (np.where(g > 0, box_lo, box_hi) - centre))
    bound = bb.linear_dual_bound(prob, g, centre, np.zeros(prob.m), box_lo, box_hi)
    assert bound == pytest.approx(expected, rel=1e-12)


def test_box_bounds_are_below_the_function_on_the_box(two_minima):
    """On sub-boxes of the finger's polytope: the envelope bound is below min J on the box,
    its alpha in the box; the Hessian floor is below J'' on the box; tightening keeps every
    feasible point and gives the forces' ranges."""
    _, prob, alpha, J = two_minima
    curvature = np.array([prob.derivatives(np.array([a]))[2][0, 0] for a in alpha])
    rng = np.random.default_rng(2)
    for _ in range(12):
        i, j = np.sort(rng.choice(len(alpha), 2, replace=False))
        blo, bhi = alpha[i : i + 1], alpha[j : j + 1]
        box = bb.tighten(prob, blo, bhi)
        assert box is not None
        tlo, thi, f_lo, f_hi = box
        assert tlo[0] <= blo[0] + 1e-9 and thi[0] >= bhi[0] - 1e-9
        ends = np.array([prob.forces(blo), prob.forces(bhi)])
        np.testing.assert_allclose(f_lo, ends.min(0), atol=1e-9)
        np.testing.assert_allclose(f_hi, ends.max(0), atol=1e-9)
        ranges = [
            law.derivative_ranges(a, b) for law, a, b in zip(prob.laws, f_lo, f_hi, strict=True)
        ]
        env = bb.envelope_bound(prob, tlo, thi, f_lo, f_hi, ranges)
        assert env is not None
        lb, a_rel = env
        assert lb <= J[i : j + 1].min() + 1e-9
        assert tlo[0] - 1e-9 <= a_rel[0] <= thi[0] + 1e-9
        floor = bb.hessian_floor(prob, tlo, thi, f_lo, f_hi, ranges)
        assert floor <= curvature[i : j + 1].min() + 1e-9
    assert not bb.is_empty(prob, alpha[:1], alpha[-1:])


def test_tightening_drops_and_shrinks_boxes(two_minima):
    _, prob, alpha, _ = two_minima
    lo, hi = alpha[:1], alpha[-1:]
    assert bb.tighten(prob, hi + 1.0, hi + 2.0) is None
    assert bb.tighten(prob, lo - 2.0, lo - 1.0) is None
    assert bb.is_empty(prob, hi + 1.0, hi + 2.0)
    tlo, thi, _, _ = bb.tighten(prob, lo - 5.0, hi + 5.0)
    np.testing.assert_allclose([tlo[0], thi[0]], [lo[0], hi[0]], rtol=1e-9)


@pytest.mark.parametrize(
    ("hand", "index"),
    [(FINGER, 3), (SHEATH, 0), (SHEATH, 1)],
    ids=["finger-3t-3", "sheath-hand-0", "sheath-hand-1"],
)
def test_the_tree_finds_the_global_minimum_the_local_searches_miss(hand, index, monkeypatch):
    """The local searches before the tree restricted to one start, the worst local minimum:
    the tree itself must find the global one (a lower minimum found by the unrestricted
    searches, certified within 100 nodes), with a lower bound below it and within the gap
    tolerance."""
    model = get_model(hand)
    solver = make_solver("global", model, options={"max_nodes": 100})
    req = random_requests(model, 4, seed=0)[index]
    prob = solver.impl.problem(req.validated(model.n))
    found = bb.local_searches(prob, *root_box(prob), [], 1e-5)
    assert len(found.minima) >= 2
    J_best = min(v for v, _ in found.minima)
    J_worst, f_worst = max(found.minima, key=lambda m: m[0])
    assert J_worst > 1.05 * J_best
    start = prob.W.T @ (f_worst - prob.f0)
    searches = bb.local_searches
    monkeypatch.setattr(
        bb,
        "local_searches",
        lambda p, lo, hi, e, s, tol, *deadline: searches(p, lo, hi, [start], [], tol, *deadline),
    )
    assert bb.local_searches(prob, *root_box(prob), [], 1e-5).value == pytest.approx(J_worst)
    result = solver.run(req)
    assert result.status == Status.SOLVED and result.info["certified"]
    assert result.info["stopped"] is False and result.info["point_boxes"] == 0
    J = result.metrics.objective
    assert pytest.approx(J_best, rel=1e-9) == J
    lb = result.info["lower_bound"]
    assert lb <= J_best and J - lb <= max(1e-6 * J, 1e-9)
    assert result.info["gap"] == pytest.approx(J - lb, rel=1e-6, abs=1e-15)
    assert result.info["rel_gap"] == pytest.approx(result.info["gap"] / J, rel=1e-9, abs=1e-300)


def test_without_the_envelope_bound_the_convexity_bound_certifies(finger, monkeypatch):
    """The envelope QP failing on every box (its bound None): each box is checked for
    feasible points (HiGHS) and bounded by the convexity bound alone, which still certifies
    the optimum (the tree's: without the linearised bound, which certifies this one at the
    root)."""
    model, _ = finger
    solver = make_solver("global", model, options={"linearized": False})
    req = random_requests(model, 4, seed=0)[1]
    ref = solver.run(req)
    monkeypatch.setattr(bb, "envelope_bound", lambda *a: None)
    calls = []
    empty = bb.is_empty
    monkeypatch.setattr(bb, "is_empty", lambda *a: calls.append(1) or empty(*a))
    result = solver.run(req)
    assert result.status == Status.SOLVED and result.info["certified"] and calls
    assert result.metrics.objective == pytest.approx(ref.metrics.objective, rel=1e-9)
    assert result.info["lower_bound"] <= result.metrics.objective
    assert result.metrics.objective - result.info["lower_bound"] <= 1e-6 * ref.metrics.objective


def test_answers_are_exactly_in_bounds(finger):
    """Optima at an end of the polytope: f0 + W alpha misses a bound by rounding (request 7
    falls 7e-15 N below f_min); the answer is clipped into the bounds. With one kernel
    coordinate the bounds are tight: each request is certified within 10 nodes."""
    model, _ = finger
    solver = make_solver("global", model, options={"max_nodes": 10})
    for req in random_requests(model, 12, seed=0):
        result = solver.run(req)
        assert result.status == Status.SOLVED
        assert result.metrics.bound_violation == 0.0
        assert result.metrics.tau_error <= 1e-9


def test_minima_and_objective_are_reported(finger, two_minima):
    _, solver = finger
    req, _, _, J = two_minima
    result = solver.run(req)
    assert result.info["minima"] == pytest.approx([J[-1], J[0]], rel=1e-9)
    assert result.info["objective"] == pytest.approx(J[-1], rel=1e-9)
    assert result.iterations == result.info["nodes"] >= 1
    warm = solver.run(req, warm_start=result.f)
    assert warm.metrics.objective == pytest.approx(J[-1], rel=1e-9)


def test_stopping_early_is_labelled(finger):
    """At the node limit or the time limit: iteration_limit, not certified, the bound
    below the answer. Request 3 (two minima): the dual bound at the answer does not close its
    gap either (request 1, which this test used before, it closes: certified at one node)."""
    model, _ = finger
    req = random_requests(model, 4, seed=0)[3]
    for options, nodes in (({"max_nodes": 1}, 1), ({"time_limit": 1e-9}, 0)):
        result = make_solver("global", model, options=options).run(req)
        assert result.status == Status.ITERATION_LIMIT, options
        assert result.info["stopped"] is True and result.info["certified"] is False
        assert result.info["nodes"] == nodes
        assert result.info["lower_bound"] <= result.metrics.objective
        assert result.info["gap"] == result.metrics.objective - result.info["lower_bound"] > 0
    needed = make_solver("global", model).run(req).info["nodes"]
    assert needed > 1
    full = make_solver("global", model, options={"max_nodes": needed}).run(req)
    assert full.status == Status.SOLVED and full.info["certified"]


def test_an_infeasible_torque(finger):
    """No polytope: the search says so; the solver returns the closest-torque forces."""
    model, solver = finger
    d = np.array([0.6, -0.8])
    req = Request(1.5 * max_torque_along(model, None, d) * d, np.eye(model.n))
    inc, info = bb.search(solver.impl.problem(req.validated(model.n)), GlobalOptions(), [])
    assert info == {"infeasible": True} and inc.alpha is None and inc.value == np.inf
    result = solver.run(req)
    assert result.status == Status.INFEASIBLE_TORQUE and result.info == {"certified": False}
    assert result.metrics.bound_violation == 0.0 and result.metrics.tau_error > 1e-3


def test_options_and_formulation_are_checked():
    gaps, limits = (
        r"^rel_gap must be >= 0 and abs_gap > 0$",
        r"^max_nodes must be >= 1 and time_limit > 0$",
    )
    for bad, rule in (
        ({"rel_gap": -1e-9}, gaps),
        ({"abs_gap": 0.0}, gaps),
        ({"max_nodes": 0}, limits),
        ({"time_limit": 0.0}, limits),
    ):
        with pytest.raises(ValueError, match=rule):
            GlobalOptions(**bad)
    ok = GlobalOptions(rel_gap=0.0, abs_gap=1e-300, max_nodes=1, time_limit=1e-300)
    assert (ok.rel_gap, ok.max_nodes) == (0.0, 1)
    with pytest.raises(UsageError, match=r"^solver 'global' solves \(7.6\) with norm=fro only"):
        make_solver("global", get_model(FINGER), options={"norm": "max"})


class Fitted:
    """A law without interval bounds (the global solver cannot bound it)."""

    def stiffness(self, ops, f):
        return 1000.0 + 0.0 * f

    def jet(self, ops, f):
        return 1000.0 + 0.0 * f, 0.0 * f, 0.0 * f


def test_laws_without_interval_bounds_are_refused():
    model = get_model(FINGER)
    fitted = dataclasses.replace(model, springs=(model.springs[0], Fitted(), model.springs[2]))
    with pytest.raises(UsageError) as err:
        make_solver("global", fitted)
    assert str(err.value) == (
        "solver 'global' needs interval bounds of every spring law (quadratic, polynomial, "
        "table); tendon 'extensor' has Fitted"
    )


def test_a_qp_daqp_cannot_solve_goes_to_clarabel(monkeypatch):
    """min 0.5 |x|^2 -+ 2 (x0 + x1) on [0, 1.5]^2 with 2 <= x0 + x1 <= 2.5: x = (1, 1) at the
    upper side, multiplier 1 (> 0); x = (1.25, 1.25) at the lower side, multiplier -3.25. The
    same from Clarabel when DAQP reports failure; an empty set: None from both."""
    box = (np.zeros(2), np.full(2, 1.5), np.ones((1, 2)), np.array([-10.0]), np.array([2.0]))
    low = (np.zeros(2), np.full(2, 1.5), np.ones((1, 2)), np.array([2.5]), np.array([10.0]))
    empty = (np.zeros(2), np.full(2, 1.5), np.ones((1, 2)), np.array([4.0]), np.array([5.0]))
    up, down = np.array([-2.0, -2.0]), np.array([2.0, 2.0])
    solve = dense.daqp.solve
    for failing in (False, True):
        if failing:
            monkeypatch.setattr(dense.daqp, "solve", lambda *a: (*solve(*a)[:2], -1, {}))
        tol = 1e-6 if failing else 1e-9
        x, lam = dense.dense_qp(np.eye(2), up, *box)
        np.testing.assert_allclose(x, [1.0, 1.0], atol=tol)
        np.testing.assert_allclose(lam, [1.0], atol=tol)
        x, lam = dense.dense_qp(np.eye(2), down, *low)
        np.testing.assert_allclose(x, [1.25, 1.25], atol=tol)
        np.testing.assert_allclose(lam, [-3.25], atol=tol)
        assert dense.dense_qp(np.eye(2), up, *empty) is None
