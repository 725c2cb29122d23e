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
    assert on["guard_active_pct"] == 0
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


def test_the_chain_tracks_the_torque_and_every_request_is_solved(study) -> None:
    for row in study.rows:
        assert row["solver_statuses"].startswith("solved") and "," not in row["solver_statuses"]
        assert row["kept_previous"] == 0
        # the tendon loops' lag: well under the 0.12 N m disturbance on the MCP joint
        assert row["torque_error_rms_Nm"] < 0.03
        assert row["f_min_N"] > 4.0 and row["f_max_N"] < 120.0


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
