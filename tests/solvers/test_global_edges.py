"""The certified global solver at the edges (issue 19): torques at a vertex of the reachable set
or 1e-9 Nm outside it, an ill-conditioned coupling, the node and time limits."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

import forcedist.kernel.local as kernel_local
from forcedist.feasibility import TORQUE_TOL, closest_torque_forces
from forcedist.jsonl import result_record
from forcedist.models import get_model
from forcedist.problem import Request, Status
from forcedist.sampling import random_requests
from forcedist.solve import make_solver

FINGER = str(Path(__file__).resolve().parents[2] / "examples" / "finger-3t" / "hand.toml")
#: condition number about 1.9e6: the second column is 0.6 times the first, up to 1e-8
ILL_CONDITIONED = """name = "ill-conditioned"
joints = ["a", "b"]
tendons = ["t1", "t2", "t3"]
coupling = [[0.010, 0.006], [-0.010, -0.00599999], [0.004, 0.00239999]]
f_min = 5.0
f_max = 100.0
[springs.default]
law = "quadratic"
k0 = 1000.0
c = 4.0e6
"""


@pytest.fixture(params=["finger-3t", "ill-conditioned"])
def hand(request, tmp_path):
    if request.param == "finger-3t":
        return get_model(FINGER)
    path = tmp_path / "hand.toml"
    path.write_text(ILL_CONDITIONED)
    model = get_model(str(path))
    assert np.linalg.cond(model.P()) > 1e6
    return model


def corner_requests(model, offsets):
    """Each corner of the force box (every force at a bound: the torque at or inside a vertex
    of the reachable set), its torque shifted by each offset (Nm, every joint), K_des 0.8
    times the corner's stiffness."""
    out = []
    for corner in itertools.product((False, True), repeat=model.m):
        f = np.where(corner, model.f_max, model.f_min)
        _, tau, K = model.evaluate(f)
        out += [Request(tau_des=tau + d, K_des=0.8 * K, id=f"{corner}{d:+g}") for d in offsets]
    return out


def test_torques_at_a_vertex_or_just_outside_are_answered(hand):
    """At a corner, and 1e-9 Nm off it either way: `solved` (forces within the contract) or
    `infeasible_torque`, never a numerical failure; infeasible exactly when the closest-torque
    LP's error exceeds TORQUE_TOL (one tolerance)."""
    solver = make_solver("global", hand)
    for req in corner_requests(hand, (0.0, 1e-9, -1e-9)):
        result = solver.run(req)
        assert result.status in (Status.SOLVED, Status.INFEASIBLE_TORQUE), (req.id, result.error)
        _, err = closest_torque_forces(hand, hand.P(), req.tau_des)
        assert (result.status == Status.INFEASIBLE_TORQUE) == (err > TORQUE_TOL), req.id
        if result.status == Status.SOLVED:
            assert result.success, req.id


def test_the_certificate_holds_for_the_forces_returned(hand):
    """Every lower bound is at most the objective of the forces returned (as printed), and the
    gap is their difference."""
    solver = make_solver("global", hand)
    for req in corner_requests(hand, (0.0,)):
        result = solver.run(req)
        if result.lower_bound is not None:
            assert result.lower_bound <= result.metrics.objective, req.id
            assert result.gap == result.metrics.objective - result.lower_bound


def test_a_node_limit_reports_the_bound_reached():
    """At `iteration_limit` the result line carries the lower bound and gap reached."""
    model = get_model("awiwi-index")
    req = random_requests(model, 1, seed=3)[0]
    options = {"max_nodes": 2, "linearized": False}  # the tree alone: it certifies this one
    result = make_solver("global", model, options=options).run(req)
    record = result_record(req.id, 1, result)
    assert record["status"] == "iteration_limit"
    assert record["lower_bound"] is not None and record["gap"] is not None
    assert record["lower_bound"] <= record["objective"]
    assert record["gap"] == pytest.approx(record["objective"] - record["lower_bound"])


def test_the_time_limit_stops_the_local_searches(monkeypatch):
    """A time limit already passed after the first local search starts no other (the search
    loop then stops at once): one SQP, `iteration_limit`, no node."""
    model = get_model("awiwi-index")
    req = random_requests(model, 1, seed=3)[0]
    calls = []
    sqp = kernel_local.local_sqp

    def counted(*args, **kwargs):
        calls.append(1)
        return sqp(*args, **kwargs)

    monkeypatch.setattr(kernel_local, "local_sqp", counted)
    # the tree alone: the linearised bound at the answer would certify it
    options = {"time_limit": 1e-9, "linearized": False}
    result = make_solver("global", model, options=options).run(req)
    assert result.status == Status.ITERATION_LIMIT and result.iterations == 0
    assert len(calls) == 1
