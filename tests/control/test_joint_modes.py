"""The closed-loop report's joint modes of the plant: the frequencies and damping ratios of
M q_dd + D q_d + K_mech q = 0 (:func:`joint_modes`), with D the plant's own joint damping."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from forcedist.control.cascade import CascadeParams, finger_of
from forcedist.control.closed_loop import joint_modes
from forcedist.control.mujoco_finger import joint_damping

EXAMPLES = Path(__file__).parents[2] / "examples"


def test_decoupled_joints_have_their_own_frequency_and_damping_ratio() -> None:
    m, k, d = np.array([5e-4, 4e-4, 3e-4]), np.array([2.0, 4.0, 0.5]), np.array([0.05, 0.0, 0.02])
    hz, zeta = joint_modes(np.diag(m), np.diag(k), d)
    order = np.argsort(k / m)  # lowest mode first
    np.testing.assert_allclose(hz, np.sqrt(k / m)[order] / (2 * np.pi))
    np.testing.assert_allclose(zeta, (d / (2 * np.sqrt(k * m)))[order], atol=1e-15)


def test_a_coupled_inertia_gives_the_modes_of_the_pair() -> None:
    """Two joints, M = [[2, 1], [1, 1]], K = I: det(K - w^2 M) = 0 at w^2 = (3 -+ sqrt 5) / 2."""
    hz, _ = joint_modes(np.array([[2.0, 1.0], [1.0, 1.0]]), np.eye(2), np.zeros(2))
    w2 = np.array([(3 - np.sqrt(5)) / 2, (3 + np.sqrt(5)) / 2])
    np.testing.assert_allclose((2 * np.pi * hz) ** 2, w2)


@pytest.mark.parametrize(("name", "damping"), [("mjcf-finger", 0.05), ("mjcf-wrapped-finger", 0.0)])
def test_the_mujoco_plants_damping_is_the_files(name: str, damping: float) -> None:
    """mjcf-finger's joints carry damping 0.05; the wrapped finger's file gives none."""
    finger = finger_of(CascadeParams.for_model(str(EXAMPLES / name / "finger.toml")))
    np.testing.assert_array_equal(joint_damping(finger), np.full(3, damping))
