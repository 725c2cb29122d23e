"""Chapter 10: tendon force control with fixed and gain-scheduled PD gains: the plant (10.1),
the force sensor and the controller (10.2). The step tests and their figures are
:mod:`forcedist.control.tendon_study`.

Sign convention (errata 16): a positive motor angle theta winds the tendon onto the pulley, so
the tendon elongates by h = r theta and pulls the motor back with tau_t = -r f_t(theta). The plant
(10.1) is B theta_dd = tau_fric + tau_m - r f_t, and the torque feedback of (10.2) is +r f_meas,
which cancels tau_t; likewise its friction term is the modelled resisting torque (-tau_fric_hat
with tau_fric, as in (10.1), the torque friction exerts on the motor).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from forcedist.control.plant import FloatArray, Friction, TendonSpring

Gains = tuple[FloatArray, FloatArray]


@dataclass(frozen=True)
class TendonPlant:
    """Motor, pulley and tendon of one tendon drive (10.1).

    Representative values, not an identification of the hardware: chosen so that the spring
    of ``awiwi-index`` sets the dynamics and the torque limit holds f_max = 120 N statically
    but is reached by the scheduled gains on a 5 N step from 5 N, as Figure 10.3 reports.
    """

    inertia: float = 1.0e-4  # B, kg m^2, reflected to the pulley
    pulley_radius: float = 0.005  # r, m
    spring: TendonSpring = field(default_factory=TendonSpring)
    friction: Friction = field(
        default_factory=lambda: Friction(
            coulomb=0.005, static=0.0075, viscous=1.0e-4, stribeck_velocity=0.05
        )
    )
    torque_limit: float = 0.7  # N m, motor saturation at the pulley

    def force(self, theta: ArrayLike, path: ArrayLike = 0.0) -> FloatArray:
        """Tendon force f_t (N) at motor angle ``theta``; ``path`` (m) is the length the joints
        take up (P q in a finger), so the elongation is r theta - path."""
        elongation = self.pulley_radius * np.asarray(theta, dtype=float) - np.asarray(path, float)
        return self.spring.force(elongation)

    def angle(self, f: ArrayLike, path: ArrayLike = 0.0) -> FloatArray:
        """Motor angle at which the tendon carries force ``f`` (the equilibrium theta_eq)."""
        return (self.spring.elongation(f) + np.asarray(path, float)) / self.pulley_radius

    def alpha(self, f: ArrayLike) -> FloatArray:
        """alpha = df_t/dtheta = r k_t(f) (N/rad), the scheduling variable of (10.6)."""
        return self.pulley_radius * self.spring.stiffness(f)

    def step(
        self, theta: FloatArray, v: FloatArray, tau_m: FloatArray, dt: float, path: ArrayLike = 0.0
    ) -> tuple[FloatArray, FloatArray]:
        """Advance (10.1) by ``dt`` (semi-implicit Euler, friction implicit)."""
        tau = tau_m - self.pulley_radius * self.force(theta, path)
        v_new, _ = self.friction.step(v, tau, dt, self.inertia)
        return theta + dt * v_new, v_new


@dataclass(frozen=True)
class ForceSensor:
    """Tendon force sensor: white noise, then quantisation (amplitudes are assumptions)."""

    noise_std: float = 0.05  # N
    quantum: float = 0.025  # N, about 12 bit over 100 N

    def measure(self, f: FloatArray, rng: np.random.Generator) -> FloatArray:
        """One noisy, quantised sample of the true forces ``f``."""
        noisy = f + self.noise_std * rng.standard_normal(np.shape(f))
        return self.quantum * np.round(noisy / self.quantum)


def pd_gains(alpha: ArrayLike, inertia: float, omega: float, damping: float) -> Gains:
    """Gains placing the poles of the linearised loop (10.9) at (omega, damping).

    errata 14: (10.9) simplifies (10.8), not "(10.12)" as printed.
    errata 13: K_p = omega^2 B / alpha and K_d = 2 xi omega B / gamma; the printed (10.10)/(10.11)
    swap alpha and beta. errata 12: gamma = d(fdot)/d(thetadot) = alpha, so K_d uses alpha too.
    """
    alpha = np.asarray(alpha, dtype=float)
    return omega**2 * inertia / alpha, 2.0 * damping * omega * inertia / alpha


@dataclass(frozen=True)
class TendonController:
    """PD force control with feedforward (10.2), fixed or gain-scheduled (Section 10.3).

    Fixed gains are those of ``pd_gains`` at ``tuning_force`` (critical damping at 30 N for
    ``damping = 1``). Scheduled gains come from a table over ``table_forces``, linearly
    interpolated (Section 10.3) at the measured force: the working point of the frozen-parameter
    design is where the tendon is now. The friction feedforward uses ``friction_model``, a
    deliberately imperfect copy of the plant's friction; ``feedforward=False`` drops both
    feedforward terms (the plain PD of Figure 10.1 and (10.3)).
    """

    scheduled: bool
    feedforward: bool = True
    omega: float = 300.0  # rad/s
    damping: float = 1.0
    tuning_force: float = 30.0  # N
    table_forces: tuple[float, ...] = tuple(np.linspace(5.0, 120.0, 24))
    # 80% of the default plant's friction: the feedforward never knows the friction exactly
    friction_model: Friction = field(default_factory=lambda: TendonPlant().friction.scaled(0.8))
    friction_smoothing: float = 0.05  # rad/s

    def gains(self, plant: TendonPlant, f_meas: FloatArray) -> Gains:
        """(K_p, K_d) at the measured forces."""
        if not self.scheduled:
            kp, kd = pd_gains(
                plant.alpha(self.tuning_force), plant.inertia, self.omega, self.damping
            )
            return np.full(np.shape(f_meas), kp), np.full(np.shape(f_meas), kd)
        table = np.asarray(self.table_forces)
        kp_tab, kd_tab = pd_gains(plant.alpha(table), plant.inertia, self.omega, self.damping)
        return np.interp(f_meas, table, kp_tab), np.interp(f_meas, table, kd_tab)

    def torque(
        self,
        plant: TendonPlant,
        f_meas: FloatArray,
        theta_dot: FloatArray,
        f_des: FloatArray,
        fdot_des: FloatArray,
        path_rate: ArrayLike = 0.0,
    ) -> FloatArray:
        """Motor torque of (10.2), saturated at the plant's limit.

        fdot is estimated from the encoders, k_t(f_meas) (r theta_dot - path_rate), which avoids
        differentiating the noisy, quantised force signal: alpha(f_meas) theta_dot (errata 12)
        for a tendon with a fixed far end (the step tests), less k_t dh/dt in a finger, where
        ``path_rate`` = dh/dt = P q_dot comes from the joint encoders. Without that term the
        D part of (10.2) brakes the motors whenever the finger moves.
        """
        kp, kd = self.gains(plant, f_meas)
        rate = np.asarray(path_rate, float)
        fdot = plant.alpha(f_meas) * theta_dot - plant.spring.stiffness(f_meas) * rate
        tau = kp * (f_des - f_meas) + kd * (fdot_des - fdot)
        if self.feedforward:
            tau += self.friction_model.estimate(theta_dot, self.friction_smoothing)
            tau += plant.pulley_radius * f_meas
        return np.clip(tau, -plant.torque_limit, plant.torque_limit)


__all__ = [
    "ForceSensor",
    "Gains",
    "TendonController",
    "TendonPlant",
    "pd_gains",
]
