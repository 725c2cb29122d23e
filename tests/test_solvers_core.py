"""IPOPT and Algorithm 2: answers judged from the forces, statuses, both backends."""

import itertools

import numpy as np
import pytest

from forcedist import Request, Status, make_solver
from forcedist.errors import UsageError
from forcedist.sampling import random_requests


@pytest.fixture(scope="module")
def ipopt76(index):
    return make_solver("ipopt", index, "7.6")


def test_ipopt_76_exact_torque_and_bounds(index, ipopt76):
    for req in random_requests(index, 12, seed=11):
        r = ipopt76.run(req)
        assert r.status == Status.SOLVED
        assert r.metrics.tau_error <= 1e-9
        assert r.metrics.bound_violation <= 1e-9
        assert r.success


def test_ipopt_76_max_norm_reduces_the_max_entry(index, ipopt76):
    req = random_requests(index, 3, seed=5, kinds=("full",))[0]
    fro = ipopt76.run(req)
    mx = make_solver("ipopt", index, "7.6", {"norm": "max"}).run(req)
    assert mx.success
    assert mx.metrics.stiffness_error_max <= fro.metrics.stiffness_error_max + 1e-9
    assert mx.metrics.stiffness_error >= fro.metrics.stiffness_error - 1e-9


def test_ipopt_on_the_thumb_at_varying_q(thumb):
    solver = make_solver("ipopt", thumb, "7.6")
    for req in random_requests(thumb, 6, seed=4, q_range=0.5):
        r = solver.run(req)
        assert r.success and r.metrics.tau_error <= 1e-9


def test_75_trades_torque_and_77_trades_bounds(index):
    req = random_requests(index, 3, seed=9, kinds=("scaled",))[0]
    r75 = make_solver("ipopt", index, "7.5", {"beta2": 10.0}).run(req)
    r77 = make_solver("ipopt", index, "7.7", {"gamma2": 1e-3, "gamma3": 1e-3}).run(req)
    r76 = make_solver("ipopt", index, "7.6").run(req)
    assert r75.metrics.tau_error > 1e-6 and r75.metrics.bound_violation == 0.0
    assert r77.metrics.tau_error < 1e-12
    # each relaxation may beat the exact-torque, hard-bound optimum only by giving something up
    assert r75.metrics.objective < r76.metrics.objective
    assert r77.metrics.objective < r76.metrics.objective and r77.metrics.bound_violation > 0


def test_infeasible_torque_returns_closest_in_bounds_forces(index, ipopt76):
    r = ipopt76.run(Request(tau_des=np.array([3.0, 0.0, 0.0, 0.0]), K_des=np.eye(4)))
    assert r.status == Status.INFEASIBLE_TORQUE
    assert r.metrics.bound_violation == 0.0
    # abd torque is at most 0.006 * (2 * 120 - 2 * 5) = 1.38 Nm
    assert np.isclose(r.metrics.tau_error, 3.0 - 1.38, atol=1e-6)


@pytest.mark.parametrize(
    ("request_", "field"),
    [
        (Request(np.zeros(3), np.eye(4)), "tau"),
        (Request("abcd", np.eye(4)), "tau"),
        (Request(np.array([0, 0, np.inf, 0]), np.eye(4)), "tau"),
        (Request(np.zeros(4), np.eye(3)), "K_des"),
        (Request(np.zeros(4), np.triu(np.ones((4, 4)))), "K_des"),
        (Request(np.zeros(4), np.full((4, 4), np.nan)), "K_des"),
        (Request(np.zeros(4), np.eye(4), q=[0, 0]), "q"),
    ],
)
def test_invalid_input_names_the_field(ipopt76, request_, field):
    r = ipopt76.run(request_)
    assert r.status == Status.INVALID_INPUT
    assert r.error.startswith(f"{field}:")


def test_unknown_options_and_wrong_formulation(index):
    with pytest.raises(UsageError, match="option 'nope'"):
        make_solver("ipopt", index, "7.6", {"nope": 1})
    with pytest.raises(UsageError, match="must be one of"):
        make_solver("gradient", index, "7.7", {"variant": "best"})
    with pytest.raises(UsageError, match="must be a int"):
        make_solver("gradient", index, "7.7", {"iterations": "many"})
    with pytest.raises(UsageError, match=r"does not solve \(7.6\)"):
        make_solver("gradient", index, "7.6")


@pytest.fixture(scope="module")
def search_requests(index):
    return random_requests(index, 4, seed=21)


@pytest.mark.parametrize("variant", ["printed", "errata", "corrected"])
def test_numpy_and_jax_searches_agree(index, search_requests, variant):
    opts = {"variant": variant, "iterations": 300}
    a, b = (
        make_solver("gradient", index, "7.7", opts),
        make_solver("gradient-jax", index, "7.7", opts),
    )
    for req in search_requests:
        ra, rb = a.run(req), b.run(req)
        np.testing.assert_allclose(ra.f, rb.f, atol=1e-9)
        assert ra.status == rb.status
        assert ra.metrics.tau_error < 1e-12  # exact torque by construction (7.7)


def test_corrected_search_reaches_ipopt_and_printed_does_not(index, search_requests):
    ipopt = make_solver("ipopt", index, "7.7")
    printed = make_solver("gradient-jax", index, "7.7", {"variant": "printed"})
    corrected = make_solver("gradient-jax", index, "7.7", {"variant": "corrected"})
    for req in search_requests:
        best = ipopt.run(req).info["objective"]
        c = corrected.run(req).info["cost"]
        p = printed.run(req).info["cost"]
        assert c == pytest.approx(best, rel=1e-4)  # first order: close, not exact
        assert p > c * (1 + 1e-3)


def test_printed_variant_keeps_the_rejected_gradient(index, search_requests):
    """Errata 7: as printed, a rejected trial still overwrites g; corrected keeps it."""
    req = search_requests[0]
    hist = {
        v: make_solver("gradient", index, "7.7", {"variant": v, "iterations": 60, "record": True})
        .run(req)
        .info["history"]
        for v in ("printed", "corrected")
    }
    for h in hist.values():
        assert all(b <= a for a, b in itertools.pairwise(h))  # C_best never increases
    assert hist["corrected"][-1] < hist["printed"][-1]


def _quadratic(a):
    """C = 0.5 |a - (1, 2)|^2 and its gradient."""
    d = a - np.array([1.0, 2.0])
    return 0.5 * float(d @ d), d


@pytest.mark.parametrize(
    ("variant", "accepted", "expected_alpha", "expected_g", "expected_s"),
    [
        # accepted trial: alpha0 - s g0 = (0.1, -0.2), its gradient (-0.9, -2.2)
        ("printed", True, (0.09, 0.22), (-0.9, -2.2), 0.1),  # alpha0 - s g_trial, literally
        ("errata", True, (0.1, -0.2), (-0.9, -2.2), 0.1),
        ("corrected", True, (0.1, -0.2), (-0.9, -2.2), 0.2),
        # rejected trial (C_best = -inf): only printed overwrites g
        ("printed", False, (0.0, 0.0), (-0.9, -2.2), 0.05),
        ("errata", False, (0.0, 0.0), (-1.0, 2.0), 0.05),
        ("corrected", False, (0.0, 0.0), (-1.0, 2.0), 0.05),
    ],
)
def test_one_step_of_each_variant(variant, accepted, expected_alpha, expected_g, expected_s):
    """Algorithm 2's loop body on a quadratic, from alpha0 = 0, g0 = (-1, 2), s = 0.1."""
    from forcedist.exported.gradient import GradientOptions, SearchState, search_step

    st = SearchState(np.zeros(2), np.array([-1.0, 2.0]), 0.1, np.inf if accepted else -np.inf)
    new = search_step(np, _quadratic, GradientOptions(variant=variant), st)
    np.testing.assert_allclose(new.alpha, expected_alpha, atol=1e-15)
    np.testing.assert_allclose(new.g, expected_g, atol=1e-15)
    assert new.s == pytest.approx(expected_s)


def test_batched_jax_search_matches_single(index, search_requests):
    solver = make_solver("gradient-jax", index, "7.7", {"iterations": 200})
    F, statuses = solver.impl.solve_batch([r.validated(4) for r in search_requests])
    for req, f, st in zip(search_requests, F, statuses, strict=True):
        single = solver.run(req)
        np.testing.assert_allclose(f, single.f, atol=1e-9)
        assert st == single.status
