"""The closed loop around the force distribution, shared by the chapter 8 and cascade runs.

User K_eff,des -> (8.2) K_mech,des -> force distribution -> tendon force controllers (10.2)
-> tendons and finger links under an external torque, with the K_imp correction of (8.1).

The impedance law acts on the motor-side joint position q_m = P^+ (r theta - h_0), which ignores
the change of tendon elongation since the start: the tendon springs lie outside the impedance
loop, which is what makes the stiffnesses add in series as in (8.1).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from forcedist.control.plant import FloatArray
from forcedist.control.stiffness import (
    ImpedanceGuard,
    impedance_gain,
    mechanical_target,
    serial_interconnection,
)
from forcedist.control.tendon import ForceSensor, TendonController, TendonPlant

# (tau_des, K_mech_des, previous f_des or None) -> desired tendon forces
Distribution = Callable[[FloatArray, FloatArray, FloatArray | None], FloatArray]


@dataclass(frozen=True)
class Finger:
    """Links and tendon drives: tau = P^T f, every tendon with the same drive (10.1)."""

    coupling: tuple[tuple[float, ...], ...]  # P, m x n, metres
    link_inertia: tuple[float, ...]  # kg m^2 per joint (diagonal)
    link_damping: tuple[float, ...]  # N m s/rad per joint (joint viscous friction)
    tendon: TendonPlant = field(default_factory=TendonPlant)

    @property
    def P(self) -> FloatArray:
        return np.asarray(self.coupling, dtype=float)

    def joint_stiffness(self, f: FloatArray) -> FloatArray:
        """K_mech = P^T diag(k_t(f)) P of the tendon forces ``f`` (joint stiffness, N m/rad)."""
        return self.P.T @ (self.tendon.spring.stiffness(f)[:, None] * self.P)


@dataclass(frozen=True)
class Disturbance:
    """External joint torque amplitude_j sin(2 pi frequency t + phase_j), after ``start``."""

    amplitude: tuple[float, ...]  # N m per joint
    frequency: float = 0.5  # Hz
    phase: tuple[float, ...] | None = None  # rad per joint, zero when None
    start: float = 0.2  # s of rest first

    def __call__(self, t: float) -> FloatArray:
        phase = np.zeros(len(self.amplitude)) if self.phase is None else np.asarray(self.phase)
        if t < self.start:
            return np.zeros(len(self.amplitude))
        return np.asarray(self.amplitude) * np.sin(
            2 * np.pi * self.frequency * (t - self.start) + phase
        )


@dataclass(frozen=True)
class LoopSettings:
    """What every run of the loop shares; the target, disturbance and correction are per run."""

    eps: float = 1.5  # (8.2), errata 10
    guard: ImpedanceGuard = field(default_factory=ImpedanceGuard)
    duration: float = 4.0  # s
    control_period: float = 1.0e-3  # s, 1 kHz for every loop
    substeps: int = 10
    sensor: ForceSensor = field(default_factory=ForceSensor)
    controller: TendonController = field(default_factory=lambda: TendonController(scheduled=True))
    seed: int = 0


@dataclass
class LoopRun:
    """Trajectories at the control rate.

    Shapes: t (N,), joint quantities (N, n), tendon quantities (N, m), matrices (N, n, n).
    """

    t: FloatArray
    q: FloatArray
    tau_ext: FloatArray
    tau_des: FloatArray
    tau: FloatArray  # P^T f of the true forces
    f_des: FloatArray
    f: FloatArray
    K_imp: FloatArray
    K_mech_est: FloatArray  # from the desired forces: what the correction uses (Section 8.4)
    K_mech: FloatArray  # from the true forces
    K_eff_est: FloatArray  # (8.1) with K_mech_est
    K_eff: FloatArray  # (8.1) with K_mech
    projected: FloatArray  # 1 where the guard acted

    def stiffness_deviation(self, K_eff_des: FloatArray) -> FloatArray:
        """||K_eff(t) - K_eff,des||_F / ||K_eff,des||_F at every sample (true forces)."""
        return np.linalg.norm(self.K_eff - K_eff_des, axis=(1, 2)) / np.linalg.norm(K_eff_des)


def simulate_loop(
    finger: Finger,
    params: LoopSettings,
    distribute: Distribution,
    K_eff_des: ArrayLike,
    disturbance: Disturbance,
    correction: bool = True,
) -> LoopRun:
    """Fixed-step run of the whole loop: controllers at ``control_period`` (zero-order hold),
    links and motors at ``control_period / substeps`` (semi-implicit Euler). ``K_eff_des`` is
    the user's target (N m/rad); ``correction=False`` freezes K_imp at its initial value.

    The desired joint position is 0. K_imp is computed from the previous sample's desired forces,
    since the present ones depend on K_imp through tau_des.
    """
    P, drive = finger.P, finger.tendon
    P_pinv = np.linalg.pinv(P)
    M, D = np.asarray(finger.link_inertia), np.asarray(finger.link_damping)
    K_eff_des = np.atleast_2d(np.asarray(K_eff_des, dtype=float))
    K_mech_target = mechanical_target(K_eff_des, params.eps)
    n_joints, n_tendons = P.shape[1], P.shape[0]
    dt = params.control_period / params.substeps
    rng = np.random.default_rng(params.seed)

    q, qd = np.zeros(n_joints), np.zeros(n_joints)
    f_des = distribute(np.zeros(n_joints), K_mech_target, None)
    theta, v = drive.angle(f_des, P @ q), np.zeros(n_tendons)
    h0 = drive.pulley_radius * theta - P @ q
    gain = impedance_gain(K_eff_des, finger.joint_stiffness(f_des), params.guard)

    n = round(params.duration / params.control_period)
    t = np.arange(n) * params.control_period
    rec: dict[str, list] = {key: [] for key in LoopRun.__dataclass_fields__ if key != "t"}
    for k in range(n):
        f_true = drive.force(theta, P @ q)
        f_meas = params.sensor.measure(f_true, rng)
        K_mech_est = finger.joint_stiffness(f_des)
        if correction:
            gain = impedance_gain(K_eff_des, K_mech_est, params.guard)
        q_m = P_pinv @ (drive.pulley_radius * theta - h0)
        tau_des = gain.K_imp @ (-q_m)  # desired position: q = 0
        f_des = distribute(tau_des, K_mech_target, f_des)
        # fdot_des = 0 in (10.2): differencing the distribution's output kicks the motors when
        # its active set switches (tried: the tendon forces then dipped to 2 N)
        tau_m = params.controller.torque(drive, f_meas, v, f_des, np.zeros(n_tendons))
        tau_ext = disturbance(t[k])
        K_mech = finger.joint_stiffness(f_true)
        for key, value in (
            ("q", q),
            ("tau_ext", tau_ext),
            ("tau_des", tau_des),
            ("tau", P.T @ f_true),
            ("f_des", f_des),
            ("f", f_true),
            ("K_imp", gain.K_imp),
            ("K_mech_est", K_mech_est),
            ("K_mech", K_mech),
            ("K_eff_est", gain.K_eff),
            ("projected", float(gain.projected)),
            ("K_eff", serial_interconnection(K_imp=gain.K_imp, K_mech=K_mech)),
        ):
            rec[key].append(value)
        for _ in range(params.substeps):
            path = P @ q
            tau_links = P.T @ drive.force(theta, path) + tau_ext - D * qd
            qd = qd + dt * tau_links / M
            q = q + dt * qd
            theta, v = drive.step(theta, v, tau_m, dt, path)
    return LoopRun(t=t, **{key: np.array(values) for key, values in rec.items()})
