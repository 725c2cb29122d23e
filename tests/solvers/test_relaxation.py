"""One-shot relaxations: exact for affine stiffness laws (exponential springs), a bounded gap
and exact feasibility on the real (quadratic) springs, judged on the true nonlinear error."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from forcedist import Status, judge, make_solver
from forcedist.errors import UsageError
from forcedist.qp import QP_BACKENDS
from forcedist.sampling import random_requests
from forcedist.solvers.relaxation import AffineSpring, affine_fit

BACKENDS = [
    pytest.param(
        key, marks=pytest.mark.skipif(not QP_BACKENDS[key].installed, reason="not installed")
    )
    for key in QP_BACKENDS
]


@pytest.fixture(scope="module")
def exponential_model(index_model):
    """awiwi-index with exponential springs: k_t(f) = a_i + b_i f exactly (tendon-wise)."""
    springs = tuple(AffineSpring(6000.0 + 300.0 * i, 300.0 - 10.0 * i) for i in range(8))
    return dataclasses.replace(index_model, name="index-exponential", springs=springs)


@pytest.fixture(scope="module")
def exponential_requests(exponential_model):
    return random_requests(exponential_model, 9, seed=7)


def assert_exact(result) -> None:
    assert result.status == Status.SOLVED, result.info
    assert result.metrics.tau_error <= 1e-9
    assert result.metrics.bound_violation == 0.0


def test_fit_recovers_an_affine_law(exponential_model) -> None:
    a, b = affine_fit(exponential_model)
    np.testing.assert_allclose(a, 6000.0 + 300.0 * np.arange(8), rtol=1e-10)
    np.testing.assert_allclose(b, 300.0 - 10.0 * np.arange(8), rtol=1e-10)


def test_fit_of_the_quadratic_spring(index_model) -> None:
    """k_t = sqrt(k0^2 + 4 c f) is concave: its least-squares line lies above it at both ends
    of [f_min, f_max] and below it in the middle."""
    a, b = affine_fit(index_model)
    law = index_model.springs[0]
    for f, sign in ((5.0, 1), (62.5, -1), (120.0, 1)):
        k = float(np.sqrt(law.k0**2 + 4 * law.c * f))
        assert np.all(np.sign(a + b * f - k) == sign), f


@pytest.mark.parametrize("backend", BACKENDS)
def test_qp_is_exact_for_exponential_springs(
    backend, exponential_model, exponential_requests, ipopt_reference
) -> None:
    best = ipopt_reference(exponential_model, exponential_requests)
    solver = make_solver("qp-affine", exponential_model, options={"backend": backend})
    for request, ref in zip(exponential_requests, best, strict=True):
        result = solver.run(request)
        assert_exact(result)
        assert result.metrics.objective == pytest.approx(ref, rel=1e-6), request.id
        assert result.info["relaxed_objective"] == pytest.approx(ref, rel=1e-6)


def test_lp_is_exact_for_exponential_springs(
    exponential_model, exponential_requests, ipopt_reference
) -> None:
    best = ipopt_reference(exponential_model, exponential_requests, norm="max")
    solver = make_solver("lp-maxnorm", exponential_model, options={"norm": "max"})
    for request, ref in zip(exponential_requests, best, strict=True):
        result = solver.run(request)
        assert_exact(result)
        assert result.metrics.stiffness_error_max == pytest.approx(ref, rel=1e-6), request.id


def closed_form_metrics(model, requests):
    solver = make_solver("torque-closed-form", model)
    return [solver.run(r).metrics for r in requests]


@pytest.mark.parametrize("which", ["index", "thumb"])
def test_qp_on_quadratic_springs(which, request) -> None:
    """On the true (quadratic) springs: exact, never better than the optimum of (7.6), judged
    on the true nonlinear error (not the relaxed one), and closing most of the gap between the
    torque-only closed form and the optimum (at most 10% of it left; at worst 4% on 90 seeded
    awiwi-index requests)."""
    model = request.getfixturevalue(f"{which}_model")
    requests = request.getfixturevalue(f"{which}_requests")
    best = request.getfixturevalue(f"{which}_reference")
    solver = make_solver("qp-affine", model)
    baseline = closed_form_metrics(model, requests)
    for req, ref, base in zip(requests, best, baseline, strict=True):
        result = solver.run(req)
        assert_exact(result)
        # the front judges the validated request (K_des symmetrised: 0.5 (K + K^T), which moves
        # a random K_des that is symmetric only to rounding by an ulp)
        judged = judge(model, req.validated(model.n), result.f).objective
        assert result.metrics.objective == judged
        assert result.metrics.objective != result.info["relaxed_objective"]
        assert ref * (1 - 1e-7) <= result.metrics.objective
        assert result.metrics.objective - ref <= 0.1 * (base.objective - ref), req.id


def test_lp_on_quadratic_springs(index_model, index_requests, ipopt_reference) -> None:
    """The max-norm (7.10) error: never below IPOPT's optimum with norm=max, never above the
    torque-only closed form's (at worst 2/3 of its excess over the optimum is left on 90
    seeded requests: the max-norm relaxation is weaker than the QP's)."""
    best = ipopt_reference(index_model, index_requests, norm="max")
    solver = make_solver("lp-maxnorm", index_model, options={"norm": "max"})
    baseline = closed_form_metrics(index_model, index_requests)
    for req, ref, base in zip(index_requests, best, baseline, strict=True):
        result = solver.run(req)
        assert_exact(result)
        assert ref * (1 - 1e-7) <= result.metrics.stiffness_error_max
        assert result.metrics.stiffness_error_max <= base.stiffness_error_max, req.id


@pytest.mark.parametrize("name", ["qp-affine", "lp-maxnorm"])
def test_infeasible_torque(name, index_model, infeasible) -> None:
    result = make_solver(name, index_model, options={"norm": "max"} if "lp" in name else {}).run(
        infeasible
    )
    assert result.status == Status.INFEASIBLE_TORQUE
    assert result.metrics.bound_violation == 0.0


@pytest.mark.parametrize(("name", "norm"), [("qp-affine", "max"), ("lp-maxnorm", "fro")])
def test_norm_mismatch_refused(name, norm, index_model) -> None:
    with pytest.raises(UsageError, match="norm"):
        make_solver(name, index_model, options={"norm": norm})
