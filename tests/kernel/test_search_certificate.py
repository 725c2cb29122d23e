"""The certificate of the global solver, field by field: the search's (lower bound, gap, relative
gap, certified) against each other and the options, at a zero objective too, the search's
deadline, and the solver's own certificate for the forces it returns (clipped, judged with the
weight), with the search replaced by a stand-in where only that shows a field's rule."""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import numpy as np
import pytest

import forcedist.solvers.branch_bound as bb
from forcedist.feasibility import closest_torque_forces, midrange_forces
from forcedist.judging import judge
from forcedist.kernel import Incumbent, local_searches, root_box
from forcedist.kernel.linearized import LinearizedCertificate
from forcedist.models import get_model
from forcedist.problem import Status
from forcedist.sampling import random_requests
from forcedist.solve import make_solver
from forcedist.solvers.branch_bound import GlobalOptions

FINGER = str(Path(__file__).resolve().parents[2] / "examples" / "finger-3t" / "hand.toml")
#: an element-wise weight that changes the judge's objective (finger-3t has n = 2)
WEIGHT = [[2.0, 0.5], [0.5, 3.0]]


@pytest.fixture(scope="module")
def finger():
    model = get_model(FINGER)
    req = random_requests(model, 4, seed=0)[3].validated(model.n)
    return model, req, make_solver("global", model).impl.problem(req)


def test_the_searchs_certificate_fields_agree(finger):
    """gap = UB - LB, rel_gap = gap / |UB|, certified = not stopped and gap <= the tolerance;
    with the default deadline (time_limit from now) the search completes."""
    _, _, prob = finger
    opts = GlobalOptions()
    inc, info = bb.search(prob, opts, [])
    assert set(info) == {
        "lower_bound",
        "gap",
        "rel_gap",
        "nodes",
        "stopped",
        "point_boxes",
        "certified",
    }
    assert info["stopped"] is False and info["certified"] is True and info["nodes"] >= 1
    assert inc.value == pytest.approx(prob.objective(inc.alpha), rel=1e-15)
    assert info["lower_bound"] <= inc.value
    assert info["gap"] == inc.value - info["lower_bound"]
    assert info["gap"] <= opts.gap_tolerance(inc.value)
    assert info["rel_gap"] == info["gap"] / abs(inc.value)


def test_stopped_within_the_gap_is_not_certified(finger):
    """After one node the gap is 1.28e-3; with an absolute tolerance of 1.5 times that, the
    root's children (bound more than half the tolerance below UB) stay open at the node
    limit: stopped, so not certified, though the gap is within the tolerance."""
    _, _, prob = finger
    _, first = bb.search(prob, GlobalOptions(max_nodes=1), [])
    assert first["stopped"] and first["gap"] == pytest.approx(1.2759632e-3, rel=1e-6)
    opts = GlobalOptions(rel_gap=0.0, abs_gap=1.5 * first["gap"], max_nodes=1)
    inc, info = bb.search(prob, opts, [])
    assert info["stopped"] is True and info["nodes"] == 1
    assert 0 < info["gap"] <= opts.gap_tolerance(inc.value)
    assert info["certified"] is False


def test_a_zero_objective_has_a_zero_relative_gap(finger):
    """All weights 0: J = 0 everywhere, the root is closed at bound 0, gap 0, rel_gap 0; with
    a deadline already past, the bound is -inf and rel_gap inf (not a division by 0)."""
    _, _, prob = finger
    flat = dataclasses.replace(prob, w=np.zeros_like(prob.w))
    inc, info = bb.search(flat, GlobalOptions(), [])
    assert inc.value == 0.0 and info["lower_bound"] == 0.0
    assert info["gap"] == 0.0 and info["rel_gap"] == 0.0 and info["certified"] is True
    inc, info = bb.search(flat, GlobalOptions(), [], time.perf_counter() - 1.0)
    assert inc.value == 0.0 and info["stopped"] is True and info["nodes"] == 0
    assert info["lower_bound"] == -math.inf and info["rel_gap"] == math.inf
    assert info["certified"] is False


def test_a_past_deadline_stops_after_the_first_local_search(finger):
    """A deadline already past: one local search (from the given start, the worse minimum),
    no node; the bound is the root's (-inf)."""
    _, _, prob = finger
    lo, hi, extremes = root_box(prob)
    found = local_searches(prob, lo, hi, extremes, [], 1e-5)
    J_worst, f_worst = max(found.minima, key=lambda m: m[0])
    start = prob.W.T @ (f_worst - prob.f0)
    inc, info = bb.search(prob, GlobalOptions(), [start], time.perf_counter() - 1.0)
    assert len(inc.minima) == 1 and inc.value == pytest.approx(J_worst, rel=1e-9)
    assert info["stopped"] is True and info["nodes"] == 0 and info["certified"] is False
    assert info["lower_bound"] == -math.inf and info["gap"] == math.inf


class Scripted:
    """A stand-in for the search: records each call, answers the scripted outcomes in turn."""

    def __init__(self, *outcomes):
        self.outcomes, self.calls = list(outcomes), []

    def __call__(self, prob, opts, starts, deadline=None):
        self.calls.append((prob, starts, deadline))
        return self.outcomes[len(self.calls) - 1]


def test_both_polytopes_empty_give_the_closest_torque_forces(finger, monkeypatch):
    """The polytope of tau_des empty: the search again at the closest reachable torque; that
    one empty too: the closest-torque forces, solved, not certified."""
    model, req, _ = finger
    search = Scripted((Incumbent(), {"infeasible": True}), (Incumbent(), {"infeasible": True}))
    monkeypatch.setattr(bb, "search", search)
    out = make_solver("global", model).impl.solve(req, None)
    f_close, _ = closest_torque_forces(model, model.P(req.q), req.tau_des)
    np.testing.assert_array_equal(out.f, f_close)
    assert out.status == Status.SOLVED and out.info == {"certified": False}
    assert len(search.calls) == 2
    pinv, _ = model.torque_basis(req.q)
    reached = model.P(req.q).T @ f_close
    assert not np.array_equal(reached, req.tau_des)
    np.testing.assert_array_equal(search.calls[0][0].f0, pinv @ req.tau_des)
    np.testing.assert_array_equal(search.calls[1][0].f0, pinv @ reached)


def test_a_search_stopped_without_a_point_is_the_iteration_limit(finger, monkeypatch):
    """The first search stopped before any local search answered: no second search, the
    closest-torque forces at the iteration limit."""
    model, req, _ = finger
    search = Scripted((Incumbent(), {"stopped": True}))
    monkeypatch.setattr(bb, "search", search)
    out = make_solver("global", model).impl.solve(req, None)
    f_close, _ = closest_torque_forces(model, model.P(req.q), req.tau_des)
    np.testing.assert_array_equal(out.f, f_close)
    assert out.status == Status.ITERATION_LIMIT and out.info == {"certified": False}
    assert len(search.calls) == 1


def test_the_search_gets_the_starts_and_the_solves_deadline(monkeypatch):
    """On the thumb at a joint position away from q_nominal (P depends on q): the warm start
    first, then the mid-range forces at q, in kernel coordinates; the deadline is time_limit
    from the solve's start; one search when it finds a point. The closest-torque forces are
    those at q."""
    thumb = get_model("awiwi-thumb")
    req = random_requests(thumb, 1, seed=4, q_range=0.4)[0].validated(thumb.n)
    assert req.q is not None
    solver = make_solver("global", thumb, options={"time_limit": 50.0})
    prob = solver.impl.problem(req)
    found = Incumbent(value=1.0, alpha=np.mean(root_box(prob)[2], axis=0))
    search = Scripted((found, {"lower_bound": 0.5, "stopped": False, "nodes": 3}))
    monkeypatch.setattr(bb, "search", search)
    warm = prob.forces(found.alpha) + 0.25 * prob.W[:, 0]
    before = time.perf_counter()
    out = solver.impl.solve(req, warm)
    after = time.perf_counter()
    assert len(search.calls) == 1
    _, starts, deadline = search.calls[0]
    assert before + 50.0 <= deadline <= after + 50.0
    f_mid = midrange_forces(thumb, req.tau_des, req.q)
    assert len(starts) == 2
    np.testing.assert_allclose(prob.forces(starts[0]), warm, atol=1e-9)
    np.testing.assert_allclose(starts[1], prob.W.T @ (f_mid - prob.f0), atol=1e-12)
    assert np.linalg.norm(f_mid - midrange_forces(thumb, req.tau_des, None)) > 1e-3
    assert out.status == Status.SOLVED and out.iterations == 3
    search = Scripted((Incumbent(), {"infeasible": True}), (Incumbent(), {"infeasible": True}))
    monkeypatch.setattr(bb, "search", search)
    out = solver.impl.solve(req, None)
    np.testing.assert_array_equal(
        out.f, closest_torque_forces(thumb, thumb.P(req.q), req.tau_des)[0]
    )
    assert np.linalg.norm(out.f - closest_torque_forces(thumb, thumb.P(None), req.tau_des)[0]) > 0


def test_the_certificate_is_for_the_weighted_clipped_forces(finger, monkeypatch):
    """The search's point 1e-9 N past f_max: the forces are clipped into the bounds, judged
    with the weight; a search bound above their objective is lowered to it (gap 0), and
    certified is recomputed for them, not copied: a gap of 1 is not certified."""
    model, req, _ = finger
    solver = make_solver("global", model, options={"weight": WEIGHT})
    prob = solver.impl.problem(req)
    lo, hi, _ = root_box(prob)
    end = hi if np.any(np.isclose(prob.forces(hi), model.f_max, atol=1e-9)) else lo
    i = int(np.argmin(np.abs(prob.forces(end) - model.f_max)))
    alpha = end + 1e-9 * np.sign(prob.W[i]) / abs(prob.W[i, 0])
    assert prob.forces(alpha)[i] > model.f_max[i]
    f = np.clip(prob.forces(alpha), model.f_min, model.f_max)
    J = judge(model, req, f, np.array(WEIGHT)).objective
    assert pytest.approx(judge(model, req, f).objective, rel=1e-3) != J
    for lower, gap, certified in ((J + 1.0, 0.0, True), (J - 1.0, 1.0, False)):
        info = {"lower_bound": lower, "stopped": False, "nodes": 1, "certified": True}
        monkeypatch.setattr(bb, "search", Scripted((Incumbent(J, alpha), info)))
        # the dual bound at the answer, consulted where the tree does not certify: scripted 0
        monkeypatch.setattr(
            bb, "linearized_certify", lambda *_: LinearizedCertificate(0.0, J, False, 0)
        )
        out = solver.impl.solve(req, None)
        assert np.all(out.f <= model.f_max) and np.all(out.f >= model.f_min)
        np.testing.assert_array_equal(out.f, f)
        assert out.info["objective"] == J
        assert out.info["lower_bound"] == min(lower, J)
        assert out.info["gap"] == pytest.approx(gap, abs=1e-12)
        assert out.info["rel_gap"] == out.info["gap"] / J
        assert out.info["certified"] is certified


def test_within_the_gap_but_stopped_the_solver_does_not_certify(finger):
    """As for the search: stopped at the node limit with a gap within the tolerance."""
    model, req, _ = finger
    _, first = bb.search(
        make_solver("global", model).impl.problem(req), GlobalOptions(max_nodes=1), []
    )
    options = {"rel_gap": 0.0, "abs_gap": 1.5 * first["gap"], "max_nodes": 1}
    out = make_solver("global", model, options=options).impl.solve(req, None)
    assert out.status == Status.ITERATION_LIMIT and out.info["stopped"] is True
    assert 0 < out.info["gap"] <= options["abs_gap"]
    assert out.info["certified"] is False


def test_a_zero_objective_in_the_solvers_certificate(finger, monkeypatch):
    """All weights 0: objective 0; a bound of 0 is gap 0, rel_gap 0; a bound of -1 is gap 1,
    rel_gap inf."""
    model, req, _ = finger
    solver = make_solver("global", model, options={"weight": [[0.0, 0.0], [0.0, 0.0]]})
    out = solver.impl.solve(req, None)
    assert out.info["objective"] == 0.0 and out.info["gap"] == 0.0
    assert out.info["rel_gap"] == 0.0 and out.info["certified"] is True
    inc, info = bb.search(solver.impl.problem(req), solver.impl.options, [])
    info["lower_bound"] = -1.0
    monkeypatch.setattr(bb, "search", Scripted((inc, info)))
    # the dual bound at the answer (0 here, which certifies) scripted no better than the tree's
    monkeypatch.setattr(
        bb, "linearized_certify", lambda *_: LinearizedCertificate(-1.0, 1.0, False, 0)
    )
    out = solver.impl.solve(req, None)
    assert out.info["objective"] == 0.0 and out.info["gap"] == 1.0
    assert out.info["rel_gap"] == math.inf and out.info["certified"] is False
