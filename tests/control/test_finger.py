"""The finger's plants: the MJCF's tendon geometry is the model's coupling, and the MuJoCo plant
integrates the same dynamics as the in-house one."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from forcedist.control.cascade import CascadeParams, finger_of
from forcedist.control.finger import InHouseFinger, make_plant
from forcedist.control.mujoco_finger import MujocoFinger, finger_mjcf


@pytest.fixture(scope="module")
def finger():
    return finger_of(CascadeParams())


def test_mjcf_tendons_are_the_coupling(finger) -> None:
    """MuJoCo's tendon lengths and moment arms are P q and P (errata 1: P = dh/dq)."""
    model = mujoco.MjModel.from_xml_string(finger_mjcf(finger, 1e-4))
    data = mujoco.MjData(model)
    assert [model.joint(j).name for j in range(model.njnt)] == ["abd", "mcp", "pip", "dip"]
    assert model.tendon(0).name == "t1" and model.ntendon == 8
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(-1.0, 1.0, model.nq)
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        np.testing.assert_allclose(data.ten_length, finger.P @ q, atol=1e-14)
        np.testing.assert_allclose(_moment(model, data), finger.P, atol=1e-9)
    # the links' inertia is the armature: the joint-space inertia is diagonal
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    np.testing.assert_allclose(M, np.diag(finger.link_inertia), rtol=1e-4, atol=1e-8)


def _moment(model, data) -> np.ndarray:
    """d ten_length / d q by finite differences of MuJoCo's own tendon lengths."""
    q0, eps = data.qpos.copy(), 1e-6
    J = np.zeros((model.ntendon, model.nv))
    for j in range(model.nv):
        for sign in (1.0, -1.0):
            data.qpos[:] = q0
            data.qpos[j] += sign * eps
            mujoco.mj_fwdPosition(model, data)
            J[:, j] += sign * data.ten_length / (2 * eps)
    data.qpos[:] = q0
    mujoco.mj_fwdPosition(model, data)
    return J


def test_names_with_markup_are_quoted(finger) -> None:
    from dataclasses import replace

    odd = replace(finger, joints=('a"b', "c<d", "e&f", "g'h"))
    model = mujoco.MjModel.from_xml_string(finger_mjcf(odd, 1e-4))
    assert model.joint(0).name == 'a"b' and model.joint(2).name == "e&f"


def test_mujoco_and_in_house_plants_agree(finger) -> None:
    """Open loop: the same motor torques for 0.2 s from the same rest state. MuJoCo treats the
    joint damping implicitly, the in-house Euler explicitly: the tolerance is that difference."""
    f0 = np.full(8, 10.0)
    theta0 = finger.tendon.angle(f0, np.zeros(8))
    plants = [
        make_plant(kind, finger, np.zeros(4), theta0, 1e-4) for kind in ("in-house", "mujoco")
    ]
    assert isinstance(plants[0], InHouseFinger) and isinstance(plants[1], MujocoFinger)
    hold = finger.tendon.pulley_radius * f0
    extra = 0.004 * np.array([1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.5, 0.0])  # N m: flex
    for k in range(200):
        tau_m = hold + extra
        tau_ext = 0.03 * np.sin(2 * np.pi * 5.0 * k * 1e-3 + np.arange(4))
        for plant in plants:
            plant.advance(tau_m, tau_ext, 1e-3)
    a, b = plants
    assert np.abs(a.q).max() > 1e-3  # the finger moved
    # h D / M = 1e-4 * 0.05 / 5e-4 = 1 % per step separates the two damping schemes
    np.testing.assert_allclose(b.q, a.q, atol=1e-2 * np.abs(a.q).max())
    np.testing.assert_allclose(b.path(), finger.P @ b.q, atol=1e-12)
    np.testing.assert_allclose(b.path_rate(), finger.P @ b.qd, atol=1e-12)
    f_a = finger.tendon.force(a.theta, a.path())
    f_b = finger.tendon.force(b.theta, b.path())
    np.testing.assert_allclose(f_b, f_a, atol=0.02)


def test_unknown_plant_is_refused(finger) -> None:
    with pytest.raises(ValueError, match="plant 'bullet'"):
        make_plant("bullet", finger, np.zeros(4), np.zeros(8), 1e-4)
