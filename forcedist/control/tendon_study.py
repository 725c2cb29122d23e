"""Chapter 10: the step tests of Figures 10.1-10.3 (fixed gains tuned at 30 N vs scheduled
gains) on the plant and controller of :mod:`forcedist.control.tendon`, their metrics and
figures."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import NDArray

from forcedist.control.plant import FloatArray
from forcedist.control.report import Row, plt, write_report
from forcedist.control.tendon import ForceSensor, TendonController, TendonPlant


@dataclass(frozen=True)
class StepTestParams:
    """Step tests of Figures 10.2 and 10.3 (one independent run per step, started at rest)."""

    large_steps: tuple[tuple[float, float], ...] = ((10, 20), (20, 30), (30, 40), (40, 50))
    small_step: float = 5.0  # N, Figure 10.3
    small_step_starts: tuple[float, ...] = (5.0, 10.0, 20.0, 30.0, 40.0, 50.0, 80.0, 110.0)
    control_period: float = 1.0e-3  # s, 1 kHz controller
    substeps: int = 10  # plant steps per control period
    hold_before: float = 0.02  # s at the initial force
    duration_after: float = 0.15  # s after the step
    settling_band: float = 0.02  # fraction of the step size
    seed: int = 0
    plant: TendonPlant = field(default_factory=TendonPlant)
    sensor: ForceSensor = field(default_factory=ForceSensor)
    # the scheduled design; the fixed and no-feedforward variants are derived from it
    controller: TendonController = field(default_factory=lambda: TendonController(scheduled=True))
    feedforward_step: tuple[float, float] = (20.0, 30.0)  # Figure 10.1

    def steps(self) -> list[tuple[float, float]]:
        """All (initial, target) pairs: the 10 N steps, then the 5 N steps."""
        small = [(f0, f0 + self.small_step) for f0 in self.small_step_starts]
        return [(float(a), float(b)) for a, b in self.large_steps] + small


@dataclass
class TendonRun:
    """Sampled trajectories of a batch of tendons at the controller rate."""

    t: FloatArray  # (N,)
    f: FloatArray  # (N, k) true force
    f_meas: FloatArray  # (N, k)
    f_des: FloatArray  # (N, k)
    tau_m: FloatArray  # (N, k)
    saturated: NDArray[np.bool_]  # (N, k)


def simulate_steps(
    params: StepTestParams, controller: TendonController, steps: list[tuple[float, float]]
) -> TendonRun:
    """Run all ``steps`` in parallel (one tendon each), zero-order hold at the control rate."""
    plant, dt = params.plant, params.control_period / params.substeps
    f0, f1 = (np.array(col, dtype=float) for col in zip(*steps, strict=True))
    n = round((params.hold_before + params.duration_after) / params.control_period)
    rng = np.random.default_rng(params.seed)
    theta, v = plant.angle(f0), np.zeros_like(f0)
    t = np.arange(n) * params.control_period
    rec = {key: np.empty((n, len(steps))) for key in ("f", "f_meas", "f_des", "tau_m")}
    for k in range(n):
        f_des = f0 if t[k] < params.hold_before else f1
        f_meas = params.sensor.measure(plant.force(theta), rng)
        tau_m = controller.torque(plant, f_meas, v, f_des, np.zeros_like(f0))
        rec["f"][k], rec["f_meas"][k], rec["f_des"][k], rec["tau_m"][k] = (
            plant.force(theta),
            f_meas,
            f_des,
            tau_m,
        )
        for _ in range(params.substeps):
            theta, v = plant.step(theta, v, tau_m, dt)
    saturated = np.abs(rec["tau_m"]) >= plant.torque_limit
    return TendonRun(t=t, saturated=saturated, **rec)


def step_metrics(
    t: FloatArray, f: FloatArray, t_step: float, f0: float, f1: float, band: float
) -> dict[str, float]:
    """Overshoot (% of the step), 10-90% rise time, settling time into +-band, steady-state error.

    The steady-state error is the mean of f1 - f over the last fifth of the run (N). Times (ms)
    are measured from the step and are NaN when the response never meets the criterion.
    """
    after = t >= t_step
    ta, fa = t[after] - t_step, f[after]
    size = f1 - f0
    progress = (fa - f0) / size
    outside = np.abs(fa - f1) > band * abs(size)
    if outside[-1]:  # still outside the band at the end of the run
        settle = np.nan
    elif outside.any():
        settle = ta[np.nonzero(outside)[0][-1] + 1]
    else:
        settle = 0.0

    def first_time(level: float) -> float:
        hit = np.nonzero(progress >= level)[0]
        return float(ta[hit[0]]) if hit.size else np.nan

    return {
        "overshoot_pct": float(max(0.0, 100.0 * (progress.max() - 1.0))),
        "rise_time_ms": 1e3 * float(first_time(0.9) - first_time(0.1)),
        "settling_time_ms": 1e3 * float(settle),
        "steady_state_error_N": float(np.mean(f1 - fa[-max(1, len(fa) // 5) :])),
    }


@dataclass
class TendonStudy:
    """Outcome of the chapter 10 study: one row of metrics per step and controller."""

    params: StepTestParams
    steps: list[tuple[float, float]]
    runs: dict[str, TendonRun]  # keyed by controller name
    rows: list[Row]

    def metric(self, controller: str, step: tuple[float, float], key: str) -> float:
        """One metric of one step (``key`` as in :func:`step_metrics`, or ``saturated_ms``)."""
        for row in self.rows:
            if row["controller"] == controller and (row["f0_N"], row["f1_N"]) == step:
                return float(row[key])
        raise KeyError((controller, step))


def tendon_study(params: StepTestParams | None = None) -> TendonStudy:
    """Figures 10.1-10.3: every step with fixed and scheduled gains, and one step without
    feedforward. The same noise sequence is used for every controller.

    errata 15: below the tuning force the fixed gains give less damping (overshoot), above it
    more (a slower, overdamped response), not "underdamped" on both sides.
    """
    params = params or StepTestParams()
    steps = params.steps()
    controllers = {
        "fixed": replace(params.controller, scheduled=False),
        "scheduled": replace(params.controller, scheduled=True),
    }
    runs = {name: simulate_steps(params, ctrl, steps) for name, ctrl in controllers.items()}
    ff_steps = [params.feedforward_step]
    runs["scheduled, no feedforward"] = simulate_steps(
        params, replace(controllers["scheduled"], feedforward=False), ff_steps
    )
    rows = []
    for name, run in runs.items():
        for j, (f0, f1) in enumerate(ff_steps if "no feedforward" in name else steps):
            metrics = step_metrics(
                run.t, run.f[:, j], params.hold_before, f0, f1, params.settling_band
            )
            saturated_ms = 1e3 * params.control_period * float(run.saturated[:, j].sum())
            rows.append(
                {
                    "controller": name,
                    "f0_N": f0,
                    "f1_N": f1,
                    **metrics,
                    "saturated_ms": saturated_ms,
                }
            )
    return TendonStudy(params=params, steps=steps, runs=runs, rows=rows)


def _plot_steps(ax: Axes, study: TendonStudy, name: str, indices: list[int]) -> None:
    """Normalised responses (f - f0) / (f1 - f0), so that overshoot and the band are visible."""
    run, p = study.runs[name], study.params
    for j in indices:
        f0, f1 = study.steps[j]
        ax.plot(
            1e3 * (run.t - p.hold_before),
            (run.f[:, j] - f0) / (f1 - f0),
            lw=1.2,
            label=f"{f0:g}->{f1:g} N",
        )
    for level in (1 - p.settling_band, 1 + p.settling_band):
        ax.axhline(level, color="k", ls=":", lw=0.8)
    ax.set_title(f"{name} gains")
    ax.set_xlabel("time after the step (ms)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="lower right")


def tendon_figures(study: TendonStudy) -> dict[str, Figure]:
    """Figure 10.2/10.3a (10 N steps), 10.3 (5 N steps, with the motor torque) and 10.1."""
    p, steps = study.params, study.steps
    large = list(range(len(p.large_steps)))
    small = list(range(len(p.large_steps), len(steps)))
    figures = {}
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharex=True, sharey=True)
    for ax, name in zip(axes, ("fixed", "scheduled"), strict=True):
        _plot_steps(ax, study, name, large)
    axes[0].set_ylabel("(f - f0) / (f1 - f0)")
    axes[0].set_xlim(-5, 80)
    fig.suptitle(
        f"10 N steps, fixed gains tuned for critical damping at {p.controller.tuning_force:g} N"
    )
    fig.tight_layout()
    figures["steps_10N"] = fig

    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True, sharey="row")
    for col, name in enumerate(("fixed", "scheduled")):
        _plot_steps(axes[0, col], study, name, small)
        run = study.runs[name]
        for j in small:
            axes[1, col].plot(1e3 * (run.t - p.hold_before), run.tau_m[:, j], lw=1)
        for sign in (-1, 1):
            axes[1, col].axhline(sign * p.plant.torque_limit, color="k", ls="--", lw=0.8)
        axes[1, col].set_xlabel("time after the step (ms)")
        axes[1, col].grid(alpha=0.3)
    axes[0, 0].set_ylabel("(f - f0) / (f1 - f0)")
    axes[1, 0].set_ylabel("motor torque (N m)")
    axes[0, 0].set_xlim(-5, 60)
    fig.suptitle(
        f"{p.small_step:g} N steps from several forces (dotted: 2% band, dashed: torque limit)"
    )
    fig.tight_layout()
    figures["steps_5N"] = fig

    fig, ax = plt.subplots(figsize=(6, 4))
    run = study.runs["scheduled"]
    j = steps.index(p.feedforward_step) if p.feedforward_step in steps else None
    no_ff = study.runs["scheduled, no feedforward"]
    ax.plot(1e3 * no_ff.t, no_ff.f_des[:, 0], ":", color="g", label="desired")
    ax.plot(1e3 * no_ff.t, no_ff.f[:, 0], "--", label="PD without feedforward")
    if j is not None:
        ax.plot(1e3 * run.t, run.f[:, j], label="PD with feedforward (10.2)")
    ax.set(xlabel="time (ms)", ylabel="tendon force (N)", title="Feedforward terms (Figure 10.1)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    figures["feedforward"] = fig
    return figures


def tendon_summary(study: TendonStudy) -> dict[str, float | str]:
    """The headline numbers: worst overshoot and spread of settling times per controller."""
    summary: dict[str, float | str] = {}
    for name in ("fixed", "scheduled"):
        os = [study.metric(name, s, "overshoot_pct") for s in study.steps]
        ts = [study.metric(name, s, "settling_time_ms") for s in study.steps]
        summary[f"{name}: max overshoot (%)"] = max(os)
        summary[f"{name}: settling time min..max (ms)"] = f"{min(ts):.1f}..{max(ts):.1f}"
    ff = study.params.feedforward_step
    summary["steady-state error without feedforward (N)"] = study.metric(
        "scheduled, no feedforward", ff, "steady_state_error_N"
    )
    summary["linear design settling time 5.83/omega (ms)"] = 5.83e3 / study.params.controller.omega
    return summary


def run_tendon_simulation(out_dir: Path, params: StepTestParams | None = None) -> list[Path]:
    """Run the chapter 10 study and write its metrics and figures to ``out_dir``."""
    study = tendon_study(params)
    return write_report(
        out_dir,
        "tendon",
        "Tendon force control: fixed vs scheduled gains (chapter 10)",
        study.params,
        {"Step responses": study.rows},
        tendon_summary(study),
        tendon_figures(study),
    )


__all__ = [
    "StepTestParams",
    "TendonRun",
    "TendonStudy",
    "run_tendon_simulation",
    "simulate_steps",
    "step_metrics",
    "tendon_figures",
    "tendon_study",
    "tendon_summary",
]
