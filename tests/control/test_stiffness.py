"""Chapter 8: (8.1) round trips, the selection rule (8.2), the K_imp guard, and the one-joint
simulation of Figure 8.3a (K_eff stays within a band while K_mech varies)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from forcedist.control.plant import TendonSpring
from forcedist.control.stiffness import (
    AntagonisticPair,
    ImpedanceGuard,
    impedance_gain,
    mechanical_target,
    serial_interconnection,
)
from forcedist.control.stiffness_study import StiffnessStudyParams, stiffness_study


def random_spd(rng: np.random.Generator, n: int, lo: float, hi: float) -> np.ndarray:
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return (Q * rng.uniform(lo, hi, n)) @ Q.T


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("n", [1, 4])
def test_serial_interconnection_round_trips(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    K_imp, K_mech = random_spd(rng, n, 0.5, 5.0), random_spd(rng, n, 0.5, 5.0)
    K_eff = serial_interconnection(K_imp=K_imp, K_mech=K_mech)
    # the series stiffness is softer than either part
    assert np.all(np.linalg.eigvalsh(K_imp - K_eff) > 0)
    assert np.all(np.linalg.eigvalsh(K_mech - K_eff) > 0)
    np.testing.assert_allclose(serial_interconnection(K_eff=K_eff, K_mech=K_mech), K_imp, atol=1e-9)
    np.testing.assert_allclose(serial_interconnection(K_eff=K_eff, K_imp=K_imp), K_mech, atol=1e-9)


def test_serial_interconnection_scalar_case() -> None:
    # 1/K_eff = 1/3 + 1/1.5 = 1
    assert serial_interconnection(K_imp=3.0, K_mech=1.5)[0, 0] == pytest.approx(1.0)


def test_serial_interconnection_needs_exactly_two() -> None:
    with pytest.raises(ValueError, match="exactly two"):
        serial_interconnection(K_eff=np.eye(2))
    with pytest.raises(ValueError, match="exactly two"):
        serial_interconnection(K_eff=np.eye(2), K_imp=np.eye(2), K_mech=np.eye(2))


def test_selection_rule_scales_and_rejects_eps_at_most_one() -> None:
    np.testing.assert_allclose(mechanical_target(np.diag([1.0, 0.7]), 1.5), np.diag([1.5, 1.05]))
    for eps in (1.0, 0.5):
        with pytest.raises(ValueError, match="eps"):
            mechanical_target(np.eye(2), eps)


def test_impedance_gain_is_exact_when_the_tendons_are_stiffer() -> None:
    gain = impedance_gain(np.diag([1.0, 0.7]), np.diag([1.5, 1.05]), ImpedanceGuard())
    assert not gain.projected
    np.testing.assert_allclose(gain.K_imp, np.diag([3.0, 2.1]))
    assert gain.error < 1e-12


@pytest.mark.parametrize("seed", range(20))
def test_guard_keeps_every_eigenvalue_within_its_bounds(seed: int) -> None:
    """K_mech - K_eff,des indefinite, or K_mech -> K_eff,des (the singular case of 8.3)."""
    rng = np.random.default_rng(seed)
    guard = ImpedanceGuard(k_min=0.05, k_max=20.0)
    K_eff_des = random_spd(rng, 4, 0.2, 2.0)
    singular = seed % 2 == 1  # K_mech -> K_eff,des: the exact K_imp is ~1e9 K_eff
    # otherwise a K_mech that is generally not stiffer than K_eff,des in every direction
    K_mech = K_eff_des * (1.0 + 1e-9) if singular else random_spd(rng, 4, 0.1, 3.0)
    gain = impedance_gain(K_eff_des, K_mech, guard)
    eig = np.linalg.eigvalsh(gain.K_imp)
    assert eig.min() >= guard.k_min * (1 - 1e-9)
    assert eig.max() <= guard.k_max * (1 + 1e-9)
    np.testing.assert_allclose(gain.K_eff, serial_interconnection(K_imp=gain.K_imp, K_mech=K_mech))
    expected = np.linalg.norm(gain.K_eff - K_eff_des) / np.linalg.norm(K_eff_des)
    assert gain.error == pytest.approx(expected)
    if singular:
        assert gain.projected


def test_guard_makes_the_controller_as_stiff_as_allowed_where_the_tendons_are_too_soft() -> None:
    guard = ImpedanceGuard(k_min=0.1, k_max=50.0)
    gain = impedance_gain([[1.0]], [[0.9]], guard)  # exact K_imp would be -9
    assert gain.projected
    assert gain.K_imp[0, 0] == pytest.approx(50.0)
    assert gain.K_eff[0, 0] == pytest.approx(1 / (1 / 50 + 1 / 0.9))
    assert gain.error == pytest.approx(1.0 - gain.K_eff[0, 0])


def test_guard_rejects_bad_bounds() -> None:
    with pytest.raises(ValueError):
        ImpedanceGuard(k_min=0.0)
    with pytest.raises(ValueError):
        ImpedanceGuard(k_min=2.0, k_max=1.0)


@pytest.mark.parametrize("tau", [-0.5, -0.1, 0.0, 0.2, 0.5])
@pytest.mark.parametrize("target", [0.3, 1.5, 3.0])
def test_antagonistic_pair(tau: float, target: float) -> None:
    rho, spring = 0.006, TendonSpring()
    pair = AntagonisticPair(rho, spring)
    f = pair(np.array([tau]), np.array([[target]]))
    assert rho * (f[0] - f[1]) == pytest.approx(tau, abs=1e-12)
    assert np.all(f >= pair.f_min - 1e-9) and np.all(f <= pair.f_max + 1e-9)
    stiffness = rho**2 * spring.stiffness(f).sum()
    at_floor, at_ceiling = np.isclose(f.min(), pair.f_min), np.isclose(f.max(), pair.f_max)
    # the target is met unless a force limit binds: at f_min K stays above it, at f_max below
    exact = abs(stiffness - target) <= 1e-6 * target
    assert exact or (at_floor and stiffness > target) or (at_ceiling and stiffness < target)


@pytest.fixture(scope="module")
def study():
    params = StiffnessStudyParams()
    return stiffness_study(replace(params, loop=replace(params.loop, duration=2.0)))


def test_corrected_K_eff_stays_within_two_percent_while_K_mech_varies(study) -> None:
    for row in study.rows:
        if row["correction"] == "on":
            assert row["max_dev_pct"] < 2.0
            assert row["K_mech_max"] > 1.05 * row["K_mech_min"]  # the disturbance moved K_mech


def test_without_correction_K_eff_leaves_the_band(study) -> None:
    off = {row["K_eff_des"]: row for row in study.rows if row["correction"] == "off"}
    on = {row["K_eff_des"]: row for row in study.rows if row["correction"] == "on"}
    assert off[0.7]["max_dev_pct"] > 10.0
    for target in on:
        assert off[target]["max_dev_pct"] > 5 * on[target]["max_dev_pct"]


def test_deflection_confirms_the_series_model(study) -> None:
    """tau_ext / q at the disturbance peaks is within 8% of K_eff,des (corrected runs)."""
    for row in study.rows:
        if row["correction"] == "on":
            assert row["secant_at_peaks"] == pytest.approx(row["K_eff_des"], rel=0.08)


def test_true_forces_stay_within_the_limits(study) -> None:
    """The disturbance drives a tendon to the planning floor f_min + margin; the tracking error
    must not take the true force below f_min."""
    p = study.params
    for row in study.rows:
        assert p.f_min <= row["f_min_seen_N"] < p.f_min + 2 * p.force_margin


def test_guard_table_flags_every_infeasible_target(study) -> None:
    guard = study.params.loop.guard
    for row in study.guard_rows:
        assert row["projected"] == (row["min eig(K_mech - K_eff_des)"] <= 0)
        assert guard.k_min <= row["min eig(K_imp)"] and row["max eig(K_imp)"] <= guard.k_max + 1e-9


@pytest.mark.parametrize("seed", range(10))
def test_loop_gain_bound(seed: int) -> None:
    """K_imp <= g K_mech whenever the bound binds, with k_min and k_max still holding."""
    rng = np.random.default_rng(seed)
    g = 2.0
    guard = ImpedanceGuard(k_min=0.01, k_max=100.0, loop_gain_max=g)
    K_mech = random_spd(rng, 4, 0.5, 5.0)
    K_eff_des = random_spd(rng, 4, 0.2, 1.0) @ np.diag(rng.uniform(0.3, 1.0, 4))
    K_eff_des = 0.5 * (K_eff_des + K_eff_des.T) + 0.5 * np.eye(4)
    gain = impedance_gain(K_eff_des, K_mech, guard)
    ratio = np.linalg.eigvals(np.linalg.solve(K_mech, gain.K_imp)).real
    assert ratio.max() <= g * (1 + 1e-9)
    eig = np.linalg.eigvalsh(gain.K_imp)
    assert eig.min() >= guard.k_min * (1 - 1e-9) and eig.max() <= guard.k_max * (1 + 1e-9)
    free = impedance_gain(K_eff_des, K_mech, ImpedanceGuard(k_min=0.01, k_max=100.0))
    free_ratio = np.linalg.eigvals(np.linalg.solve(K_mech, free.K_imp)).real.max()
    assert gain.projected == (free.projected or free_ratio > g * (1 + 1e-12))
    if free_ratio <= g:  # the bound does not bind: the gain is the unbounded one
        np.testing.assert_allclose(gain.K_imp, free.K_imp, rtol=1e-9, atol=1e-12)


def test_loop_gain_bound_must_be_positive() -> None:
    with pytest.raises(ValueError, match="loop_gain_max"):
        ImpedanceGuard(loop_gain_max=0.0)
