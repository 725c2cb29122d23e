"""The closed loop around the force distribution, shared by the chapter 8 and cascade runs.

User K_eff,des -> (8.2) K_mech,des -> force distribution -> tendon force controllers (10.2)
-> tendons and finger links under an external torque, with the K_imp correction of (8.1).

The impedance law acts on the motor-side joint position q_m = P^+ (r theta - h_0), which ignores
the change of tendon elongation since the start: the tendon springs lie outside the impedance
loop, which is what makes the stiffnesses add in series as in (8.1).

The tendon controllers get f_dot_des from the distribution's successive outputs,
(f_des[k] - f_des[k-1]) / T, and estimate the tendon force rate from the motor and the joint
encoders, k_t (r theta_dot - dh/dt) (see :meth:`TendonController.torque`). Measured on the soft
cascade run (issue 15): with f_dot_des = 0 and the motor-only rate estimate the delivered torque
missed tau_des by 13.7 mN m RMS (39 mN m max); the joint-side term alone brings that to 1.9 mN m,
both together to 0.5 mN m.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from forcedist.control.finger import Finger, make_plant
from forcedist.control.plant import FloatArray
from forcedist.control.stiffness import (
    ImpedanceGuard,
    impedance_gain,
    mechanical_target,
    serial_interconnection,
)
from forcedist.control.tendon import ForceSensor, TendonController

# (tau_des, K_mech_des, previous f_des or None) -> desired tendon forces
Distribution = Callable[[FloatArray, FloatArray, FloatArray | None], FloatArray]


@dataclass(frozen=True)
class Disturbance:
    """External joint torque amplitude_j sin(2 pi frequency_j (t - start) + phase_j) after
    ``start``; one frequency for every joint or one per joint (distinct frequencies excite the
    joints independently, which the stiffness fit of the closed-loop metrics needs)."""

    amplitude: tuple[float, ...]  # N m per joint
    frequency: float | tuple[float, ...] = 0.5  # Hz
    phase: tuple[float, ...] | None = None  # rad per joint, zero when None
    start: float = 0.2  # s of rest first

    def __call__(self, t: float) -> FloatArray:
        phase = np.zeros(len(self.amplitude)) if self.phase is None else np.asarray(self.phase)
        if t < self.start:
            return np.zeros(len(self.amplitude))
        return np.asarray(self.amplitude) * np.sin(
            2 * np.pi * np.asarray(self.frequency) * (t - self.start) + phase
        )


#: an external joint torque as a function of time (s) -> N m per joint
Load = Callable[[float], FloatArray]


@dataclass(frozen=True)
class LoopSettings:
    """What every run of the loop shares; the target, disturbance and correction are per run."""

    eps: float = 1.5  # (8.2), errata 10
    guard: ImpedanceGuard = field(default_factory=ImpedanceGuard)
    duration: float = 4.0  # s
    control_period: float = 1.0e-3  # s, 1 kHz for every loop
    substeps: int = 10  # plant steps per control period (MuJoCo's timestep is the same)
    sensor: ForceSensor = field(default_factory=ForceSensor)
    controller: TendonController = field(default_factory=lambda: TendonController(scheduled=True))
    plant: str = "in-house"  # forcedist.control.finger.PLANTS
    seed: int = 0


@dataclass
class LoopRun:
    """Trajectories at the control rate.

    Shapes: t (N,), joint quantities (N, n), tendon quantities (N, m), matrices (N, n, n).
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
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
    M: FloatArray  # the plant's joint-space inertia M(q), for the stiffness fit
    tau_bias: FloatArray  # the plant's Coriolis and viscous damping torques, for the fit

    def stiffness_deviation(self, K_eff_des: FloatArray) -> FloatArray:
        """||K_eff(t) - K_eff,des||_F / ||K_eff,des||_F at every sample (true forces)."""
        return np.linalg.norm(self.K_eff - K_eff_des, axis=(1, 2)) / np.linalg.norm(K_eff_des)


# over 60 lines by design: one pass per control tick in the order the hardware runs it (sense,
# control, distribute, actuate, record); split, its dozen per-tick quantities would travel as
# arguments
def simulate_loop(
    finger: Finger,
    params: LoopSettings,
    distribute: Distribution,
    K_eff_des: ArrayLike,
    disturbance: Load,
    correction: bool = True,
) -> LoopRun:
    """Fixed-step run of the whole loop: controllers at ``control_period`` (zero-order hold),
    links and motors at ``control_period / substeps`` in the plant ``params.plant``.
    ``K_eff_des`` is the user's target (N m/rad); ``disturbance`` the external joint torque;
    ``correction=False`` freezes K_imp at its initial value.

    The desired joint position is 0. K_imp is computed from the previous sample's desired forces,
    since the present ones depend on K_imp through tau_des.
    """
    P, drive = finger.P, finger.tendon
    P_pinv = np.linalg.pinv(P)
    K_eff_des = np.atleast_2d(np.asarray(K_eff_des, dtype=float))
    K_mech_target = mechanical_target(K_eff_des, params.eps)
    n_joints = P.shape[1]
    T = params.control_period
    rng = np.random.default_rng(params.seed)

    q0 = np.zeros(n_joints)
    f_des = distribute(np.zeros(n_joints), K_mech_target, None)
    plant = make_plant(params.plant, finger, q0, drive.angle(f_des, P @ q0), T / params.substeps)
    h0 = drive.pulley_radius * plant.theta - plant.path()
    gain = impedance_gain(K_eff_des, finger.joint_stiffness(f_des), params.guard)

    n = round(params.duration / T)
    t = np.arange(n) * T
    rec: dict[str, list] = {key: [] for key in LoopRun.__dataclass_fields__ if key != "t"}
    for k in range(n):
        theta, path = plant.theta, plant.path()
        f_true = drive.force(theta, path)
        f_meas = params.sensor.measure(f_true, rng)
        K_mech_est = finger.joint_stiffness(f_des)
        if correction:
            gain = impedance_gain(K_eff_des, K_mech_est, params.guard)
        q_m = P_pinv @ (drive.pulley_radius * theta - h0)
        tau_des = gain.K_imp @ (-q_m)  # desired position: q = 0
        f_prev = f_des
        f_des = distribute(tau_des, K_mech_target, f_des)
        tau_m = params.controller.torque(
            drive, f_meas, plant.theta_dot, f_des, (f_des - f_prev) / T, plant.path_rate()
        )
        tau_ext = disturbance(t[k])
        K_mech = finger.joint_stiffness(f_true)
        for key, value in (
            ("q", plant.q),
            ("qd", plant.qd),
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
            ("M", plant.mass_matrix()),
            ("tau_bias", plant.bias_torque()),
        ):
            rec[key].append(value)
        plant.advance(tau_m, tau_ext, T)
    return LoopRun(t=t, **{key: np.array(values) for key, values in rec.items()})


__all__ = [
    "Distribution",
    "Disturbance",
    "Load",
    "LoopRun",
    "LoopSettings",
    "simulate_loop",
]
