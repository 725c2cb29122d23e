"""Chapter 9: friction observer (9.2) and friction compensation on one joint.

Model: the actuator (9.1) B theta_dd = u - tau - tau_fric drives the link through a soft
transmission (the tendons), tau = k (theta - q) is the joint torque the strain gauges measure, and
the link M q_dd = tau - d q_d carries link damping. The simulation is run with low stiffness and
link damping, as Section 9.3 says its simulations were.

Sign (not in the errata list): with (9.1) as printed (tau_fric resisting, on the right-hand side),
the observer is stable only with tau_fric_hat = +L B (theta_hat_dot - theta_dot): the observer
error then obeys B e_dot = tau_fric - L B e, so tau_fric_hat is tau_fric through the low-pass
L / (s + L). The printed minus sign makes the error grow.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from forcedist.control.plant import FloatArray, Friction
from forcedist.control.report import legend_outside, plt, write_report


@dataclass(frozen=True)
class ObserverParams:
    """One joint tracking a slow sinusoid, without and with friction compensation (Figure 9.3a/b).

    Representative values, not an identification of the Awiwi PIP joint.
    """

    inertia: float = 1.0e-4  # B, kg m^2, actuator side
    link_inertia: float = 2.0e-4  # M, kg m^2
    stiffness: float = 1.0  # k, N m/rad, deliberately low (Section 9.3)
    link_damping: float = 0.01  # d, N m s/rad
    friction: Friction = field(
        default_factory=lambda: Friction(
            coulomb=0.02, static=0.03, viscous=1.0e-3, stribeck_velocity=0.01
        )
    )
    kp: float = 0.5  # N m/rad, position gain of u_c (low stiffness)
    kd: float = 0.02  # N m s/rad
    observer_gain: float = 100.0  # L, 1/s
    torque_noise: float = 1.0e-3  # N m, strain gauge noise (std)
    amplitude: float = 0.3  # rad
    frequency: float = 0.25  # Hz
    duration: float = 8.0  # s
    control_period: float = 1.0e-3  # s
    substeps: int = 10
    reversal_window: float = 0.25  # s either side of a reversal of the reference, for chattering
    seed: int = 0


@dataclass
class ObserverRun:
    """Trajectories at the control rate; columns: [without, with] compensation."""

    t: FloatArray
    q_des: FloatArray  # (N,)
    q: FloatArray  # (N, 2)
    u: FloatArray
    tau_fric: FloatArray  # true resisting friction torque (mean over the control period)
    tau_fric_hat: FloatArray
    theta_dot: FloatArray  # motor velocity


class FrictionObserver:
    """Luenberger observer (9.2) of the resisting friction torque, discretised at period ``T``.

    u = B theta_hat_dd + tau + tau_fric_hat, tau_fric_hat = L B (theta_hat_dot - theta_dot)
    (sign corrected, see the module docstring).
    """

    def __init__(self, inertia: float, gain: float, period: float, velocity: FloatArray) -> None:
        if not 0.0 < gain * period < 1.0:
            raise ValueError(f"observer gain L = {gain} needs 0 < L T < 1 at period T = {period}")
        self.inertia, self.gain, self.period = inertia, gain, period
        self.velocity_hat = np.array(velocity, dtype=float)

    def estimate(self, velocity: FloatArray) -> FloatArray:
        """tau_fric_hat from the measured motor velocity."""
        return self.gain * self.inertia * (self.velocity_hat - velocity)

    def update(self, u: FloatArray, tau: FloatArray, tau_fric_hat: FloatArray) -> None:
        """Integrate the model velocity over one period with the applied u and measured tau."""
        self.velocity_hat = (
            self.velocity_hat + self.period * (u - tau - tau_fric_hat) / self.inertia
        )


def simulate_observer(params: ObserverParams) -> ObserverRun:
    """Both cases in one vectorised run with the same noise: u = u_c (+ tau_fric_hat)."""
    p = params
    compensate = np.array([0.0, 1.0])
    dt = p.control_period / p.substeps
    n = round(p.duration / p.control_period)
    t = np.arange(n) * p.control_period
    w = 2 * np.pi * p.frequency
    rng = np.random.default_rng(p.seed)
    theta, v, q, qd = (np.zeros(2) for _ in range(4))
    observer = FrictionObserver(p.inertia, p.observer_gain, p.control_period, v)
    rec = {key: np.empty((n, 2)) for key in ("q", "u", "tau_fric", "tau_fric_hat", "theta_dot")}
    for k in range(n):
        q_des, q_des_dot = p.amplitude * np.sin(w * t[k]), p.amplitude * w * np.cos(w * t[k])
        tau_meas = p.stiffness * (theta - q) + p.torque_noise * rng.standard_normal(1)
        tau_fric_hat = observer.estimate(v)
        u = p.kp * (q_des - theta) + p.kd * (q_des_dot - v) + compensate * tau_fric_hat
        observer.update(u, tau_meas, tau_fric_hat)
        friction_sum = np.zeros(2)
        for _ in range(p.substeps):
            tau = p.stiffness * (theta - q)
            v, tau_f = p.friction.step(v, u - tau, dt, p.inertia)
            theta = theta + dt * v
            qd = qd + dt * (tau - p.link_damping * qd) / p.link_inertia
            q = q + dt * qd
            friction_sum -= tau_f  # resisting torque, the sign of (9.1)
        rec["q"][k], rec["u"][k], rec["theta_dot"][k] = q, u, v
        rec["tau_fric"][k], rec["tau_fric_hat"][k] = friction_sum / p.substeps, tau_fric_hat
    return ObserverRun(t=t, q_des=p.amplitude * np.sin(w * t), **rec)


def observer_metrics(run: ObserverRun, params: ObserverParams) -> list[dict[str, Any]]:
    """Tracking error (RMS, max) of the link; chattering of the motor torque (its mean rate of
    change near the reversals of the reference and elsewhere); stick-to-slip transitions."""
    err = run.q - run.q_des[:, None]
    period = 1.0 / params.frequency
    phase = np.mod(run.t, period / 2) - period / 4  # reversals at t = period/4 + j period/2
    near = np.abs(phase) <= params.reversal_window
    du = np.abs(np.diff(run.u, axis=0)) / params.control_period
    moving = run.theta_dot != 0.0
    rows = []
    for col, name in enumerate(("without compensation", "with compensation")):
        rows.append(
            {
                "case": name,
                "rms_error_mrad": 1e3 * float(np.sqrt(np.mean(err[:, col] ** 2))),
                "max_error_mrad": 1e3 * float(np.abs(err[:, col]).max()),
                "torque_variation_near_reversal_Nm_per_s": float(du[near[1:], col].mean()),
                "torque_variation_elsewhere_Nm_per_s": float(du[~near[1:], col].mean()),
                "stick_to_slip_transitions": int(np.sum(moving[1:, col] & ~moving[:-1, col])),
                "friction_estimate_rms_error_Nm": float(
                    np.sqrt(np.mean((run.tau_fric_hat[:, col] - run.tau_fric[:, col]) ** 2))
                ),
            }
        )
    return rows


def observer_figures(run: ObserverRun, params: ObserverParams) -> dict[str, Figure]:
    """Figure 9.3a/b, and a zoom on one reversal; positions and torques on their own axes."""
    fig, axes = plt.subplots(4, 2, figsize=(12, 10), sharey="row")
    reversal = 1.25 / params.frequency  # the reversal at the top of the second period
    windows = ((0.0, params.duration), (reversal - 0.4, reversal + 0.4))
    for col, name in enumerate(("without compensation", "with compensation")):
        for w, (lo, hi) in enumerate(windows):
            sel = (run.t >= lo) & (run.t <= hi)
            ax = axes[2 * w, col]
            ax.plot(run.t[sel], run.q_des[sel], ":", color="tab:blue", label="reference")
            ax.plot(run.t[sel], run.q[sel, col], "r-", lw=1, label="joint")
            ax.set(ylabel="joint position (rad)")
            ax.set_title(f"Simulation {name}" + (", zoom on a reversal" if w else ""))
            ax = axes[2 * w + 1, col]
            ax.plot(
                run.t[sel], run.tau_fric_hat[sel, col], "g-.", lw=0.9, label="friction estimate"
            )
            ax.plot(run.t[sel], run.u[sel, col], color="0.4", lw=0.7, label="motor torque u")
            ax.set(ylabel="torque (N m)", xlabel="time (s)")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    legend_outside(axes[0, 1])
    legend_outside(axes[1, 1])
    fig.tight_layout()
    return {"tracking": fig}


def run_observer_simulation(out_dir: Path, params: ObserverParams | None = None) -> list[Path]:
    """Run the chapter 9 simulation and write its metrics and figures to ``out_dir``."""
    params = params or ObserverParams()
    run = simulate_observer(params)
    rows = observer_metrics(run, params)
    summary = {
        "RMS error ratio with/without": rows[1]["rms_error_mrad"] / rows[0]["rms_error_mrad"],
        "chattering ratio near reversals with/without": (
            rows[1]["torque_variation_near_reversal_Nm_per_s"]
            / rows[0]["torque_variation_near_reversal_Nm_per_s"]
        ),
    }
    return write_report(
        out_dir,
        "observer",
        "Friction observer and compensation (chapter 9)",
        params,
        {"Tracking of a slow sinusoid": rows},
        summary,
        observer_figures(run, params),
    )


__all__ = [
    "FrictionObserver",
    "ObserverParams",
    "ObserverRun",
    "observer_figures",
    "observer_metrics",
    "run_observer_simulation",
    "simulate_observer",
]
