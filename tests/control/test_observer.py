"""Chapter 9: the friction observer (9.2) and its compensation on a slow sinusoid (Figure 9.3a/b),
and the ``forcedist simulate`` command line."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from forcedist.cli import main
from forcedist.control.observer import (
    FrictionObserver,
    ObserverParams,
    observer_metrics,
    simulate_observer,
)


def test_observer_estimate_converges_to_a_constant_friction() -> None:
    """(9.2), sign corrected: tau_fric_hat -> tau_fric through L / (s + L)."""
    B, L, T, tau_fric, u = 1e-4, 100.0, 1e-3, 0.02, 0.05
    v = np.zeros(1)
    obs = FrictionObserver(B, L, T, v)
    for _ in range(200):  # 0.2 s = 20 time constants
        est = obs.estimate(v)
        obs.update(np.array([u]), np.zeros(1), est)
        v = v + T * (u - tau_fric) / B  # the true actuator (9.1), tau = 0
    assert obs.estimate(v)[0] == pytest.approx(tau_fric, rel=1e-3)


def test_observer_rejects_an_unstable_discrete_gain() -> None:
    with pytest.raises(ValueError, match="L T"):
        FrictionObserver(1e-4, 1000.0, 1e-3, np.zeros(1))


@pytest.fixture(scope="module")
def rows():
    params = replace(ObserverParams(), duration=4.0)  # one period of the reference
    return {row["case"]: row for row in observer_metrics(simulate_observer(params), params)}


def test_compensation_reduces_the_tracking_error(rows) -> None:
    without, with_ = rows["without compensation"], rows["with compensation"]
    assert with_["rms_error_mrad"] < 0.4 * without["rms_error_mrad"]
    assert with_["max_error_mrad"] < 0.5 * without["max_error_mrad"]


def test_compensation_makes_the_motor_torque_chatter_near_reversals(rows) -> None:
    """Section 9.4: the stick-slip estimate gives a bang-bang style torque near reversals."""
    with_ = rows["with compensation"]
    without = rows["without compensation"]
    near = "torque_variation_near_reversal_Nm_per_s"
    assert with_[near] > 3 * without[near]
    assert with_[near] > 1.5 * with_["torque_variation_elsewhere_Nm_per_s"]


def test_cli_writes_metrics_and_figures(tmp_path) -> None:
    out = tmp_path / "observer"
    assert main(["simulate", "observer", "--out", str(out)]) == 0
    data = json.loads((out / "metrics.json").read_text())
    assert data["simulation"] == "observer"
    assert {row["case"] for row in data["tables"]["Tracking of a slow sinusoid"]} == {
        "without compensation",
        "with compensation",
    }
    assert (out / "metrics.md").read_text().startswith("# Friction observer")
    assert (out / "tracking.png").stat().st_size > 10_000


def test_cli_reports_a_bad_output_folder(tmp_path, capsys) -> None:
    not_a_folder = tmp_path / "file"
    not_a_folder.write_text("")
    assert main(["simulate", "observer", "--out", str(not_a_folder)]) == 2
    assert "not a folder" in capsys.readouterr().err
