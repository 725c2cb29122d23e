"""The linearised bound (:mod:`forcedist.kernel.linearized`): its bound on min phi is never
above phi at a feasible point, its bound on the (7.6) optimum never above the certified
optimum (at every local minimum of two-minimum requests, and at arbitrary feasible points), a
worse minimum is never certified, and it certifies the single-start real-time answers on
awiwi-index that the Lagrangian bound leaves open."""

from __future__ import annotations

import numpy as np
import pytest
from kernel_cases import FINGER, SHEATH, feasible_points, kernel_form, minima

from forcedist.kernel.certificate import certify, gap_tolerance
from forcedist.kernel.linearized import MAX_LPS, _Terms, linearized_certify, phi_minimum
from forcedist.models import get_model
from forcedist.problem import Status
from forcedist.sampling import random_requests
from forcedist.solve import make_solver


def terms_at(prob, f):
    k, _, _ = prob.stiffness(f)
    nu = prob.Aw @ k + prob.Bw @ f - prob.w * prob.kd
    return _Terms(list(prob.laws), prob.Aw.T @ nu, prob.Bw.T @ nu)


@pytest.mark.parametrize(("name", "count"), [(FINGER, 12), ("awiwi-index", 6), ("awiwi-thumb", 4)])
def test_the_phi_bound_is_below_phi_at_feasible_points(name, count):
    """min_F phi >= the bound, checked at 200 feasible points per request: for the terms at a
    random feasible point (the bound holds for any f^) with the target unreachable (the first
    LP point is below it), and for the terms at a local minimum with its certificate's target,
    stopped at 2 LPs (open boxes left: the bound is theirs) and at 40; finite every time."""
    model = get_model(name)
    form = kernel_form(model)
    rng = np.random.default_rng(5)
    for request in random_requests(model, count, seed=4, q_range=0.3):
        prob = form.problem(request.validated(model.n))
        f_min = minima(prob)[0][1]
        for f_hat, targets in (
            (feasible_points(prob, rng, 1)[0], [(np.inf, 40)]),
            (f_min, [(None, 2), (None, 40)]),
        ):
            terms = terms_at(prob, f_hat)
            phi = [float(terms.value(f).sum()) for f in feasible_points(prob, rng, 200)]
            phi_hat = float(terms.value(f_hat).sum())
            phi.append(phi_hat)
            for target, max_lps in targets:
                J = prob.objective(prob.W.T @ (f_hat - prob.f0))
                target = phi_hat - gap_tolerance(J) if target is None else target
                low, lps = phi_minimum(prob, terms, f_hat, target, max_lps)
                assert np.isfinite(low) and 1 <= lps <= max_lps
                assert low <= min(phi) + 1e-9 * (1 + abs(min(phi)))


def test_the_floor_is_below_each_term():
    """e_i(s) <= h_i(x) - s x over the range, on 2,000 points, for slopes and rho of both
    signs and rho = 0, on the three spring laws of awiwi-index, awiwi-thumb and the sheath
    hand's table; and within 1e-6 of the sampled minimum (the floor is not just low)."""
    for name in ("awiwi-index", "awiwi-thumb", SHEATH):
        model = get_model(name)
        prob = kernel_form(model).problem(random_requests(model, 1, seed=0)[0].validated(model.n))
        rng = np.random.default_rng(2)
        for rho in (-3.0, 0.0, 2.5):
            terms = _Terms(list(prob.laws), np.full(prob.m, rho), rng.normal(size=prob.m))
            for i in range(prob.m):
                lo, hi = np.sort(rng.uniform(prob.f_min[i], prob.f_max[i], 2))
                x = np.linspace(lo, hi, 2000)
                for s in rng.normal(scale=5.0, size=3):
                    h = np.array([terms.at(i, v) for v in x]) - s * x
                    e = terms.floor(i, lo, hi, s)
                    assert e <= h.min() + 1e-9 * (1 + abs(h.min()))
                    assert e >= h.min() - 1e-6 * (1 + abs(h.min()))


@pytest.mark.parametrize(("name", "count", "q_range"), [(FINGER, 40, 0.4), (SHEATH, 20, 0.4)])
def test_never_above_the_certified_optimum_and_a_worse_minimum_is_not_certified(
    name, count, q_range
):
    """At every local minimum the global solver's starts find on two-minimum requests, and at
    random feasible points, the bound is at most J* (certified by ``global``); a certified
    minimum is within its gap of J*, so the worse minimum is never certified. At least two
    two-minimum requests occur, and the better minimum is certified on some of them."""
    model = get_model(name)
    form, best = kernel_form(model), make_solver("global", model)
    rng = np.random.default_rng(3)
    two_minima, better_certified = 0, 0
    for request in random_requests(model, count, seed=1, q_range=q_range):
        prob = form.problem(request.validated(model.n))
        found = minima(prob)
        if len(found) < 2:
            continue
        two_minima += 1
        ref = best.run(request)
        assert ref.status == Status.SOLVED and ref.info["certified"] and ref.metrics
        J_star = ref.metrics.objective
        for value, f in found:
            cert = linearized_certify(prob, f, value)
            assert cert.lower_bound <= J_star + 1e-9 * (1 + J_star)
            if cert.certified:
                assert value - J_star <= gap_tolerance(value) + 1e-12
            if value > J_star + 1e-3 * (1 + J_star):  # stopped at an LP point below
                assert not cert.certified and cert.lps < MAX_LPS
        better_certified += linearized_certify(prob, found[0][1], found[0][0]).certified
        for f in feasible_points(prob, rng, 5):
            J = prob.objective(prob.W.T @ (f - prob.f0))
            assert linearized_certify(prob, f, J).lower_bound <= J_star + 1e-9 * (1 + J_star)
    assert two_minima >= 2 and better_certified >= 1


def test_it_certifies_the_answers_the_lagrangian_bound_leaves_open():
    """The single-start real-time answers on 30 awiwi-index requests: every one certified by
    the linearised bound (measured on the multi-start answers of the bench's random suite: 40
    of 40, 7 LPs median, benchmarks/tools/root_gaps.py), at least 10 of them not by the
    Lagrangian bound, and its bound never below the Lagrangian one."""
    model = get_model("awiwi-index")
    solver = make_solver("realtime", model, options={"multistart": False})
    form = kernel_form(model)
    opened = 0
    for request in random_requests(model, 30, seed=0):
        res = solver.run(request)
        assert res.status == Status.SOLVED and res.metrics is not None
        prob = form.problem(request.validated(model.n))
        base = certify(prob, res.f, res.metrics.objective)
        cert = linearized_certify(prob, res.f, res.metrics.objective)
        assert cert.certified and cert.lower_bound >= base.lower_bound
        opened += not base.certified
    assert opened >= 10


def test_the_global_solver_certifies_at_the_root():
    """Where the linearised bound closes the gap, ``global`` answers with no tree (0 nodes),
    certified, and no worse than the real-time solver's multi-start answer; it must happen on
    at least half of 8 random requests (measured: 40 of 40 of the bench's random suite)."""
    model = get_model("awiwi-index")
    best, rt = make_solver("global", model), make_solver("realtime", model)
    roots = 0
    for request in random_requests(model, 8, seed=6):
        ref, local = best.run(request), rt.run(request)
        assert ref.status == Status.SOLVED and ref.info["certified"] and ref.metrics
        assert local.metrics is not None
        assert ref.metrics.objective <= local.metrics.objective + gap_tolerance(
            ref.metrics.objective
        )
        roots += ref.info["nodes"] == 0 and ref.info["lps"] >= 1
    assert roots >= 4


def test_the_lp_matches_linprog_and_reports_infeasible_rows():
    """forcedist.qp.highs.solve_lp (the bound's LPs) on random bounded LPs: the optimum and the
    rows' duals of scipy's linprog (the sign the bound's multipliers read), and 'infeasible'
    for rows x_0 <= -1, -x_0 <= 0."""
    from scipy.optimize import linprog

    from forcedist.qp.highs import solve_lp

    rng = np.random.default_rng(3)
    for _ in range(5):
        A = np.vstack([rng.normal(size=(30, 6)), np.eye(6), -np.eye(6)])
        b = np.concatenate([rng.uniform(0.5, 2.0, 30), np.ones(12)])
        cost = rng.normal(size=6)
        status, x, duals = solve_lp(cost, A, b)
        ref = linprog(cost, A_ub=A, b_ub=b, bounds=[(None, None)] * 6, method="highs")
        assert status == "optimal" and x is not None and duals is not None
        assert cost @ x == pytest.approx(ref.fun, abs=1e-9)
        assert np.all(duals <= 1e-12) and np.allclose(duals, ref.ineqlin.marginals, atol=1e-9)
        assert cost @ x == pytest.approx(duals @ b, abs=1e-9)  # strong duality
    A = np.zeros((2, 3))
    A[0, 0], A[1, 0] = 1.0, -1.0
    assert solve_lp(np.ones(3), A, np.array([-1.0, 0.0]))[0] == "infeasible"
