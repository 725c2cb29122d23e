"""The cheap certificate of a local answer (:mod:`forcedist.kernel.certificate`): its bound is
never above the certified global optimum (at local minima, including the worse minimum of
two-minimum requests, and at arbitrary feasible points with arbitrary multipliers), and it
certifies exactly where the separable relaxation is exact.
Measured: 4 s in the full suite (CI, 2026-12-18: 2 cores, two xdist workers, builds cached
by the files before it in its worker)."""

from __future__ import annotations

import numpy as np
import pytest
from kernel_cases import FINGER, SHEATH, feasible_points, kernel_form, minima

from forcedist import Request
from forcedist.kernel.certificate import certify, dual_bound, gap_tolerance, multipliers
from forcedist.models import get_model
from forcedist.problem import Status
from forcedist.sampling import random_requests
from forcedist.solve import make_solver


@pytest.mark.parametrize(
    ("name", "count", "q_range"), [(FINGER, 40, 0.4), (SHEATH, 20, 0.4), ("awiwi-index", 3, 0.0)]
)
def test_bound_never_above_the_certified_optimum(name, count, q_range):
    """At every local minimum the starts find, and at random feasible points with random
    multipliers (the bound holds for any choice), the bound is at most J* (certified by
    ``global``); a certified minimum is within its gap of J*, so a worse minimum of a
    two-minimum request is never certified. Requests with two minima must occur."""
    model = get_model(name)
    form, best = kernel_form(model), make_solver("global", model)
    rng = np.random.default_rng(3)
    two_minima, checked = 0, 0
    for request in random_requests(model, count, seed=1, q_range=q_range):
        prob = form.problem(request.validated(model.n))
        found = minima(prob)
        if name != "awiwi-index" and len(found) < 2:
            continue
        ref = best.run(request)
        assert ref.status == Status.SOLVED and ref.info["certified"] and ref.metrics
        J_star = ref.metrics.objective
        two_minima += len(found) > 1
        for value, f in found:
            cert = certify(prob, f, value)
            checked += 1
            assert cert.lower_bound <= J_star + 1e-9 * (1 + J_star)
            if cert.certified:
                assert value - J_star <= gap_tolerance(value) + 1e-12
            elif value > J_star + 1e-3 * (1 + J_star):
                assert not cert.certified
        for f in feasible_points(prob, rng, 20):
            lam = rng.normal(scale=0.1, size=prob.m)
            assert dual_bound(prob, f, lam) <= J_star + 1e-9 * (1 + J_star)
    assert checked > 0
    if name != "awiwi-index":
        assert two_minima >= 2


def test_worse_minimum_is_not_certified_and_the_better_is_bounded():
    """On two-minimum requests of the 3-tendon finger, the worse local minimum is never
    certified (its bound is below it by more than the gap)."""
    model = get_model(FINGER)
    form = kernel_form(model)
    worse = 0
    for request in random_requests(model, 40, seed=1, q_range=0.4):
        prob = form.problem(request.validated(model.n))
        found = minima(prob)
        if len(found) < 2 or found[1][0] - found[0][0] <= 1e-3 * (1 + found[0][0]):
            continue
        value, f = found[1]
        cert = certify(prob, f, value)
        assert not cert.certified and cert.lower_bound <= found[0][0] + 1e-9
        worse += 1
    assert worse >= 2


def test_certified_exactly_where_the_separable_relaxation_is_exact():
    """At the single-start real-time answers on awiwi-index, the bound meets the objective
    (certified) wherever no tendon inside its force range has a term rho_i k_i(f) that bends
    down (rho_i k_i'' < 0, rho = Aw^T r): the relaxation's gap is only those tendons'. Both
    outcomes must occur."""
    model = get_model("awiwi-index")
    solver = make_solver("realtime", model, options={"multistart": False})
    form = kernel_form(model)
    seen = set()
    for request in random_requests(model, 30, seed=0):
        res = solver.run(request)
        assert res.status == Status.SOLVED and res.metrics is not None
        prob = form.problem(request.validated(model.n))
        cert = certify(prob, res.f, res.metrics.objective)
        alpha = prob.W.T @ (res.f - prob.f0)
        _, _, k2 = prob.stiffness(res.f)
        rho = prob.Aw.T @ prob.residual(alpha)
        inside = (res.f > model.f_min + 1e-6) & (res.f < model.f_max - 1e-6)
        bends = bool(np.any(inside & (rho * k2 < -1e-12 * np.abs(rho).max())))
        assert cert.certified or bends
        assert cert.lower_bound <= res.metrics.objective
        seen.add(cert.certified)
    assert seen == {True, False}


def test_an_achievable_stiffness_is_certified_by_the_sum_of_squares():
    """K_des made by forces in bounds: J* = 0, and the answer (J about 0) is certified."""
    model = get_model("awiwi-index")
    f = np.linspace(20.0, 90.0, model.m)
    _, tau, K = model.evaluate(f, model.q_nominal)
    request = Request(tau_des=tau, K_des=K)
    prob = kernel_form(model).problem(request.validated(model.n))
    alpha = prob.W.T @ (f - prob.f0)
    cert = certify(prob, prob.forces(alpha), prob.objective(alpha))
    assert cert.certified and cert.gap <= 1e-9


def test_multipliers_meet_the_first_order_conditions():
    """The least-squares multipliers of an interior-point answer, from its forces alone:
    grad + W^T lam is about 0, each of the sign of its active bound, 0 off the bounds."""
    model = get_model("awiwi-index")
    solver = make_solver("realtime", model, options={"multistart": False})
    form = kernel_form(model)
    for request in random_requests(model, 6, seed=2):
        res = solver.run(request)
        prob = form.problem(request.validated(model.n))
        lam = multipliers(prob, res.f)
        g = prob.derivatives(prob.W.T @ (res.f - prob.f0))[1]
        assert np.linalg.norm(g + prob.W.T @ lam) <= 1e-5 * (1 + np.linalg.norm(g))
        tol = 1e-6 * (1 + np.abs(lam).max())
        assert np.all((lam <= tol) | (res.f >= model.f_max - 1e-6))
        assert np.all((lam >= -tol) | (res.f <= model.f_min + 1e-6))
