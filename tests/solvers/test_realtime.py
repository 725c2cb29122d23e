"""The exact real-time solver of (7.6) (``realtime``) against IPOPT, on seeded suites of both
models and on constructed active sets. Budget: ~15 s on 2 cores."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from forcedist.backend import CASADI
from forcedist.errors import UsageError
from forcedist.exported.sx import kernel_basis
from forcedist.feasibility import closest_torque_forces, midrange_forces
from forcedist.judge import judge
from forcedist.models import get_model
from forcedist.problem import Request, Status
from forcedist.sampling import random_requests
from forcedist.solve import make_solver

MODELS = ("awiwi-index", "awiwi-thumb")


@pytest.fixture(scope="module", params=MODELS)
def solvers(request):
    model = get_model(request.param)
    return model, make_solver("realtime", model), make_solver("ipopt", model)


def suite(model, count: int, seed: int):
    """Seeded feasible requests; the thumb at joint positions varying by +-0.4 rad."""
    return random_requests(model, count, seed, q_range=0.0 if model.constant_coupling else 0.4)


def active_set(model, f, tol=1e-6) -> set[int]:
    return set(np.flatnonzero((f - model.f_min < tol) | (model.f_max - f < tol)).tolist())


def test_alias_and_registration():
    model = get_model("awiwi-index")
    assert make_solver("realtime", model).name == "kernel-interior-point"
    with pytest.raises(UsageError, match="norm=fro"):
        make_solver("realtime", model, options={"norm": "max"})


def test_matches_ipopt_on_the_seeded_suite(solvers):
    """The bar of the solvers issue on a smaller set: objective within 1e-6 relative (or 1e-9
    absolute) of IPOPT's, exact torque and zero bound violation on every request."""
    model, rt, ip = solvers
    requests = suite(model, 60 if model.constant_coupling else 30, seed=20)
    for req in requests:
        ours, ref = rt.run(req), ip.run(req)
        assert ours.status == Status.SOLVED, req.id
        assert ours.metrics.tau_error <= 1e-9
        assert ours.metrics.bound_violation == 0.0
        excess = ours.metrics.objective - ref.metrics.objective
        assert excess <= max(1e-6 * ref.metrics.objective, 1e-9), req.id
        assert 1 <= ours.iterations <= rt.options.max_iter


def test_kernel_basis_from_the_thumb_blocks():
    """W and pinv(P^T) from the block structure (no SVD) at varying q: orthonormal, in the
    kernel, and pinv equal to NumPy's."""
    model = get_model("awiwi-thumb")
    q = ca.SX.sym("q", model.n)
    fn = ca.Function(
        "basis", [q], kernel_basis(model.coupling_matrix(CASADI, q), model.coupling.block_structure)
    )
    for q_num in np.random.default_rng(1).uniform(-0.5, 0.5, (5, model.n)):
        pinv, W = (np.asarray(a) for a in fn(q_num))
        P = model.P(q_num)
        assert W.shape == (model.m, model.kernel_dim)
        np.testing.assert_allclose(W.T @ W, np.eye(model.kernel_dim), atol=1e-12)
        np.testing.assert_allclose(P.T @ W, 0.0, atol=1e-14)
        np.testing.assert_allclose(pinv, np.linalg.pinv(P.T), atol=1e-9)


def _interior_request(model):
    f_in = np.random.default_rng(0).uniform(30.0, 90.0, model.m)
    _, tau, K = model.evaluate(f_in)
    return f_in, tau, K


def test_no_active_bound_when_the_stiffness_is_achievable():
    model = get_model("awiwi-index")
    rt, ip = make_solver("realtime", model), make_solver("ipopt", model)
    _, tau, K = _interior_request(model)
    req = Request(tau, K)
    ours, ref = rt.run(req), ip.run(req)
    assert ours.metrics.objective <= 1e-12
    assert active_set(model, ours.f) == active_set(model, ref.f) == set()


@pytest.mark.parametrize("tendon", [3, 4])
def test_one_active_bound(tendon):
    """K_des = K_q(f_t) for torque-exact target forces f_t with one tendon 3 N below f_min
    (the spring law is defined there, errata 9): the optimum holds that tendon at f_min."""
    model = get_model("awiwi-index")
    rt, ip = make_solver("realtime", model), make_solver("ipopt", model)
    f_in, _, _ = _interior_request(model)
    _, W = model.torque_basis()
    d = W @ W[tendon]  # the kernel direction that moves this tendon most
    target = f_in - d * (f_in[tendon] - model.f_min[tendon] + 3.0) / d[tendon]
    assert target[tendon] == pytest.approx(model.f_min[tendon] - 3.0)
    _, tau, K = model.evaluate(target)
    ours, ref = rt.run(Request(tau, K)), ip.run(Request(tau, K))
    assert active_set(model, ours.f) == active_set(model, ref.f) == {tendon}
    assert ours.metrics.objective == pytest.approx(ref.metrics.objective, rel=1e-8)
    assert ours.metrics.objective > 1e-3  # the bound costs stiffness: it is really active


@pytest.mark.parametrize("scale", [0.3, 3.0])
def test_many_active_bounds(scale):
    """A stiffness far below (0.3x) or above (3x) what mid-range forces give: four bounds (the
    kernel dimension) active at the optimum, the same as IPOPT's."""
    model = get_model("awiwi-index")
    rt, ip = make_solver("realtime", model), make_solver("ipopt", model)
    _, tau, _ = _interior_request(model)
    K = scale * model.evaluate(np.full(model.m, 60.0))[2]
    ours, ref = rt.run(Request(tau, K)), ip.run(Request(tau, K))
    expected = active_set(model, ref.f)
    assert len(expected) == model.kernel_dim
    assert active_set(model, ours.f) == expected
    assert ours.metrics.objective == pytest.approx(ref.metrics.objective, rel=1e-8)


def test_warm_start_same_answer_fewer_iterations(solvers):
    """A smooth 100-tick trajectory, each tick warm-started from the previous answer: the same
    objective as a cold start and fewer iterations in total."""
    model, rt, _ = solvers
    cold_total = warm_total = 0
    previous = None
    for k in range(100):
        t = 0.01 * k
        f = 50 + 30 * np.sin(2 * np.pi * (t + np.arange(model.m) / model.m))
        q = None if model.constant_coupling else 0.3 * np.sin(2 * np.pi * t + np.arange(model.n))
        _, tau, K = model.evaluate(f, q)
        req = Request(tau, K * (1.2 + 0.3 * np.cos(2 * np.pi * t)), q)
        cold = rt.run(req)
        warm = rt.run(req, warm_start=previous) if previous is not None else cold
        previous = warm.f
        assert warm.status == cold.status == Status.SOLVED
        assert warm.metrics.objective == pytest.approx(cold.metrics.objective, rel=1e-8, abs=1e-9)
        assert warm.metrics.bound_violation == 0.0
        cold_total += cold.iterations
        warm_total += warm.iterations
    assert warm_total < 0.8 * cold_total


def test_warm_start_from_the_solution_itself(solvers):
    model, rt, _ = solvers
    for req in suite(model, 10, seed=21):
        cold = rt.run(req)
        warm = rt.run(req, warm_start=cold.f)
        assert warm.iterations <= cold.iterations
        assert warm.metrics.objective == pytest.approx(cold.metrics.objective, rel=1e-8, abs=1e-9)


@pytest.mark.parametrize("factor", [3.0, 1e6])
def test_infeasible_torque(solvers, factor):
    """Beyond the torque the bounds allow: in-bounds forces, status infeasible_torque, and the
    2-norm torque error is the smallest in the box (no worse than the LP's closest forces)."""
    model, rt, _ = solvers
    req0 = suite(model, 1, seed=22)[0]
    P = model.P(req0.q)
    tau = factor * np.abs(P).sum(axis=0) * model.f_max.max()
    res = rt.run(Request(tau, req0.K_des, req0.q))
    assert res.status == Status.INFEASIBLE_TORQUE
    assert res.metrics.bound_violation == 0.0
    f_lp, err_lp = closest_torque_forces(model, P, tau)
    assert res.metrics.tau_error >= err_lp - 1e-9
    ours_2 = np.linalg.norm(P.T @ res.f - tau)
    assert ours_2 <= np.linalg.norm(P.T @ f_lp - tau) * (1 + 1e-9) + 1e-12


def test_iteration_cap_keeps_forces_safe():
    """Two iterations are not enough: status iteration_limit, still exact torque (fallback to
    the torque-only forces when the iterate is not yet feasible) and in bounds."""
    model = get_model("awiwi-index")
    rt = make_solver("realtime", model, options={"max_iter": 2})
    for req in random_requests(model, 10, seed=23):
        res = rt.run(req)
        assert res.iterations <= 2
        assert res.status == Status.ITERATION_LIMIT
        assert res.metrics.tau_error <= 1e-9
        assert res.metrics.bound_violation == 0.0


def test_absurd_input_returns_the_safe_forces():
    """Finite but absurd entries (beyond 1e12) are invalid input: the previous forces when they
    are in bounds, else the mid-range pretension."""
    model = get_model("awiwi-index")
    impl = make_solver("realtime", model).impl
    req = random_requests(model, 1, seed=24)[0]
    bad = Request(req.tau_des, req.K_des * 1e13)
    out = impl.solve(bad, None)
    assert out.status == Status.INVALID_INPUT
    np.testing.assert_array_equal(out.f, 0.5 * (model.f_min + model.f_max))
    previous = np.full(model.m, 20.0)
    np.testing.assert_array_equal(impl.solve(bad, previous).f, previous)


def test_cold_start_is_the_midrange_forces():
    """The start point of a cold solve is forcedist.feasibility.midrange_forces."""
    model = get_model("awiwi-index")
    fns = make_solver("realtime", model).impl.functions
    req = random_requests(model, 1, seed=25)[0]
    zeros = np.zeros(model.m)
    data, _, _ = fns.setup(req.tau_des, req.K_des.ravel(order="F"), model.q_nominal, zeros, 0)
    state = fns.start(data, zeros, 0)
    f_start = fns.finish(state, data)[0]
    expected = np.clip(midrange_forces(model, req.tau_des, None), model.f_min, model.f_max)
    np.testing.assert_allclose(np.asarray(f_start).ravel(), expected, atol=1e-9)


def test_batch_equals_one_at_a_time(solvers):
    model, rt, _ = solvers
    requests = suite(model, 12, seed=26)
    requests[3] = Request(requests[3].tau_des * 100, requests[3].K_des, requests[3].q)
    requests[4] = Request(requests[4].tau_des, requests[4].K_des * 1e13, requests[4].q)
    F, statuses = rt.impl.solve_batch(requests)
    for i, req in enumerate(requests):
        one = rt.impl.solve(req, None)
        np.testing.assert_allclose(F[i], one.f, atol=1e-9)
        assert statuses[i] == one.status
    assert statuses[3] == Status.INFEASIBLE_TORQUE
    assert statuses[4] == Status.INVALID_INPUT
    assert judge(model, requests[0], F[0]).bound_violation == 0.0
