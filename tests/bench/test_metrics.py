"""Benchmark metrics and aggregation on hand-made cases with known answers."""

import math

import numpy as np
import pytest

from forcedist.bench.config import Profile, load_config
from forcedist.bench.metrics import (
    aggregate,
    is_success,
    make_row,
    max_step,
    normalise,
    penalised_times,
    recommend,
    shifted_geomean,
    suboptimality,
)
from forcedist.bench.suites import Case
from forcedist.judging import judge
from forcedist.problem import Request, Result, Status


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def test_shifted_geomean_known_values():
    assert shifted_geomean([1.0, 100.0], 0.0) == pytest.approx(10.0)
    # exp(mean(log 11, log 110)) - 10 = sqrt(1210) - 10
    assert shifted_geomean([1.0, 100.0], 10.0) == pytest.approx(math.sqrt(1210.0) - 10.0)
    assert shifted_geomean([5.0, 5.0, 5.0], 10.0) == pytest.approx(5.0)
    assert math.isnan(shifted_geomean([], 10.0))


def test_failures_count_as_the_limit():
    rows = [
        {"success": True, "solve_time_us": 20.0},
        {"success": False, "solve_time_us": 5.0},  # fast but wrong: counted as the limit
        {"success": False, "solve_time_us": 3000.0},  # slower than the limit: its own time
    ]
    assert penalised_times(rows, 1000.0) == [20.0, 1000.0, 3000.0]


def test_normalise_best_is_one():
    out = normalise({"a": 4.0, "b": 2.0, "c": float("nan")})
    assert out["b"] == 1.0 and out["a"] == 2.0 and math.isnan(out["c"])


def test_success_needs_status_and_judge(cfg):
    assert is_success("solved", 1e-6, 1e-6, cfg)  # tolerances are inclusive
    assert not is_success("solved", 2e-6, 0.0, cfg)
    assert not is_success("solved", 0.0, 2e-6, cfg)
    assert not is_success("iteration_limit", 0.0, 0.0, cfg)


def test_suboptimality_relative_with_floor():
    assert suboptimality(3.0, 2.0, 1e-9) == pytest.approx(0.5)
    assert suboptimality(1e-12, 0.0, 1e-9) == pytest.approx(1e-3)  # floor when J* = 0
    assert suboptimality(1.0, 2.0, 1e-9) == pytest.approx(-0.5)
    assert math.isnan(suboptimality(1.0, float("nan"), 1e-9))


def test_max_step():
    assert max_step([[0.0, 0.0], [1.0, 0.5], [0.5, 3.0]]) == pytest.approx(2.5)
    assert max_step([[1.0, 2.0]]) == 0.0


def _case(index, f, model, K_scale=1.0):
    _, tau, K = model.evaluate(f)
    req = Request(tau_des=tau, K_des=K_scale * K, id=f"hand-{index}")
    return Case(index, req.validated(model.n), "hand", Status.SOLVED)


def _result(model, case, f, status=Status.SOLVED, time_us=10.0):
    r = Result(f=np.asarray(f, float), status=status, solve_time_us=time_us)
    r.metrics = judge(model, case.request, r.f)
    return r


def test_row_from_known_forces(index, cfg):
    """K_des = K_q(f0) and tau = P^T f0: f0 itself is exact (zero error, J* = 0); a force
    10 N above f_max is a 10 N bound violation and not a success."""
    f0 = np.full(index.m, 50.0)
    case = _case(0, f0, index)
    profile = Profile("hand", "hand", "7.6")
    row = make_row("s", index.name, case, profile, _result(index, case, f0), 0.0, 1.0, None, cfg)
    assert row["success"] and row["tau_error"] < 1e-12 and row["stiffness_error"] < 1e-9
    assert row["suboptimality"] == pytest.approx(0.0, abs=1e-6)
    bad = f0.copy()
    bad[0] = index.f_max[0] + 10.0
    row = make_row("s", index.name, case, profile, _result(index, case, bad), 0.0, 1.0, None, cfg)
    assert row["bound_violation"] == pytest.approx(10.0)
    assert not row["success"]
    # the (7.6) objective 0.5 ||K_q - K_des||_F^2 of a known stiffness error: K_des = 2 K_q(f0)
    case2 = _case(1, f0, index, K_scale=2.0)
    row = make_row("s", index.name, case2, profile, _result(index, case2, f0), 1.0, 1.0, None, cfg)
    K = index.evaluate(f0)[2]
    assert row["objective"] == pytest.approx(0.5 * np.sum(K**2))
    assert row["stiffness_error_rel"] == pytest.approx(0.5)
    r = _result(index, case2, f0, status=Status.ITERATION_LIMIT)
    assert not make_row("s", index.name, case2, profile, r, 1.0, 1.0, None, cfg)["success"]


def _row(
    solver, index, success, time_us, stiff=0.1, expected="solved", status=None, f=None, sub=0.0
):
    return {
        "model": "m",
        "solver": solver,
        "formulation": "7.6",
        "index": index,
        "expected": expected,
        "status": status or ("solved" if success else "iteration_limit"),
        "success": success,
        "solve_time_us": time_us,
        "build_time_us": 1000.0,
        "tau_error": 0.0,
        "bound_violation": 0.0,
        "stiffness_error_rel": stiff,
        "stiffness_error": stiff,
        "stiffness_error_max": stiff,
        "suboptimality": sub,
        "iterations": 3,
        "achievable": None,
        "kind": "hand",
        "f": f if f is not None else [float(index), 0.0],
    }


def test_aggregate_rates_geomean_and_normalisation(cfg):
    rows = [
        _row("fast", 0, True, 10.0),
        _row("fast", 1, True, 10.0),
        _row("fast", 2, False, 0.0, expected="infeasible_torque", status="infeasible_torque"),
        _row("slow", 0, True, 90.0),
        _row("slow", 1, False, 90.0),  # a failure: counted as failure_time_us
        _row("slow", 2, False, 0.0, expected="infeasible_torque", status="solved"),
    ]
    aggs = {s["solver"]: s for s in aggregate(rows, cfg, chained=True)}
    fast, slow = aggs["fast"], aggs["slow"]
    assert fast["n"] == 3 and fast["n_feasible"] == 2
    assert fast["success_rate"] == 1.0 and slow["success_rate"] == 0.5
    assert fast["infeasible_flagged"] == 1.0 and slow["infeasible_flagged"] == 0.0
    shift, limit = cfg.shift_us, cfg.failure_time_us
    assert fast["sgm_us"] == pytest.approx(10.0)
    expected_slow = math.sqrt((90.0 + shift) * (limit + shift)) - shift
    assert slow["sgm_us"] == pytest.approx(expected_slow)
    assert fast["sgm_norm"] == 1.0
    assert slow["sgm_norm"] == pytest.approx(expected_slow / 10.0)
    assert fast["within_1kHz"] == 1.0 and fast["every_tick_3kHz"]
    assert fast["max_force_step"] == pytest.approx(1.0)  # f[0] = index 0, 1, 2


def test_recommend_prefers_budget_then_optimum_then_success_then_stiffness(cfg):
    rows = [_row("exact-fast", i, True, 100.0, stiff=0.30) for i in range(10)]
    rows += [_row("exact-fast-worse", i, True, 50.0, stiff=0.90) for i in range(10)]
    # feasible (success) but far from the optimum, like a torque-only baseline
    rows += [_row("baseline-fast", i, True, 10.0, stiff=0.20, sub=5.0) for i in range(10)]
    rows += [_row("flaky-fast", i, i > 0, 20.0, stiff=0.10) for i in range(10)]
    rows += [_row("exact-slow", i, True, 5000.0, stiff=0.30) for i in range(10)]
    chosen, ranking = recommend(rows, cfg, "m")
    assert chosen["solver"] == "exact-fast"
    assert [e["solver"] for e in ranking] == [
        "exact-fast",
        "exact-fast-worse",
        "flaky-fast",  # 9 of 10 at the optimum
        "baseline-fast",  # 0 of 10
        "exact-slow",
    ]
    assert not ranking[-1]["meets_budget"]
    chosen, _ = recommend([r for r in rows if r["solver"] == "exact-slow"], cfg, "m")
    assert chosen is None
