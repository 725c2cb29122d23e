"""Chapter 8 simulation (Figure 8.3a): one joint under an external disturbance, with and without
the K_imp correction, and the guard on the 4-joint finger's stiffness."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from forcedist.control.cascade import CascadeParams
from forcedist.control.finger import Finger
from forcedist.control.loop import Disturbance, LoopRun, LoopSettings, simulate_loop
from forcedist.control.plant import TendonSpring
from forcedist.control.report import Row, legend_outside, plt, write_report
from forcedist.control.stiffness import AntagonisticPair, ImpedanceGuard, impedance_gain
from forcedist.models import get_model
from forcedist.springs import QuadraticSpring


@dataclass(frozen=True)
class StiffnessStudyParams:
    """One antagonistically driven joint (radius 6 mm, as the abduction joint of ``awiwi-index``)
    under a slow sinusoidal disturbance large enough to drive a tendon to f_min, so that the
    achieved K_mech leaves K_mech,des as in Figure 8.3; targets 1 and 0.7 N m/rad (Section 8.4)."""

    targets: tuple[float, ...] = (1.0, 0.7)  # K_eff,des, N m/rad
    radius: float = 0.006  # m
    link_inertia: float = 5.0e-4  # kg m^2
    link_damping: float = 0.05  # N m s/rad
    disturbance: Disturbance = field(default_factory=lambda: Disturbance(amplitude=(0.45,)))
    loop: LoopSettings = field(default_factory=LoopSettings)
    guard_targets: tuple[float, ...] = (0.1, 0.3, 1.0)  # kappa of K_eff,des = kappa I (4x4)
    guard_forces: tuple[float, ...] = (5.0, 20.0, 60.0)  # N, all finger tendons at one force
    f_min: float = 5.0  # N, the tendons' force limits
    f_max: float = 120.0  # N
    #: N: the distribution plans within [f_min + margin, f_max - margin], as the cascade's does,
    #: so that the tendon loops' tracking error keeps the true forces within the limits (planned
    #: on f_min itself, the true forces dipped to 4.86 N)
    force_margin: float = CascadeParams.force_margin


@dataclass
class StiffnessStudy:
    params: StiffnessStudyParams
    runs: dict[tuple[float, bool], LoopRun]  # (K_eff,des, correction) -> run
    rows: list[Row]
    guard_rows: list[Row]


def _run_metrics(run: LoopRun, target: float, correction: bool, amplitude: float) -> Row:
    dev = run.stiffness_deviation(np.array([[target]]))
    peaks = np.abs(run.tau_ext[:, 0]) >= 0.995 * amplitude
    secant = run.tau_ext[peaks, 0] / run.q[peaks, 0]
    return {
        "K_eff_des": target,
        "correction": "on" if correction else "off",
        "K_eff_min": float(run.K_eff[:, 0, 0].min()),
        "K_eff_max": float(run.K_eff[:, 0, 0].max()),
        "max_dev_pct": 100 * float(dev.max()),
        "rms_dev_pct": 100 * float(np.sqrt(np.mean(dev**2))),
        "K_mech_min": float(run.K_mech[:, 0, 0].min()),
        "K_mech_max": float(run.K_mech[:, 0, 0].max()),
        "K_imp_min": float(run.K_imp[:, 0, 0].min()),
        "K_imp_max": float(run.K_imp[:, 0, 0].max()),
        # deflection-based check of (8.1): tau_ext / q at the disturbance peaks (q_dot ~ 0)
        "secant_at_peaks": float(np.mean(secant)),
        "f_min_seen_N": float(run.f.min()),
    }


def guard_table(params: StiffnessStudyParams, guard: ImpedanceGuard) -> list[Row]:
    """The guard on ``awiwi-index``: K_mech with every tendon at one force against K_eff,des =
    kappa I. Where K_mech - K_eff,des is indefinite, the exact K_imp is not positive definite."""
    model = get_model("awiwi-index")
    P = model.P()
    spring = model.springs[0]
    assert isinstance(spring, QuadraticSpring)  # awiwi-index's progressive law
    rows = []
    for force, kappa in itertools.product(params.guard_forces, params.guard_targets):
        k_t = TendonSpring(spring.k0, spring.c).stiffness(np.full(model.m, force))
        K_mech = P.T @ (k_t[:, None] * P)
        K_eff_des = kappa * np.eye(model.n)
        gain = impedance_gain(K_eff_des, K_mech, guard)
        rows.append(
            {
                "tendon_force_N": force,
                "K_eff_des": f"{kappa:g} I",
                "min eig(K_mech - K_eff_des)": float(np.linalg.eigvalsh(K_mech - K_eff_des).min()),
                "projected": gain.projected,
                "min eig(K_imp)": float(np.linalg.eigvalsh(gain.K_imp).min()),
                "max eig(K_imp)": float(np.linalg.eigvalsh(gain.K_imp).max()),
                "K_eff_error_pct": 100 * gain.error,
            }
        )
    return rows


def stiffness_study(params: StiffnessStudyParams | None = None) -> StiffnessStudy:
    """All runs of Figure 8.3a (with and without correction) and the guard table."""
    params = params or StiffnessStudyParams()
    finger = Finger(
        coupling=((params.radius,), (-params.radius,)),
        link_inertia=(params.link_inertia,),
        link_damping=(params.link_damping,),
    )
    margin = params.force_margin
    distribute = AntagonisticPair(
        params.radius, finger.tendon.spring, params.f_min + margin, params.f_max - margin
    )
    runs, rows = {}, []
    for target in params.targets:
        for correction in (True, False):
            run = simulate_loop(
                finger, params.loop, distribute, [[target]], params.disturbance, correction
            )
            runs[target, correction] = run
            rows.append(_run_metrics(run, target, correction, params.disturbance.amplitude[0]))
    return StiffnessStudy(params, runs, rows, guard_table(params, params.loop.guard))


def stiffness_figures(study: StiffnessStudy) -> dict[str, Figure]:
    """Figure 8.3a per target: K_imp, K_mech, K_eff over time and the uncorrected K_eff; the
    disturbance, the deflection and the tendon forces below, one quantity per axis."""
    targets = study.params.targets
    fig, axes = plt.subplots(
        4, len(targets), figsize=(6 * len(targets) + 2, 10), sharex=True, squeeze=False
    )
    for col, target in enumerate(targets):
        run, off = study.runs[target, True], study.runs[target, False]
        ax = axes[0, col]
        ax.plot(run.t, run.K_imp[:, 0, 0], "r-", label="K_imp (corrected)")
        ax.plot(run.t, run.K_mech_est[:, 0, 0], "b:", label="K_mech (desired forces)")
        ax.plot(run.t, run.K_eff[:, 0, 0], "g-.", lw=2, label="K_eff (8.1), corrected")
        ax.plot(off.t, off.K_eff[:, 0, 0], color="0.5", lw=1, label="K_eff, K_imp frozen")
        ax.axhline(target, color="k", lw=0.6, ls="--", label="K_eff,des")
        ax.set(title=f"K_eff,des = {target:g} N m/rad", ylabel="stiffness (N m/rad)")
        axes[1, col].plot(run.t, run.tau_ext[:, 0], "k")
        axes[1, col].set(ylabel="disturbance torque (N m)")
        axes[2, col].plot(run.t, 1e3 * run.q[:, 0], "m", label="corrected")
        axes[2, col].plot(off.t, 1e3 * off.q[:, 0], color="0.5", lw=1, label="K_imp frozen")
        axes[2, col].set(ylabel="joint deflection (mrad)")
        axes[3, col].plot(run.t, run.f[:, 0], "c", label="t1 (flexor)")
        axes[3, col].plot(run.t, run.f[:, 1], "y", label="t2 (extensor)")
        axes[3, col].set(ylabel="true tendon force (N)", xlabel="time (s)")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
    legend_outside(axes[0, -1])
    legend_outside(axes[2, -1])
    legend_outside(axes[3, -1], "tendon")
    fig.suptitle("Stiffness correction on one joint (Figure 8.3a)")
    fig.tight_layout()
    return {"effective_stiffness": fig}


def _summary(study: StiffnessStudy) -> dict[str, float]:
    summary: dict[str, float] = {}
    for row in study.rows:
        key = f"K_eff,des={row['K_eff_des']:g}, correction {row['correction']}: max |dev| (%)"
        summary[key] = row["max_dev_pct"]
    return summary


def run_stiffness_simulation(
    out_dir: Path, params: StiffnessStudyParams | None = None
) -> list[Path]:
    """Run the chapter 8 study and write its metrics and figures to ``out_dir``."""
    study = stiffness_study(params)
    tables = {
        "One joint under a disturbance": study.rows,
        "Guard on awiwi-index (all tendons at the same force)": study.guard_rows,
    }
    return write_report(
        out_dir,
        "stiffness",
        "Stiffness correction (chapter 8)",
        study.params,
        tables,
        _summary(study),
        stiffness_figures(study),
    )


__all__ = [
    "StiffnessStudy",
    "StiffnessStudyParams",
    "guard_table",
    "run_stiffness_simulation",
    "stiffness_figures",
    "stiffness_study",
]
