"""Torque-only baselines: exact torque and forces in bounds, or an honest failure status."""

from __future__ import annotations

import numpy as np
import pytest

from forcedist import Status, make_solver
from forcedist.qp import QP_BACKENDS, build_qp, model_qp_shape

BASELINES = [
    "torque-closed-form",
    "torque-improved",
    "torque-min2-qp",
    "torque-mininf-lp",
    "torque-dykstra",
]
#: the baselines that find in-bounds forces for every feasible torque
COMPLETE = ["torque-min2-qp", "torque-mininf-lp", "torque-dykstra"]
MODELS = ["awiwi-index", "awiwi-thumb"]


def exact(result) -> bool:
    return result.metrics.tau_error <= 1e-9 and result.metrics.bound_violation == 0.0


def feasible_sets(request, model_name: str) -> list:
    which = "index" if model_name == "awiwi-index" else "thumb"
    return [
        *request.getfixturevalue(f"{which}_requests"),
        *request.getfixturevalue("vertex_sets")[model_name],
    ]


@pytest.mark.parametrize("model_name", MODELS)
@pytest.mark.parametrize("name", BASELINES)
def test_solved_means_exact(name, model_name, request) -> None:
    """On feasible requests (random, and at the corners of the force box): ``solved`` exactly
    when the forces give the torque and stay in bounds; complete methods always solve."""
    model = request.getfixturevalue(f"{model_name.split('-')[1]}_model")
    solver = make_solver(name, model)
    for req in feasible_sets(request, model_name):
        result = solver.run(req)
        assert (result.status == Status.SOLVED) == exact(result), (req.id, result.info)
        if name in COMPLETE:
            assert result.status == Status.SOLVED, (req.id, result.info)


def test_closed_form_fails_honestly(thumb_model, vertex_sets) -> None:
    """At the corners the pseudo-inverse leaves the bounds: not solved, and the reason says so.
    The improved closed form repairs most of those; where its free tendons lose rank it says
    so too, although the torque is feasible (the QP baseline solves it): it is not complete."""
    closed, improved, qp = (
        make_solver(name, thumb_model)
        for name in ("torque-closed-form", "torque-improved", "torque-min2-qp")
    )
    failed = [r for r in vertex_sets["awiwi-thumb"] if closed.run(r).status != Status.SOLVED]
    outcomes = []
    for req in failed:
        result = closed.run(req)
        assert result.status == Status.NUMERICAL_FAILURE
        assert result.metrics.bound_violation > 0
        assert "leaves the bounds" in result.info["reason"]
        fixed = improved.run(req)
        outcomes.append(fixed.status)
        if fixed.status == Status.SOLVED:
            assert exact(fixed) and fixed.iterations > 1
        else:
            assert fixed.status == Status.NUMERICAL_FAILURE
            assert fixed.info["reason"] == "the free tendons lost rank"
            assert qp.run(req).status == Status.SOLVED
    assert outcomes.count(Status.SOLVED) >= len(failed) / 2
    assert Status.NUMERICAL_FAILURE in outcomes


@pytest.mark.parametrize("name", BASELINES)
def test_infeasible_torque(name, index_model, infeasible) -> None:
    result = make_solver(name, index_model).run(infeasible)
    assert result.status == Status.INFEASIBLE_TORQUE
    assert result.metrics.bound_violation == 0.0


@pytest.mark.parametrize(
    "backend",
    [
        pytest.param(k, marks=pytest.mark.skipif(not b.installed, reason="not installed"))
        for k, b in QP_BACKENDS.items()
    ],
)
def test_min_norm_qp_is_dykstras_projection_of_zero(
    backend, thumb_model, thumb_requests, vertex_sets
) -> None:
    """min ||f|| over the feasible set is the projection of 0 onto it, which Dykstra's method
    started at 0 converges to: two independent methods, one answer."""
    qp = make_solver("torque-min2-qp", thumb_model, options={"backend": backend})
    dykstra = make_solver("torque-dykstra", thumb_model)
    zero = np.zeros(thumb_model.m)
    for req in [*thumb_requests[:3], *vertex_sets["awiwi-thumb"][:3]]:
        a, b = qp.run(req), dykstra.run(req, warm_start=zero)
        assert a.status == b.status == Status.SOLVED
        np.testing.assert_allclose(a.f, b.f, atol=1e-6)


def test_dykstra_converges_to_the_projection_of_mid_range(thumb_model, vertex_sets) -> None:
    qp = build_qp("proxsuite", model_qp_shape(thumb_model, thumb_model.m))
    f_mid = 0.5 * (thumb_model.f_min + thumb_model.f_max)
    dykstra = make_solver("torque-dykstra", thumb_model)
    for req in vertex_sets["awiwi-thumb"]:
        P = thumb_model.P(req.q)
        expected = qp.solve(np.eye(thumb_model.m), -f_mid, P.T, req.tau_des, f_mid)
        np.testing.assert_allclose(dykstra.run(req).f, expected, atol=1e-6)


def test_dykstra_iteration_limit(thumb_model, vertex_sets) -> None:
    full = make_solver("torque-dykstra", thumb_model)
    short = make_solver("torque-dykstra", thumb_model, options={"iterations": 3})
    req = max(vertex_sets["awiwi-thumb"], key=lambda r: full.run(r).iterations)
    assert full.run(req).iterations > 3
    result = short.run(req)
    assert result.status == Status.ITERATION_LIMIT
    assert result.iterations == 3
    assert result.metrics.bound_violation == 0.0 and result.metrics.tau_error > 1e-9


def test_min_peak_lp_has_the_smallest_peak(index_model, index_requests, vertex_sets) -> None:
    solvers = {name: make_solver(name, index_model) for name in COMPLETE}
    for req in [*index_requests, *vertex_sets["awiwi-index"]]:
        peaks = {name: float(np.max(s.run(req).f)) for name, s in solvers.items()}
        assert peaks["torque-mininf-lp"] <= min(peaks.values()) + 1e-9, req.id


@pytest.mark.parametrize("name", BASELINES)
def test_never_better_than_the_stiffness_optimum(
    name, index_model, index_requests, index_reference
) -> None:
    solver = make_solver(name, index_model)
    for req, best in zip(index_requests, index_reference, strict=True):
        assert solver.run(req).metrics.objective >= best * (1 - 1e-7), req.id
