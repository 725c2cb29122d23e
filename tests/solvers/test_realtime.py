"""The exact real-time solver of (7.6) against IPOPT, with either local method (``realtime``,
the interior point, and ``active-set``), on seeded suites of both models and on constructed
active sets.
Measured: 198 s in the full suite (CI, 2026-12-18: 2 cores, two xdist workers, builds cached
by the files before it in its worker)."""

from __future__ import annotations

import functools
import json
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from forcedist.backend import CASADI
from forcedist.bench.config import load_config
from forcedist.bench.suites import make_suite
from forcedist.errors import UsageError
from forcedist.exported.driver import KEEP_ABS, KEEP_REL
from forcedist.exported.interior_point import SETTLE_STEP
from forcedist.exported.sx import kernel_basis
from forcedist.feasibility import closest_torque_forces, midrange_forces
from forcedist.judging import judge
from forcedist.models import get_model
from forcedist.problem import Request, Status
from forcedist.sampling import random_requests
from forcedist.solve import make_solver

MODELS = ("awiwi-index", "awiwi-thumb")
#: the exact solver with each local method (the same starts, driver and fallback)
METHODS = ("realtime", "active-set")


@pytest.fixture(scope="module", params=[(m, s) for m in MODELS for s in METHODS], ids=str)
def solvers(request):
    model = get_model(request.param[0])
    return model, make_solver(request.param[1], model), make_solver("ipopt", model)


def suite(model, count: int, seed: int):
    """Seeded feasible requests; the thumb at joint positions varying by +-0.4 rad."""
    return random_requests(model, count, seed, q_range=0.0 if model.constant_coupling else 0.4)


def active_set(model, f, tol=1e-6) -> set[int]:
    return set(np.flatnonzero((f - model.f_min < tol) | (model.f_max - f < tol)).tolist())


def test_alias_and_registration():
    model = get_model("awiwi-index")
    assert make_solver("kernel-interior-point", model).name == "realtime"
    assert make_solver("kernel-active-set", model).name == "active-set"
    for name in METHODS:
        with pytest.raises(UsageError, match="norm=fro"):
            make_solver(name, model, options={"norm": "max"})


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
        assert 1 <= ours.iterations <= rt.impl.functions.max_iter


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


@pytest.mark.parametrize("solver", METHODS)
def test_no_active_bound_when_the_stiffness_is_achievable(solver):
    model = get_model("awiwi-index")
    rt, ip = make_solver(solver, model), make_solver("ipopt", model)
    _, tau, K = _interior_request(model)
    req = Request(tau, K)
    ours, ref = rt.run(req), ip.run(req)
    assert ours.metrics.objective <= 1e-12
    assert active_set(model, ours.f) == active_set(model, ref.f) == set()


@pytest.mark.parametrize("solver", ["realtime", "c:realtime", "active-set", "c:active-set"])
def test_no_further_start_when_the_stiffness_is_achieved(solver):
    """J = 0 at the first start's answer: certified (the sum of squares bounds J* >= 0), so
    the further starts are skipped: the multi-start answer and iteration count are the single
    start's. Where K_des is not achievable (K_des scaled by 3, J > 0) the dual bound certifies
    this request's answer too: again no further start (where it does not they run:
    tests/solvers/test_certify_or_search.py)."""
    model = get_model("awiwi-index")
    multi = make_solver(solver, model)
    single = make_solver(solver, model, options={"multistart": False})
    _, tau, K = _interior_request(model)
    a, b = multi.run(Request(tau, K)), single.run(Request(tau, K))
    assert a.metrics.objective <= 1e-9 and a.optimality == "certified"
    assert a.iterations == b.iterations
    np.testing.assert_array_equal(a.f, b.f)
    a, b = multi.run(Request(tau, 3 * K)), single.run(Request(tau, 3 * K))
    assert a.optimality == "certified" and a.metrics.objective > 1.0
    assert a.iterations == b.iterations and 0 <= a.gap <= 1e-6 * a.metrics.objective


def test_joining_starts_change_no_answer(solvers):
    """A further start stops once it comes within join_tol of a converged start (JOIN_FRAC):
    on seeded requests the answers are those of the same starts each run to convergence
    (join_tol = 0; the same objective, forces within SETTLE_STEP where the minimum is a flat
    valley: a step that short ends a start, and two starts settle 7e-3 N apart on the thumb;
    within 1e-3 N when only steps of 1e-4 N ended one), in fewer iterations on each request
    where further starts ran (the interior point; where the first start's answer is certified
    none runs, and the counts are the single start's) or never more and fewer in all (the
    active set: on one of the 12 no further start comes near a converged one). Without the
    box search (``boxes`` 0), which certifies these first answers on awiwi-index so that no
    further start runs."""
    model, rt, _ = solvers
    rt = make_solver(rt.name, model, options={"boxes": 0})
    full = make_solver(rt.name, model, options={"boxes": 0})
    functions = full.impl.functions
    functions.join_tol = 0.0  # the rule is generated: built again with it
    functions._driver_functions("fd")
    functions.__dict__.pop("evaluators", None)
    single = make_solver(rt.name, model, options={"multistart": False, "boxes": 0})
    assert rt.impl.functions.join_tol == pytest.approx(0.01 * 115.0)
    counts = []
    for req in suite(model, 12, seed=31):
        ours, ref = rt.run(req), full.run(req)
        assert ours.status == ref.status == Status.SOLVED
        assert ours.metrics.objective == pytest.approx(ref.metrics.objective, rel=1e-9, abs=1e-12)
        np.testing.assert_allclose(ours.f, ref.f, atol=SETTLE_STEP)
        counts.append((ours.iterations, ref.iterations, single.run(req).iterations))
    assert all(a <= b for a, b, _ in counts)
    assert sum(a for a, _, _ in counts) < sum(b for _, b, _ in counts)
    assert any(b > one for _, b, one in counts)  # further starts ran somewhere
    if rt.name == "realtime":
        assert all(a < b if b > one else a == b == one for a, b, one in counts)


@pytest.mark.parametrize("solver", METHODS)
@pytest.mark.parametrize("tendon", [3, 4])
def test_one_active_bound(tendon, solver):
    """K_des = K_q(f_t) for torque-exact target forces f_t with one tendon 3 N below f_min
    (the spring law is defined there, errata 9): the optimum holds that tendon at f_min."""
    model = get_model("awiwi-index")
    rt, ip = make_solver(solver, model), make_solver("ipopt", model)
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


@pytest.mark.parametrize("solver", METHODS)
@pytest.mark.parametrize("scale", [0.3, 3.0])
def test_many_active_bounds(scale, solver):
    """A stiffness far below (0.3x) or above (3x) what mid-range forces give: four bounds (the
    kernel dimension) active at the optimum, the same as IPOPT's."""
    model = get_model("awiwi-index")
    rt, ip = make_solver(solver, model), make_solver("ipopt", model)
    _, tau, _ = _interior_request(model)
    K = scale * model.evaluate(np.full(model.m, 60.0))[2]
    ours, ref = rt.run(Request(tau, K)), ip.run(Request(tau, K))
    expected = active_set(model, ref.f)
    assert len(expected) == model.kernel_dim
    assert active_set(model, ours.f) == expected
    assert ours.metrics.objective == pytest.approx(ref.metrics.objective, rel=1e-8)


@pytest.mark.parametrize("multistart", [False, True])
def test_warm_start_same_answer_fewer_iterations(solvers, multistart):
    """A smooth 100-tick trajectory, each tick warm-started from the previous answer: the same
    objective as a cold start and fewer iterations in total (for the first start: the further
    starts are cold whatever the previous tick, and take what it saves of the shared budget,
    so with them the saving is small: 2.4 % for the active set on the thumb)."""
    model = solvers[0]
    rt = make_solver(solvers[1].name, model, options={"multistart": multistart})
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
    multi = 0.97 if solvers[1].name == "realtime" else 0.99
    assert warm_total < (multi if multistart else 0.8) * cold_total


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


@pytest.mark.parametrize("solver", METHODS)
@pytest.mark.parametrize("multistart", [False, True])
def test_iteration_cap_keeps_forces_safe(multistart, solver):
    """Two iterations (and one more per further start) are not enough: status
    iteration_limit, still exact torque (fallback to the torque-only forces when the iterate
    is not yet feasible) and in bounds; the total over the starts stays within the budget."""
    model = get_model("awiwi-index")
    options = {"max_iter": 2, "start_iter": 1, "multistart": multistart}
    rt = make_solver(solver, model, options=options)
    budget = rt.impl.functions.max_iter
    assert budget == (2 + 2 * model.kernel_dim if multistart else 2)
    for req in random_requests(model, 10, seed=23):
        res = rt.run(req)
        assert res.iterations <= budget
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
    state = fns.start(data, zeros, 0, 0)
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


FINGER = str(Path(__file__).resolve().parents[2] / "examples" / "finger-3t" / "hand.toml")


@pytest.mark.parametrize("model_name", [FINGER, "awiwi-thumb"])
def test_both_methods_reach_the_same_optimum_on_multimodal_requests(model_name):
    """The bench's multimodal requests (several local minima of (7.6)): the active-set method
    from the same starts returns the interior point's objective (within 1e-6 relative or 1e-9
    absolute), torque-exact and in bounds. On the thumb the first six and ``full-0-271``, where
    the global minimum's basin (0.2 % lower) is found only from a further start that holds the
    tendon bounding its ray."""
    model = get_model(model_name)
    cfg = load_config()
    cases = make_suite("multimodal", model, dict(cfg.suite("multimodal")), cfg.seed).cases
    if not model.constant_coupling:
        cases = cases[:6] + [c for c in cases if c.request.id == "full-0-271"]
        assert len(cases) == 7
    ip, act = make_solver("realtime", model), make_solver("active-set", model)
    for case in cases[:20]:
        a, b = act.run(case.request), ip.run(case.request)
        assert a.status == b.status == Status.SOLVED, case.request.id
        assert a.metrics.tau_error <= 1e-9 and a.metrics.bound_violation == 0.0
        gap = abs(a.metrics.objective - b.metrics.objective)
        assert gap <= max(1e-6 * b.metrics.objective, 1e-9), case.request.id


@functools.cache
def _single():
    """The example finger's single-start ``realtime`` solver (built once: the bisection below
    solves 80 requests with it)."""
    return make_solver("realtime", get_model(FINGER), options={"multistart": False})


def _basins(s: float):
    """The example finger's ``two-minima`` request with K_des[0, 0] moved by ``s``, and the
    two local minima of (7.6) there (A: the flexor at f_min, B: the extensor at f_max), each
    found by the single-start solver warm-started in its basin: (request, f_A, J_A, f_B, J_B)."""
    line = json.loads((Path(FINGER).parent / "requests.jsonl").read_text().splitlines()[0])
    req = Request(np.array(line["tau"]), np.array(line["K_des"]) + np.diag([s, 0.0]))
    out = []
    for f in (np.array([8.0, 60.0, 88.0]), np.array([45.0, 97.0, 96.0])):
        res = _single().run(req, warm_start=f)
        out += [res.f, res.metrics.objective]
    return req, *out


@functools.cache
def _crossing(margin: float) -> float:
    """The s at which basin B is lower than basin A by ``margin`` J_A (bisection: A is lower at
    s = -0.5, B at s = 0; the same for every solver parametrised below, so computed once)."""
    lo, hi = -0.5, 0.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        _, _, J_A, _, J_B = _basins(mid)
        gain = (J_A - J_B) / J_A
        lo, hi = (mid, hi) if gain < margin else (lo, mid)
    return hi


@pytest.mark.parametrize("solver", ["realtime", "c:realtime", "c:active-set"])
def test_trajectory_keeps_its_basin_unless_another_is_clearly_better(solver):
    """Basin keeping (the driver's KEEP_REL): warm-started in basin A where basin B is lower by
    half the margin, the forces stay in A (a cold solve returns B); where B is lower by ten
    times the margin, they move to B. Python and compiled C alike."""
    model = get_model(FINGER)
    rt = make_solver(solver, model)
    for factor, expect_B in ((0.5, False), (10.0, True)):
        req, f_A, J_A, f_B, J_B = _basins(_crossing(factor * KEEP_REL))
        assert np.abs(f_A - f_B).max() > 20.0 and J_B < J_A
        cold = rt.run(req)
        np.testing.assert_allclose(cold.f, f_B, atol=1e-4)
        warm = rt.run(req, warm_start=f_A)
        assert warm.status == Status.SOLVED
        np.testing.assert_allclose(warm.f, f_B if expect_B else f_A, atol=1e-4)


def test_trajectory_through_a_basin_swap():
    """K_des moves there and back across the point where the two minima swap order (24 ticks,
    warm-started): the forces jump between the basins exactly twice (once each way), and
    every tick is within the keep margin of the certified optimum of (7.6)."""
    model = get_model(FINGER)
    rt, best = make_solver("realtime", model), make_solver("global", model)
    path = np.r_[np.linspace(-0.6, 0.2, 12), np.linspace(0.2, -0.6, 12)]
    previous, jumps = None, 0
    for s in path:
        req = _basins(s)[0]
        res = rt.run(req, warm_start=previous)
        J_star = best.run(req).metrics.objective
        J = res.metrics.objective
        assert res.status == Status.SOLVED
        assert J - J_star <= KEEP_REL * J + KEEP_ABS + 1e-9 * J_star
        if previous is not None:
            jumps += np.abs(res.f - previous).max() > 20.0
        previous = res.f
    assert jumps == 2
