"""Batched sweeps (forcedist.batch): batched and one-at-a-time answers agree.

Measured: 5 s in the full suite (CI, 2026-12-18: 2 cores, two xdist workers, builds cached
by the files before it in its worker).
"""

from __future__ import annotations

import numpy as np
import pytest

from forcedist import Request, Status, get_model, make_solver
from forcedist.batch import BatchSolver, solve_batch, throughput
from forcedist.sampling import random_requests


def _mixed_requests(model, count, seed):
    """Feasible requests plus an infeasible torque and an invalid one."""
    reqs = random_requests(model, count, seed=seed, q_range=0.2)
    q = reqs[0].q
    reqs.append(Request(np.full(model.n, 50.0), np.eye(model.n), q, id="infeasible"))
    reqs.append(Request(np.full(model.n, np.nan), np.eye(model.n), q, id="invalid"))
    return reqs


def _single(solver, requests):
    results = [solver.run(r) for r in requests]
    return np.array([r.f for r in results]), [r.status for r in results]


@pytest.mark.parametrize("name", ["awiwi-index", "awiwi-thumb"])
@pytest.mark.parametrize("solver", ["realtime", "ipopt"])
def test_batch_matches_single_exact_solvers(name, solver):
    """The exact (7.6) solvers: batched (solve_batch when the solver has one, else the loop) and
    BoundSolver.run agree to 1e-9 N with the same statuses, infeasible and invalid rows included."""
    model = get_model(name)
    requests = _mixed_requests(model, 12, seed=5)
    runner = BatchSolver(solver, model, "7.6")
    F, statuses = runner.solve(requests)
    F1, s1 = _single(runner.solver, requests)
    assert statuses == s1
    assert statuses[-2:] == [Status.INFEASIBLE_TORQUE, Status.INVALID_INPUT]
    assert np.all(np.isnan(F[-1])) and np.all(np.isnan(F1[-1]))
    np.testing.assert_allclose(F[:-1], F1[:-1], rtol=0, atol=1e-9)
    # the infeasible row is in bounds (closest torque), not a violating answer
    assert np.all(F[-2] >= model.f_min) and np.all(F[-2] <= model.f_max)


def test_jax_vmap_matches_single():
    """gradient-jax's vmapped batch and its single jitted call compute the same iterations. After
    about 20 iterations of Algorithm 2 the two XLA programs' last-bit differences start to grow
    (the corrected step doubles on acceptance); at 1000 iterations the forces differ by ~1e-6 N,
    which :func:`throughput` reports. So the 1e-9 agreement is checked at 15 iterations."""
    model = get_model("awiwi-index")
    requests = _mixed_requests(model, 10, seed=6)
    options = {"iterations": 15}
    F, statuses = solve_batch("gradient-jax", model, requests, "7.7", options)
    F1, s1 = _single(make_solver("gradient-jax", model, "7.7", options), requests)
    assert statuses == s1
    np.testing.assert_allclose(F[:-1], F1[:-1], rtol=0, atol=1e-9)
    assert statuses[-1] == Status.INVALID_INPUT


def test_throughput_rows():
    model = get_model("awiwi-index")
    rows = throughput(model, random_requests(model, 12, seed=7), repeats=1)
    paths = {r["solver"]: r for r in rows}
    assert "gradient-jax" in paths and paths["gradient-jax"]["batched"]
    for r in rows:
        assert set(r) >= {"path", "requests_per_s", "max_abs_diff_vs_single"}
        assert r["requests"] == 12 and np.isfinite(r["requests_per_s"]) and r["requests_per_s"] > 0
        assert 0 <= r["max_abs_diff_vs_single"] < 1e-3  # same answers up to rounding drift
    if "realtime" in paths:
        assert paths["realtime"]["max_abs_diff_vs_single"] <= 1e-9
