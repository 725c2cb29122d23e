"""The finger as a MuJoCo model: the plant of the closed-loop report.

The MJCF is a chain of bodies with one hinge joint each, and one MuJoCo tendon per tendon of the
model. With a constant coupling the tendons are *fixed* tendons whose coefficients are the rows
of P, so MuJoCo's tendon length is h = P q and its moment arm dh/dq = P (errata 1: P = dh/dq).
Each tendon carries a ``motor`` actuator (gear 1): at every MuJoCo step the spring force of
chapters 8-10, f = f_t(r theta - h) with h read from MuJoCo after its position stage, is written
to the actuator (MJCF's own tendon springs are linear), MuJoCo applies tau = P^T f with the
external torque and integrates the links, and the motors (10.1) advance with the same step.

The links' inertia is the joint armature and their viscous friction the joint damping: the
finger's links are decoupled, as in the in-house plant, so the cross-check compares integrators
and not two different mechanisms. The bodies carry the phalanx geometry (capsules, for viewing)
with a negligible mass (1 mg); there is no gravity and no contact.
"""

from __future__ import annotations

from typing import Any
from xml.sax.saxutils import quoteattr

import mujoco as mujoco_module
import numpy as np

from forcedist.control.finger import Finger
from forcedist.control.plant import FloatArray

#: MuJoCo's compiled bindings, which pyright cannot see into (their names come from a star
#: import of extension modules): typed as what they are, a module
mujoco: Any = mujoco_module

#: phalanx lengths (m) drawn for each joint after the first (index finger: proximal, middle,
#: distal); geometry for viewing only, it has no mass
PHALANX_LENGTHS = (0.045, 0.025, 0.02)
BODY_MASS = 1.0e-6  # kg: MuJoCo needs a mass on moving bodies; 1 mg is negligible here
BODY_INERTIA = "1e-12 1e-12 1e-12"  # kg m^2, against link inertias of 1e-4


def _axis(j: int) -> str:
    """The first joint (abduction) turns about z, the others (flexion) about y."""
    return "0 0 1" if j == 0 else "0 1 0"


def finger_mjcf(finger: Finger, timestep: float, name: str = "finger") -> str:
    """The MJCF text of ``finger`` (constant coupling) for MuJoCo steps of ``timestep`` s."""
    P = finger.P
    m, n = P.shape
    joints, tendons = finger.joint_names, finger.tendon_names
    lines = [
        f"<mujoco model={quoteattr(name)}>",
        f'  <option timestep="{float(timestep)!r}" gravity="0 0 0" integrator="Euler"/>',
        "  <worldbody>",
    ]
    indent = "    "
    for j in range(n):
        length = PHALANX_LENGTHS[j - 1] if 0 < j <= len(PHALANX_LENGTHS) else 0.0
        offset = PHALANX_LENGTHS[j - 2] if j >= 2 and j - 2 < len(PHALANX_LENGTHS) else 0.0
        lines += [
            f'{indent}<body name={quoteattr(f"link_{joints[j]}")} pos="{offset!r} 0 0">',
            f'{indent}  <inertial pos="0 0 0" mass="{BODY_MASS!r}" diaginertia="{BODY_INERTIA}"/>',
            f'{indent}  <joint name={quoteattr(joints[j])} type="hinge" axis="{_axis(j)}"'
            f' armature="{float(finger.link_inertia[j])!r}"'
            f' damping="{float(finger.link_damping[j])!r}"/>',
        ]
        if length > 0:
            lines.append(
                f'{indent}  <geom type="capsule" fromto="0 0 0 {length!r} 0 0" size="0.007"'
                ' contype="0" conaffinity="0"/>'
            )
        indent += "  "
    for _ in range(n):
        indent = indent[:-2]
        lines.append(f"{indent}</body>")
    lines += ["  </worldbody>", "  <tendon>"]
    for i in range(m):
        lines.append(f"    <fixed name={quoteattr(tendons[i])}>")
        lines += [
            f'      <joint joint={quoteattr(joints[j])} coef="{float(P[i, j])!r}"/>'
            for j in range(n)
            if P[i, j] != 0.0
        ]
        lines.append("    </fixed>")
    lines += ["  </tendon>", "  <actuator>"]
    lines += [
        f'    <motor name={quoteattr(f"pull_{t}")} tendon={quoteattr(t)} gear="1"/>'
        for t in tendons
    ]
    lines += ["  </actuator>", "</mujoco>", ""]
    return "\n".join(lines)


class MujocoFinger:
    """MuJoCo integrates the links (Euler, joint damping implicit, as MuJoCo does) and computes
    the tendon path; the tendon drives (10.1) advance in step with it."""

    def __init__(self, finger: Finger, q0: FloatArray, theta0: FloatArray, step: float) -> None:
        self.finger, self.step = finger, step
        self.xml = finger_mjcf(finger, step)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        self.data.qpos[:] = q0
        mujoco.mj_forward(self.model, self.data)
        self.theta, self.theta_dot = np.array(theta0, dtype=float), np.zeros(len(theta0))

    @property
    def q(self) -> FloatArray:
        return self.data.qpos.copy()

    @property
    def qd(self) -> FloatArray:
        return self.data.qvel.copy()

    def path(self) -> FloatArray:
        return self.data.ten_length.copy()

    def path_rate(self) -> FloatArray:
        return self.data.ten_velocity.copy()

    def advance(self, tau_m: FloatArray, tau_ext: FloatArray, duration: float) -> None:
        drive, model, data = self.finger.tendon, self.model, self.data
        data.qfrc_applied[:] = tau_ext
        for _ in range(round(duration / self.step)):
            mujoco.mj_step1(model, data)  # positions and velocities: the tendon lengths
            path = data.ten_length.copy()
            data.ctrl[:] = drive.force(self.theta, path)
            mujoco.mj_step2(model, data)  # actuation, accelerations, integration
            self.theta, self.theta_dot = drive.step(
                self.theta, self.theta_dot, tau_m, self.step, path
            )
        mujoco.mj_fwdPosition(model, data)  # tendon lengths and velocities at the new state
        mujoco.mj_fwdVelocity(model, data)


__all__ = [
    "BODY_INERTIA",
    "BODY_MASS",
    "PHALANX_LENGTHS",
    "MujocoFinger",
    "finger_mjcf",
]
