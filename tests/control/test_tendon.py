"""Chapter 10: the corrected gain formulas, the plant pieces, and the step tests of Figures
10.1-10.3 (fixed gains tuned at 30 N vs scheduled gains)."""

from __future__ import annotations

import numpy as np
import pytest

from forcedist.control.plant import Friction, TendonSpring
from forcedist.control.tendon import ForceSensor, TendonController, TendonPlant, pd_gains
from forcedist.control.tendon_study import StepTestParams, step_metrics, tendon_study

OVERSHOOT_BOUND_PCT = 1.0  # the scheduled controller's bound at every step


@pytest.mark.parametrize("f", [5.0, 30.0, 120.0])
def test_gains_place_the_linearised_poles(f: float) -> None:
    """errata 13: with K_p = w^2 B / alpha and K_d = 2 xi w B / alpha, (10.9) becomes
    s^2 + 2 xi w s + w^2."""
    plant, omega, xi = TendonPlant(), 300.0, 0.8
    alpha = plant.alpha(f)
    kp, kd = pd_gains(alpha, plant.inertia, omega, xi)
    poles = np.roots([1.0, kd * alpha / plant.inertia, kp * alpha / plant.inertia])
    assert np.abs(poles) == pytest.approx([omega, omega])
    assert -poles.real / np.abs(poles) == pytest.approx([xi, xi])


def test_alpha_is_the_tendon_stiffness_times_r() -> None:
    plant, h = TendonPlant(), 0.004
    theta = h / plant.pulley_radius
    numeric = (plant.force(theta + 1e-7) - plant.force(theta - 1e-7)) / 2e-7
    assert plant.alpha(plant.force(theta)) == pytest.approx(numeric, rel=1e-6)


def test_spring_inverse_and_slack() -> None:
    spring = TendonSpring()
    f = np.array([0.0, 5.0, 30.0, 120.0])
    np.testing.assert_allclose(spring.force(spring.elongation(f)), f, atol=1e-9)
    assert spring.force(-0.001) == 0.0


def test_friction_sticks_below_breakaway_and_slides_above() -> None:
    fr = Friction(coulomb=0.01, static=0.015, viscous=1e-4, stribeck_velocity=0.05)
    v, tau_f = fr.step(0.0, 0.014, 1e-4, 1e-4)
    assert v == 0.0 and tau_f == pytest.approx(-0.014)
    v, tau_f = fr.step(0.0, 0.02, 1e-4, 1e-4)
    assert v > 0.0 and tau_f == pytest.approx(-0.015 - 1e-4 * v)  # dry limit + viscous


def test_sensor_quantises() -> None:
    sensor = ForceSensor()
    out = sensor.measure(np.full(100, 30.0), np.random.default_rng(0))
    np.testing.assert_allclose(out / sensor.quantum, np.round(out / sensor.quantum), atol=1e-9)
    assert 0.02 < np.std(out) < 0.1


def test_controller_holds_the_equilibrium() -> None:
    """At rest at f_des, (10.2) gives exactly the torque that cancels the tendon (errata 16)."""
    plant = TendonPlant()
    ctrl = TendonController(scheduled=True)
    f = np.array([20.0])
    tau = ctrl.torque(plant, f, np.zeros(1), f, np.zeros(1))
    assert tau[0] == pytest.approx(plant.pulley_radius * 20.0)


def test_step_metrics_on_a_known_response() -> None:
    t = np.linspace(0, 1, 1001)
    f = np.where(t < 0.1, 10.0, 20.0 - 10.0 * np.exp(-(t - 0.1) / 0.05) * np.cos(40 * (t - 0.1)))
    m = step_metrics(t, f, 0.1, 10.0, 20.0, 0.02)
    assert 0 < m["overshoot_pct"] < 100
    assert m["settling_time_ms"] == pytest.approx(1e3 * 0.05 * np.log(50), rel=0.15)
    assert abs(m["steady_state_error_N"]) < 1e-6


@pytest.fixture(scope="module")
def study():
    return tendon_study(StepTestParams())


def _steps(study, name):
    return {
        s: {k: study.metric(name, s, k) for k in study.rows[0] if k.endswith(("pct", "ms", "N"))}
        for s in study.steps
    }


def test_scheduled_overshoot_is_bounded_at_every_step(study) -> None:
    for step, m in _steps(study, "scheduled").items():
        assert m["overshoot_pct"] < OVERSHOOT_BOUND_PCT, step


def test_fixed_gains_are_underdamped_at_low_force_and_scheduled_ones_are_not(study) -> None:
    """errata 15: lower stiffness than tuned for gives less damping (overshoot) ..."""
    fixed, sched = _steps(study, "fixed"), _steps(study, "scheduled")
    assert fixed[5.0, 10.0]["overshoot_pct"] > 2.0
    for step in study.steps:
        if fixed[step]["overshoot_pct"] > OVERSHOOT_BOUND_PCT:
            assert sched[step]["overshoot_pct"] < OVERSHOOT_BOUND_PCT


def test_fixed_gains_are_slow_at_high_force_and_scheduled_ones_are_not(study) -> None:
    """... and higher stiffness an overdamped, slower response (errata 15)."""
    fixed, sched = _steps(study, "fixed"), _steps(study, "scheduled")
    design = 5.83e3 / study.params.controller.omega  # 2% settling of a critically damped pair
    slow = [s for s in study.steps if fixed[s]["settling_time_ms"] > 1.15 * design]
    assert (110.0, 115.0) in slow
    for step in slow:
        assert sched[step]["settling_time_ms"] < fixed[step]["settling_time_ms"]
    settle = [m["settling_time_ms"] for m in sched.values()]
    assert max(settle) < 1.25 * design and min(settle) > 0.9 * design


def test_scheduled_gains_saturate_at_the_lowest_force_only(study) -> None:
    """Figure 10.3: the large gains at low stiffness reach the torque limit."""
    assert study.metric("scheduled", (5.0, 10.0), "saturated_ms") > 0
    for f0 in (20.0, 30.0, 40.0, 50.0):
        assert study.metric("scheduled", (f0, f0 + 5.0), "saturated_ms") == 0


def test_feedforward_removes_the_steady_state_error(study) -> None:
    """(10.3) vs (10.4): without the torque feedback the error is about r f / K_p."""
    step = study.params.feedforward_step
    without = study.metric("scheduled, no feedforward", step, "steady_state_error_N")
    with_ff = study.metric("scheduled", step, "steady_state_error_N")
    plant = study.params.plant
    kp, _ = pd_gains(plant.alpha(step[1]), plant.inertia, study.params.controller.omega, 1.0)
    assert without == pytest.approx(plant.pulley_radius * step[1] / kp, rel=0.25)
    assert abs(with_ff) < 0.1 * without
