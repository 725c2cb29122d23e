"""Sequential QP on (7.6): every backend against IPOPT, warm starts, the thumb, failures."""

from __future__ import annotations

import numpy as np
import pytest

from forcedist import Status, make_solver
from forcedist.errors import UsageError
from forcedist.solvers import REGISTRY

SQP = [
    pytest.param(name, marks=pytest.mark.skipif(not spec.installed, reason=spec.install_hint))
    for name, spec in REGISTRY.items()
    if name.startswith("sqp-")
]


def test_every_qp_backend_has_a_solver() -> None:
    from forcedist.qp import QP_BACKENDS

    assert {f"sqp-{key}" for key in QP_BACKENDS} == {p.values[0] for p in SQP}
    assert {"sqp-daqp", "sqp-quadprog", "sqp-osqp", "sqp-piqp", "sqp-proxsuite"} <= {
        p.values[0] for p in SQP
    }


def assert_exact(result) -> None:
    assert result.status == Status.SOLVED, result.info
    assert result.metrics.tau_error <= 1e-9
    assert result.metrics.bound_violation == 0.0


@pytest.mark.parametrize("name", SQP)
def test_reaches_ipopt_optimum(name, index_model, index_requests, index_reference) -> None:
    solver = make_solver(name, index_model)
    for request, best in zip(index_requests, index_reference, strict=True):
        result = solver.run(request)
        assert_exact(result)
        rel = (result.metrics.objective - best) / best
        assert -1e-7 <= rel <= 1e-4, (request.id, rel)
        assert result.info["objective"] == pytest.approx(result.metrics.objective, rel=1e-12)


def test_gauss_newton_variant(index_model, index_requests, index_reference) -> None:
    solver = make_solver("sqp-proxsuite", index_model, options={"hessian": "gauss-newton"})
    objectives = [solver.run(r).metrics.objective for r in index_requests]
    np.testing.assert_allclose(objectives, index_reference, rtol=1e-4)


@pytest.mark.parametrize("name", ["sqp-daqp", "sqp-proxsuite", "sqp-cvxpy"])
def test_thumb_with_varying_q(name, thumb_model, thumb_requests, thumb_reference) -> None:
    solver = make_solver(name, thumb_model)
    for request, best in zip(thumb_requests, thumb_reference, strict=True):
        result = solver.run(request)
        assert_exact(result)
        assert result.metrics.objective == pytest.approx(best, rel=1e-4), request.id


def test_bounds_active_at_the_optimum(index_model, index_requests) -> None:
    """The IPOPT optimum has active bounds on some of these requests; SQP finds the same set."""
    ipopt, sqp = make_solver("ipopt", index_model), make_solver("sqp-daqp", index_model)
    active_counts = []
    for request in index_requests:
        f_ref, f = ipopt.run(request).f, sqp.run(request).f
        at_bound = np.isclose(f, index_model.f_min) | np.isclose(f, index_model.f_max)
        ref_at_bound = np.isclose(f_ref, index_model.f_min, atol=1e-6) | np.isclose(
            f_ref, index_model.f_max, atol=1e-6
        )
        np.testing.assert_array_equal(at_bound, ref_at_bound)
        np.testing.assert_allclose(f, f_ref, atol=1e-2)  # weakly determined directions
        active_counts.append(int(at_bound.sum()))
    assert max(active_counts) >= 2


@pytest.mark.parametrize("name", ["sqp-daqp", "sqp-proxsuite", "sqp-clarabel"])
def test_warm_start_same_answer_fewer_iterations(name, index_model, index_requests) -> None:
    solver = make_solver(name, index_model)
    for request in index_requests[:4]:
        cold = solver.run(request)
        warm = solver.run(request, warm_start=cold.f)
        assert_exact(warm)
        assert warm.metrics.objective == pytest.approx(cold.metrics.objective, rel=1e-9)
        assert warm.iterations < cold.iterations


def test_infeasible_torque(index_model, infeasible) -> None:
    result = make_solver("sqp-daqp", index_model).run(infeasible)
    assert result.status == Status.INFEASIBLE_TORQUE
    assert result.metrics.bound_violation == 0.0
    assert result.metrics.tau_error > 1.0


def test_iteration_limit_is_reported(index_model, index_requests) -> None:
    result = make_solver("sqp-daqp", index_model, options={"max_iter": 2}).run(index_requests[0])
    assert result.status == Status.ITERATION_LIMIT
    assert result.iterations == 2


def test_max_norm_refused(index_model) -> None:
    with pytest.raises(UsageError, match="norm"):
        make_solver("sqp-daqp", index_model, options={"norm": "max"})
