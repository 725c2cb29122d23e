"""The finger as a MuJoCo model: the plant of the closed-loop report.

The plant is the model's own MJCF file when it has one (:attr:`Finger.mjcf`), compiled by the
model loader (:func:`~forcedist.models.mjcf.compiled`): its bodies' inertias, its joints'
damping, armature and ranges, its tendon geometry (fixed, spatial over sites and whatever else
MuJoCo routes). The tendon force of each of the model's tendons is applied through MuJoCo's own
tendon Jacobian as MuJoCo applies a pulling tendon, qfrc = -ten_J(q)^T f (a positive MuJoCo
tendon force lengthens the tendon; a tension shortens it), and the tendon stretches as its
MuJoCo length grows, so the plant's geometry is MuJoCo's and not forcedist's h(q).

The sign: forcedist's model of the file has h = ten_length, tau = P^T f and the stiffness (7.1)
K_q = P^T K_t P + sum_i f_i d2h_i/dq2, whose derivative term is the geometric stiffness of
*pulling* tendons in the file's joint coordinates (for tendons anchored below a joint and
pulling its link down, negative: it buckles). Pulling tendons give tau = -P^T f there, so
forcedist's joint torque and angle run opposite to the file's: the plant's ``q``, ``qd``,
torques and ``path`` are the loop's, q = posture - qpos and path = ten_length(start) -
ten_length, for which the loop's tau = P^T f, elongation = r theta - path (chapter 10) and
(7.1) hold together (tests/control/test_user_plant.py checks the geometric stiffness). With a
constant coupling the two senses are mirror images and the runs the same.

What the hand controller has no model of is switched off: gravity
(no gravity compensation), contacts and the file's own actuators (the tendon drives act in
their place). The MuJoCo timestep is the loop's plant step; the integrator is the file's.

Without a file the MJCF is generated from the constant coupling (:func:`finger_mjcf`): a
chain of bodies with one hinge joint each, and one *fixed* tendon per tendon of the model whose
coefficients are the rows of P, so MuJoCo's tendon length is h = P q and its moment arm
dh/dq = P (errata 1: P = dh/dq). The links' inertia is the joint armature and their viscous
friction the joint damping: the links are decoupled, as in the in-house plant, so the
cross-check compares integrators and not two different mechanisms. The bodies carry the phalanx
geometry (capsules, for viewing) with a negligible mass (1 mg); there is no gravity and no
contact.

At every MuJoCo step the spring force of chapters 8-10, f = f_t(r theta - h) with h read from
MuJoCo after its position stage, is applied; MuJoCo integrates the links, and the motors
(10.1) advance with the same step. The path is MuJoCo's ``ten_length`` at the start less its
present value (the loop starts at rest at q = 0, the model's posture).
"""

from __future__ import annotations

from typing import Any
from xml.sax.saxutils import quoteattr

import mujoco as mujoco_module
import numpy as np

from forcedist.control.finger import Finger
from forcedist.control.plant import FloatArray
from forcedist.errors import UsageError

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
    lines += ["  </tendon>", "</mujoco>", ""]
    return "\n".join(lines)


def joint_damping(finger: Finger) -> FloatArray:
    """The viscous damping (N m s/rad) of the model's joints in the MuJoCo plant: the file's own
    (``dof_damping``), or the finger's link damping in the generated file."""
    if finger.mjcf is None:
        return np.asarray(finger.link_damping, dtype=float)
    from forcedist.models.mjcf import compiled

    model = compiled(finger.mjcf)[0]
    joints = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in finger.joint_names]
    return np.array([model.dof_damping[model.jnt_dofadr[j]] for j in joints])


class MujocoFinger:
    """MuJoCo integrates the links (the file's integrator; Euler, joint damping implicit, for the
    generated finger) and computes the tendon path; the tendon drives (10.1) advance in step
    with it. ``q`` and ``qd`` are the model's joints, in the model's order, from
    :attr:`Finger.posture`, in the loop's sense (the module doc: opposite to the file's)."""

    def __init__(self, finger: Finger, q0: FloatArray, theta0: FloatArray, step: float) -> None:
        self.finger, self.step = finger, step
        if finger.mjcf is None:
            self.model = mujoco.MjModel.from_xml_string(finger_mjcf(finger, step))
        else:
            from forcedist.models.mjcf import compiled

            self.model = compiled(finger.mjcf)[0]
        model = self.model
        off = mujoco.mjtDisableBit
        model.opt.timestep = step
        model.opt.disableflags |= int(
            off.mjDSBL_GRAVITY | off.mjDSBL_CONTACT | off.mjDSBL_ACTUATION
        )
        joints = [self._id(mujoco.mjtObj.mjOBJ_JOINT, j, "joint") for j in finger.joint_names]
        free = sorted(set(range(model.njnt)) - set(joints))
        if free:
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, free[0])
            raise UsageError(
                f"joint {name!r} of the MJCF is not one of the model's joints: the plant would "
                "leave it free (list every joint of the file in the model)"
            )
        self.qpos = np.array([model.jnt_qposadr[j] for j in joints])
        self.dof = np.array([model.jnt_dofadr[j] for j in joints])
        self.tendon_ids = np.array(
            [self._id(mujoco.mjtObj.mjOBJ_TENDON, t, "tendon") for t in finger.tendon_names]
        )
        self.posture = np.asarray(finger.posture or np.zeros(len(joints)), dtype=float)
        self.data = mujoco.MjData(model)
        self.data.qpos[self.qpos] = self.posture - q0
        mujoco.mj_forward(model, self.data)
        self.length0 = self.data.ten_length[self.tendon_ids].copy()
        self._J = np.zeros((model.ntendon, model.nv))
        self._tendon_block = np.ix_(self.tendon_ids, self.dof)
        self._joint_block = np.ix_(self.dof, self.dof)
        self.theta, self.theta_dot = np.array(theta0, dtype=float), np.zeros(len(theta0))

    def _id(self, kind: Any, name: str, what: str) -> int:
        i = mujoco.mj_name2id(self.model, kind, name)
        if i < 0:
            raise UsageError(f"{what} {name!r} of the model is not in its MJCF file")
        return int(i)

    @property
    def q(self) -> FloatArray:
        return self.posture - self.data.qpos[self.qpos]

    @property
    def qd(self) -> FloatArray:
        return -self.data.qvel[self.dof]

    def path(self) -> FloatArray:
        return self.length0 - self.data.ten_length[self.tendon_ids]

    def path_rate(self) -> FloatArray:
        return -self.data.ten_velocity[self.tendon_ids]

    def tendon_jacobian(self) -> FloatArray:
        """MuJoCo's tendon Jacobian d ten_length / dq of the model's tendons and joints (m x n),
        at the present position stage."""
        m = self.model
        mujoco.mju_sparse2dense(
            self._J, self.data.ten_J, m.ten_J_rownnz, m.ten_J_rowadr, m.ten_J_colind
        )
        return self._J[self._tendon_block]

    def mass_matrix(self) -> FloatArray:
        M = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, self.data, M)
        return M[self._joint_block]

    def bias_torque(self) -> FloatArray:
        return (self.data.qfrc_damper - self.data.qfrc_bias)[self.dof]

    def advance(self, tau_m: FloatArray, tau_ext: FloatArray, duration: float) -> None:
        drive, model, data = self.finger.tendon, self.model, self.data
        for _ in range(round(duration / self.step)):
            mujoco.mj_step1(model, data)  # positions and velocities: tendon lengths, ten_J
            path = self.path()
            data.qfrc_applied[:] = 0.0
            pull = drive.force(self.theta, path)  # N, a tendon's tension shortens it
            data.qfrc_applied[self.dof] = -tau_ext - self.tendon_jacobian().T @ pull
            mujoco.mj_step2(model, data)  # accelerations, integration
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
    "joint_damping",
]
