"""The finger under the cascade: links and tendon drives, and the plants that integrate them.

A plant advances the links (joint inertia and viscous friction, tau = P^T f + tau_ext) and the
eight tendon drives (10.1) by one control period under a zero-order-hold motor torque. The
tendon spring and the motor (its inertia, friction and saturation) are the models of chapters
8-10 (:class:`~forcedist.control.tendon.TendonPlant`) in every plant; what differs is who
integrates the links and computes the tendon path h(q):

- ``in-house`` (:class:`InHouseFinger`): semi-implicit Euler in NumPy, h = P q. Fast; the tests
  use it.
- ``mujoco`` (:class:`~forcedist.control.mujoco_finger.MujocoFinger`): MuJoCo integrates the
  links and computes the tendon path: of the model's own MJCF file when it has one (its
  inertias, damping, armature, joint ranges and tendon geometry), else of an MJCF generated from
  the coupling; the spring force is applied through MuJoCo's tendon Jacobian at every MuJoCo
  step. The default of the committed closed-loop report.

Every plant reports the joint-space mass matrix and the links' own velocity torques, so that
the stiffness measured from a run (:func:`~forcedist.control.loop_metrics.measured_stiffness`)
removes the full inertia, not only its diagonal.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from forcedist.control.plant import FloatArray
from forcedist.control.tendon import TendonPlant


@dataclass(frozen=True)
class Finger:
    """Links and tendon drives: tau = P^T f, every tendon with the same drive (10.1)."""

    coupling: tuple[tuple[float, ...], ...]  # P, m x n, metres
    link_inertia: tuple[float, ...]  # kg m^2 per joint (diagonal)
    link_damping: tuple[float, ...]  # N m s/rad per joint (joint viscous friction)
    tendon: TendonPlant = field(default_factory=TendonPlant)
    joints: tuple[str, ...] = ()  # names (MJCF); j1..jn when empty
    tendons: tuple[str, ...] = ()  # names (MJCF); t1..tm when empty
    #: the model's own MJCF file: the MuJoCo plant is this file (``link_inertia`` and
    #: ``link_damping`` then serve the in-house plant only), at joint positions posture + q
    mjcf: Path | None = None
    posture: tuple[float, ...] = ()  # rad per joint, the loop's q = 0; zeros when empty
    #: the derivative term of (7.1) per unit force of each tendon at the posture (m x n x n,
    #: N m/rad per N); empty for a constant coupling, where it is zero
    geometric: tuple[tuple[tuple[float, ...], ...], ...] = ()

    @property
    def P(self) -> FloatArray:
        return np.asarray(self.coupling, dtype=float)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.joints or tuple(f"j{j + 1}" for j in range(self.P.shape[1]))

    @property
    def tendon_names(self) -> tuple[str, ...]:
        return self.tendons or tuple(f"t{i + 1}" for i in range(self.P.shape[0]))

    def elastic_stiffness(self, f: FloatArray) -> FloatArray:
        """P^T diag(k_t(f)) P: the tendons' springs seen at the joints (N m/rad)."""
        return self.P.T @ (self.tendon.spring.stiffness(f)[:, None] * self.P)

    def joint_stiffness(self, f: FloatArray) -> FloatArray:
        """K_mech of the tendon forces ``f`` (joint stiffness, N m/rad): K_q of (7.1) at the
        posture, the elastic part and, for a q-dependent coupling, the derivative term, which is
        linear in f (:attr:`geometric`)."""
        K = self.elastic_stiffness(f)
        if self.geometric:
            K = K + np.einsum("i,ijk->jk", np.asarray(f, dtype=float), np.asarray(self.geometric))
        return K


class FingerPlant(Protocol):
    """What the loop reads from and sends to the simulated finger."""

    # read by the loop, set only by ``advance`` (read-only here: a plant may compute them)
    @property
    def q(self) -> FloatArray: ...  # joint positions (rad)
    @property
    def qd(self) -> FloatArray: ...  # joint velocities (rad/s)
    @property
    def theta(self) -> FloatArray: ...  # motor angles (rad)
    @property
    def theta_dot(self) -> FloatArray: ...  # motor velocities (rad/s)

    def path(self) -> FloatArray:
        """Tendon path h(q) taken up by the joints (m); the elongation is r theta - h."""
        ...

    def mass_matrix(self) -> FloatArray:
        """The joint-space inertia M(q) (n x n, kg m^2)."""
        ...

    def bias_torque(self) -> FloatArray:
        """The links' own velocity torques (N m): Coriolis and centrifugal plus viscous joint
        damping, so that M qdd + bias = tau_ext + tendon, spring and limit torques."""
        ...

    def path_rate(self) -> FloatArray:
        """dh/dt = P(q) qd (m/s)."""
        ...

    def advance(self, tau_m: FloatArray, tau_ext: FloatArray, duration: float) -> None:
        """Integrate over ``duration`` with the motor torques ``tau_m`` and the external joint
        torque ``tau_ext`` held."""
        ...


class InHouseFinger:
    """Semi-implicit Euler on the links and the drives, ``step`` seconds per step, h = P q."""

    def __init__(self, finger: Finger, q0: FloatArray, theta0: FloatArray, step: float) -> None:
        self.finger, self.step = finger, step
        self.q, self.qd = np.array(q0, dtype=float), np.zeros(len(q0))
        self.theta, self.theta_dot = np.array(theta0, dtype=float), np.zeros(len(theta0))

    def path(self) -> FloatArray:
        return self.finger.P @ self.q

    def path_rate(self) -> FloatArray:
        return self.finger.P @ self.qd

    def mass_matrix(self) -> FloatArray:
        return np.diag(self.finger.link_inertia)

    def bias_torque(self) -> FloatArray:
        return np.asarray(self.finger.link_damping) * self.qd

    def advance(self, tau_m: FloatArray, tau_ext: FloatArray, duration: float) -> None:
        P, drive, dt = self.finger.P, self.finger.tendon, self.step
        M, D = np.asarray(self.finger.link_inertia), np.asarray(self.finger.link_damping)
        for _ in range(round(duration / dt)):
            path = P @ self.q
            tau_links = P.T @ drive.force(self.theta, path) + tau_ext - D * self.qd
            self.qd = self.qd + dt * tau_links / M
            self.q = self.q + dt * self.qd
            self.theta, self.theta_dot = drive.step(self.theta, self.theta_dot, tau_m, dt, path)


PLANTS = ("in-house", "mujoco")


def make_plant(
    kind: str, finger: Finger, q0: FloatArray, theta0: FloatArray, step: float
) -> FingerPlant:
    """The plant ``kind`` (one of :data:`PLANTS`) at rest at (q0, theta0), integrating with
    steps of ``step`` seconds."""
    if kind == "in-house":
        return InHouseFinger(finger, q0, theta0, step)
    if kind == "mujoco":
        from forcedist.control.mujoco_finger import MujocoFinger  # mujoco loads only here

        return MujocoFinger(finger, q0, theta0, step)
    raise ValueError(f"plant {kind!r}: expected one of {', '.join(PLANTS)}")


__all__ = [
    "PLANTS",
    "Finger",
    "FingerPlant",
    "InHouseFinger",
    "make_plant",
]
