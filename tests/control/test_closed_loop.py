"""The closed-loop benchmark on a short grasp: the metrics order the distributions as their
design says, and the MuJoCo plant agrees with the in-house one within the stated tolerances."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from forcedist.control.closed_loop import (
    GRASP_PROFILE,
    ClosedLoopParams,
    Distribution,
    GraspLoad,
    closed_loop_figures,
    closed_loop_study,
)

# the grasp profile compressed to 0.6 s: closure from 0.05 s to 0.25 s, release at 0.4-0.55 s
SHORT = tuple((0.3 * t, s) for t, s in GRASP_PROFILE)


@pytest.fixture(scope="module")
def study():
    params = ClosedLoopParams(
        distributions=(
            Distribution("exact", "kernel-interior-point", "7.6"),
            Distribution("torque only", "torque-closed-form", "7.6"),
        ),
        load=replace(GraspLoad(grasp=(0.02, 0.25, 0.12, 0.04)), profile=SHORT),
    )
    params = replace(params, loop=replace(params.loop, duration=0.6))
    return closed_loop_study(params, time_c=False)


def _row(study, label):
    return next(r for r in study.rows if r["distribution"] == label)


def test_the_grasp_loads_the_finger(study) -> None:
    run = study.runs["exact"]
    assert np.abs(run.tau_ext[:, 1]).max() > 0.2  # the MCP grasp torque, N m
    assert np.abs(run.q).max() > 0.01  # the finger deflects under it, rad


def test_both_distributions_deliver_the_torque_within_the_limits(study) -> None:
    for row in study.rows:
        assert row["solver_statuses"] == "solved: 601"
        assert row["torque_error_rms_mNm"] < 2.0
        assert row["f_true_min_N"] >= 5.0 and row["slack_events"] == 0
        assert row["time_per_tick"] == "Python call" and row["time_median_us"] > 0


def test_the_exact_distribution_meets_the_stiffness_at_lower_forces(study) -> None:
    """The torque-only closed form sits around mid-range forces (about 60 N); the exact one
    asks for the stiffness of 20 N tendons, so its forces stay far lower."""
    exact, torque_only = _row(study, "exact"), _row(study, "torque only")
    assert exact["f_true_max_N"] < 40.0 < torque_only["f_true_min_N"]
    assert exact["K_mech_error_pct"] < torque_only["K_mech_error_pct"]


def test_mujoco_agrees_with_the_in_house_plant(study) -> None:
    checked = [r for r in study.cross_check if r["within"] != "reported"]
    assert {r["metric"] for r in checked} == set(study.params.tolerances)
    for r in checked:
        assert r["within"] is True, r


def test_figures_label_every_value_axis_with_its_unit(study) -> None:
    import matplotlib.pyplot as plt

    figures = closed_loop_figures(study)
    for fig in figures.values():
        for ax in fig.axes:
            value_label = ax.get_ylabel() if ax.get_lines() else ax.get_xlabel()
            assert value_label.endswith(")") and "(" in value_label, value_label

    for fig in figures.values():
        plt.close(fig)
