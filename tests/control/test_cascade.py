"""The cascade: user K_eff -> (8.2) -> distribution -> tendon force control -> finger, with the
K_imp correction, on awiwi-index."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from forcedist.control.cascade import (
    CascadeParams,
    SolverDistribution,
    cascade_study,
    choose_solver,
)
from forcedist.errors import UsageError
from forcedist.problem import Result, Status


@pytest.fixture(scope="module")
def study():
    params = CascadeParams()
    return cascade_study(replace(params, loop=replace(params.loop, duration=0.6)))


def _row(study, name):
    return next(row for row in study.rows if row["run"] == name)


def test_corrected_K_eff_stays_within_one_percent(study) -> None:
    on, off = _row(study, "soft, correction on"), _row(study, "soft, correction off")
    # the loop-gain bound binds at rest (all tendons at f_min + margin), for < 1 % of K_eff
    assert on["guard_active_pct"] < 50
    assert on["K_eff_dev_max_pct"] < 1.0
    assert off["K_eff_dev_max_pct"] > 3 * on["K_eff_dev_max_pct"]


def test_guard_acts_on_the_stiff_target_and_keeps_K_imp_within_bounds(study) -> None:
    guard = study.params.loop.guard
    stiff = _row(study, "stiff, correction on")
    assert stiff["guard_active_pct"] > 50
    assert stiff["K_imp_eig_min"] >= guard.k_min
    assert stiff["K_imp_eig_max"] <= guard.k_max * (1 + 1e-9)
    assert stiff["K_eff_dev_max_pct"] > 5  # the price of the guard, reported
    run = study.runs["stiff, correction on"]
    eig = np.linalg.eigvalsh(run.K_imp)
    assert eig.min() >= guard.k_min and eig.max() <= guard.k_max * (1 + 1e-9)


def test_the_chain_delivers_the_torque_within_the_force_limits(study) -> None:
    """f_dot_des fed and the tendon force rate estimated with the joint motion: the delivered
    torque follows tau_des (13.7 mN m RMS before, 0.5-0.6 now), and with the force margin the
    true forces never leave [f_min, f_max] (4.24 N before)."""
    for row in study.rows:
        assert row["solver_statuses"].startswith("solved") and "," not in row["solver_statuses"]
        assert row["kept_previous"] == 0
        assert row["torque_error_rms_mNm"] < 1.0
        assert row["torque_error_max_share_pct"] < 10.0
        assert row["f_true_min_N"] >= 5.0 and row["f_true_max_N"] <= 120.0
        assert row["below_f_min_ms"] == 0 and row["slack_events"] == 0


def test_the_guard_bounds_the_loop_gain(study) -> None:
    """K_imp <= loop_gain_max K_mech (the estimate the correction uses) at every sample."""
    bound = study.params.loop.guard.loop_gain_max
    for run in study.runs.values():
        for K_imp, K_mech in zip(run.K_imp, run.K_mech_est, strict=True):
            gain = np.linalg.eigvals(np.linalg.solve(K_mech, K_imp)).real.max()
            assert gain <= bound * (1 + 1e-9)


def test_solver_preference_list() -> None:
    params = CascadeParams(solvers=("no-such-solver", "ipopt"))
    assert choose_solver(params).name == "ipopt"
    with pytest.raises(UsageError, match="none of the solvers"):
        choose_solver(CascadeParams(solvers=("no-such-solver",)))


class _FailingSolver:
    def run(self, request, warm_start=None):
        return Result(f=np.full(8, np.nan), status=Status.NUMERICAL_FAILURE, error="test")


def test_a_failed_distribution_keeps_the_previous_forces() -> None:
    dist = SolverDistribution(_FailingSolver())
    previous = np.full(8, 7.0)
    np.testing.assert_array_equal(dist(np.zeros(4), np.eye(4), previous), previous)
    assert dist.kept_previous == 1 and dist.statuses["numerical_failure"] == 1
    with pytest.raises(RuntimeError, match="first request"):
        dist(np.zeros(4), np.eye(4), None)
