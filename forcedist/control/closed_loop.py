"""The closed-loop benchmark: the distributions compared where they are used, inside the cascade.

One grasp-and-release run of the whole chain (user K_eff,des -> (8.2) -> distribution -> tendon
force controllers (10.2) -> tendons and links, with the K_imp correction of (8.1)) per
distribution, on the same load and the same plant (MuJoCo by default):

- the load: the object's reaction torque ramps up with the closure profile of the benchmark's
  trajectory suite (``benchmarks/suites.toml``, ``suites.trajectory.profile``), holds with a
  wobble, and ramps down (release); on top, a small probe torque at one frequency per joint,
  which the stiffness fit needs to see every joint apart;
- per distribution: the delivered torque error, the measured K_eff error (fit of the deflection,
  :mod:`forcedist.control.loop_metrics`), slack events and time below f_min of the true forces,
  the peak force rate, and the solver's time per tick: timed in C by the generated code's own
  timing program where the solver has a C export (on requests of the run, cold-started), and
  the Python call time otherwise (labelled so);
- the cross-check: the first distribution's run on both plants, with the differences of the
  metrics against stated tolerances;
- the same runs on an unreachable K_eff,des (:attr:`ClosedLoopParams.stiffness`), stiffer than
  any forces within the limits give, so the distributions differ by how they approximate it.

On a model other than the built-in index finger (:meth:`ClosedLoopParams.for_model`, ``forcedist
simulate closed-loop --model M``) the load is scaled to the model and the plant is the model's
own MJCF file where it has one (:mod:`forcedist.control.mujoco_finger`).
"""

from __future__ import annotations

import datetime
import platform
import tempfile
from dataclasses import dataclass, field, replace
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from forcedist.control.cascade import CascadeParams as _Cascade
from forcedist.control.cascade import SolverDistribution, finger_of, planning_model
from forcedist.control.finger import Finger
from forcedist.control.loop import Disturbance, LoopRun, LoopSettings, simulate_loop
from forcedist.control.loop_metrics import loop_metrics
from forcedist.control.plant import FloatArray
from forcedist.control.report import Row, joint_label, legend_outside, plt, write_report
from forcedist.control.stiffness import ImpedanceGuard
from forcedist.errors import UsageError
from forcedist.machine import cpu_name
from forcedist.model import HandModel
from forcedist.problem import Request
from forcedist.sampling import closure
from forcedist.solve import BoundSolver, make_solver
from forcedist.solvers import get_solver

#: the profile of ``suites.trajectory`` in benchmarks/suites.toml: (time s, closure 0..1)
GRASP_PROFILE = ((0.0, 0.0), (0.1, 0.0), (0.5, 1.0), (1.3, 1.0), (1.7, 0.0), (2.0, 0.0))


@dataclass(frozen=True)
class Distribution:
    """One distribution under test: a registered solver with its formulation and options.
    ``c_export`` names the solver's exported C function set when it has one (then its time per
    tick is measured in C)."""

    label: str
    solver: str
    formulation: str
    options: dict[str, Any] = field(default_factory=dict)
    c_export: str | None = None


@dataclass(frozen=True)
class GraspLoad:
    """External joint torque: closure(t) * grasp * (1 + wobble sin(2 pi wobble_hz t)) + probe."""

    grasp: tuple[float, ...]  # N m per joint at full closure
    profile: tuple[tuple[float, float], ...] = GRASP_PROFILE
    wobble: float = 0.05
    wobble_hz: float = 2.0
    probe: Disturbance = field(
        default_factory=lambda: Disturbance(
            amplitude=(0.02, 0.04, 0.02, 0.008), frequency=(0.7, 1.0, 1.3, 1.7), start=0.1
        )
    )

    def __call__(self, t: float) -> FloatArray:
        s = float(closure(np.array([t]), self.profile, "load.profile")[0])
        ripple = 1.0 + self.wobble * np.sin(2.0 * np.pi * self.wobble_hz * t)
        return s * ripple * np.asarray(self.grasp) + self.probe(t)


#: Algorithm 2's iteration count on the hand: 200 iterations cost about 45 us in C on the
#: 2-core Xeon of the committed results (0.16 us each), so that a hand's five fingers fit well
#: within one 1 kHz tick; warm-started from the previous tick's forces
ALGORITHM2_ITERATIONS = 200


def default_distributions() -> tuple[Distribution, ...]:
    return (
        Distribution("exact real-time (c:realtime)", "c:realtime", "7.6", c_export="realtime"),
        Distribution(
            f"Algorithm 2, {ALGORITHM2_ITERATIONS} iterations (c:gradient)",
            "c:gradient",
            "7.7",
            {"iterations": ALGORITHM2_ITERATIONS},
            c_export="gradient",
        ),
        Distribution("torque-only closed form", "torque-closed-form", "7.6"),
        Distribution("qp-affine", "qp-affine", "7.6"),
        Distribution("IPOPT (offline ideal)", "ipopt", "7.6"),
    )


@dataclass(frozen=True)
class ClosedLoopParams:
    """The benchmark's run. The finger, its tendon drives, the force margin and the guard are
    those of the cascade study (:class:`~forcedist.control.cascade.CascadeParams`)."""

    model: str = "awiwi-index"
    plant: str = "mujoco"
    cross_check_plant: str | None = "in-house"  # None: no cross-check
    distributions: tuple[Distribution, ...] = field(default_factory=default_distributions)
    #: "reachable": K_eff,des = K_q(f_s, ..., f_s) / eps: by (8.2) the distribution is asked
    #: for the joint stiffness of every tendon at f_s, which it can give exactly at zero
    #: torque where P^T 1 = 0 (the built-in finger; near it elsewhere: the report states the
    #: best error at zero torque), so the distributions differ by how they trade stiffness for
    #: the grasp torque.
    #: "unreachable": K_eff,des = UNREACHABLE_FACTOR P^T diag(k_t(f_max)) P / eps, stiffer than
    #: any forces within the limits give (with a constant P, K_q(f) <= K_q(f_max) in the
    #: Loewner order since every k_t grows with f), so the distributions differ by how they
    #: approximate it
    stiffness: str = "reachable"
    stiffness_force: float = 20.0  # f_s, N
    load: GraspLoad = field(default_factory=lambda: GraspLoad(grasp=(0.02, 0.25, 0.12, 0.04)))
    force_margin: float = _Cascade.force_margin
    # the guard's loop-gain bound is the cascade's; k_max no longer needs to double as one
    loop: LoopSettings = field(
        default_factory=lambda: LoopSettings(
            duration=2.0, guard=ImpedanceGuard(k_min=0.05, k_max=50.0, loop_gain_max=3.0)
        )
    )
    #: requests of the run timed in C (every k-th tick) and how often each is solved
    c_timing_every: int = 20
    c_timing_repeats: int = 20
    #: the cross-check passes when every metric differs by at most these (absolute)
    tolerances: dict[str, float] = field(
        default_factory=lambda: {
            "torque_error_rms_mNm": 0.05,
            "torque_error_max_mNm": 0.5,
            "f_true_min_N": 0.02,
            "f_true_max_N": 0.05,
            "K_eff_measured_error_pct": 0.5,
            "peak_force_rate_N_per_s": 10.0,
        }
    )

    def target(self) -> FloatArray:
        """K_eff,des (n x n, N m/rad) of :attr:`stiffness`."""
        model = planning_model(self.model, 0.0)
        if self.stiffness == "reachable":
            K_q = model.evaluate(np.full(model.m, self.stiffness_force))[2]
        elif self.stiffness == "unreachable":
            finger = finger_of(_Cascade.for_model(self.model))
            K_q = UNREACHABLE_FACTOR * finger.elastic_stiffness(model.f_max)
        else:
            raise UsageError(f"stiffness {self.stiffness!r}: expected reachable or unreachable")
        return K_q / self.loop.eps

    @classmethod
    def for_model(cls, name: str) -> ClosedLoopParams:
        """The benchmark on the model ``name``: the built-in index finger's parameters as they
        are; for another model, a grasp of GRASP_SHARE of the torque each joint's tendons can
        give at the posture, probes deflecting each joint by about PROBE_DEFLECTION rad, and no
        cross-check where the plant is the model's own MJCF (the in-house plant has neither
        its inertia nor its geometry)."""
        params = cls(model=name)
        if name == cls.model:
            return params
        model = planning_model(name, params.force_margin)
        P = model.P()
        tau_max = np.maximum(P * model.f_max[:, None], P * model.f_min[:, None]).sum(axis=0)
        n = model.n
        probe = Disturbance(
            amplitude=tuple(map(float, PROBE_DEFLECTION * np.diag(params.target()))),
            frequency=tuple(map(float, 0.7 + 0.3 * np.arange(n))),
            start=params.load.probe.start,
        )
        return replace(
            params,
            load=replace(params.load, grasp=tuple(map(float, GRASP_SHARE * tau_max)), probe=probe),
            cross_check_plant=None if model.mjcf else params.cross_check_plant,
        )


#: the unreachable target is this many times the stiffness of every tendon at f_max
UNREACHABLE_FACTOR = 2.0
#: on a model other than the built-in finger: the grasp is this share of the largest torque
#: each joint's tendons give within the limits, and the probe deflects each joint by about
#: this many rad against the reachable target (the built-in finger's: 0.015-0.075, 0.005-0.013)
GRASP_SHARE, PROBE_DEFLECTION = 0.06, 0.01


@dataclass
class ClosedLoopStudy:
    params: ClosedLoopParams
    finger: Finger
    runs: dict[str, LoopRun]
    rows: list[Row]
    cross_check: list[Row]
    environment: dict[str, str]
    not_installed: list[str]  # distributions whose solver needs a package not installed here


def _solver(params: ClosedLoopParams, dist: Distribution) -> BoundSolver:
    model = planning_model(params.model, params.force_margin)
    return make_solver(dist.solver, model, formulation=dist.formulation, options=dist.options)


def _c_time(params: ClosedLoopParams, dist: Distribution, requests: list) -> dict[str, float]:
    """The C timing program's median, p99 and max over requests of the run (cold starts). The
    timing program only: the instruction counts of :func:`~forcedist.codegen.timing.c_timing`
    (three more builds, callgrind runs) are not part of the report."""
    # the C package is built once per model and cached
    from forcedist.codegen.build import compiled_package
    from forcedist.codegen.timing import vector_timing
    from forcedist.exported import resolve_export

    export = resolve_export(dist.c_export or "", dist.options)
    pkg = compiled_package(
        planning_model(params.model, params.force_margin),
        export.key,
        export.formulation_options,
        export.options,
    )
    sample = [(request, None) for request in requests[:: params.c_timing_every]]
    with tempfile.TemporaryDirectory(prefix="fd-loop-timing-") as work:
        stats = vector_timing(pkg, sample, Path(work), params.c_timing_repeats)
    return {k: stats[f"{k}_ns"] / 1e3 for k in ("median", "p99", "max")}


def _run(
    params: ClosedLoopParams, finger: Finger, dist: Distribution, plant: str
) -> tuple[LoopRun, SolverDistribution]:
    distribute = SolverDistribution(_solver(params, dist))
    run = simulate_loop(
        finger,
        replace(params.loop, plant=plant),
        distribute,
        params.target(),
        params.load,
    )
    return run, distribute


def _row(
    params: ClosedLoopParams,
    dist: Distribution,
    run: LoopRun,
    distribute: SolverDistribution,
    time_c: bool,
) -> Row:
    model = planning_model(params.model, 0.0)
    metrics = loop_metrics(
        run,
        params.target(),
        float(model.f_min.min()),
        float(model.f_max.max()),
        params.load.probe.start,
    )
    K_mech_des = params.target() * params.loop.eps  # (8.2)
    K_mech_error = np.linalg.norm(run.K_mech - K_mech_des, axis=(1, 2)) / np.linalg.norm(K_mech_des)
    py = np.asarray(distribute.solve_times_us)
    if time_c and dist.c_export is not None:
        c = _c_time(params, dist, distribute.requests)
        timing = {"time_per_tick": "C", "time_median_us": c["median"], "time_p99_us": c["p99"]}
    else:
        timing = {
            "time_per_tick": "Python call",
            "time_median_us": float(np.median(py)),
            "time_p99_us": float(np.percentile(py, 99)),
        }
    return {
        "distribution": dist.label,
        "solver": dist.solver,
        "formulation": dist.formulation,
        **{k: v for k, v in metrics.items() if not k.endswith("_diag")},
        "K_mech_error_pct": 100 * float(np.mean(K_mech_error)),
        **timing,
        "python_call_median_us": float(np.median(py)),
        "solver_statuses": ", ".join(f"{k}: {v}" for k, v in sorted(distribute.statuses.items())),
        "kept_previous": distribute.kept_previous,
    }


def closed_loop_study(
    params: ClosedLoopParams | None = None, time_c: bool = True
) -> ClosedLoopStudy:
    """Every distribution on ``params.plant``, and the cross-check of the first one on
    ``params.cross_check_plant``. ``time_c=False`` reports Python call times only (no C build:
    the fast tests)."""
    params = params or ClosedLoopParams()
    finger = finger_of(_Cascade.for_model(params.model))
    runs, rows = {}, []
    ready = [d for d in params.distributions if get_solver(d.solver).installed]
    for dist in ready:
        run, distribute = _run(params, finger, dist, params.plant)
        runs[dist.label] = run
        rows.append(_row(params, dist, run, distribute, time_c))
    cross: list[Row] = []
    if params.cross_check_plant is not None:
        first = ready[0]
        other, distribute = _run(params, finger, first, params.cross_check_plant)
        other_row = _row(params, first, other, distribute, time_c=False)
        for key, tol in params.tolerances.items():
            a, b = float(rows[0][key]), float(other_row[key])
            cross.append(
                {
                    "metric": key,
                    params.plant: a,
                    params.cross_check_plant: b,
                    "difference": a - b,
                    "tolerance": tol,
                    "within": abs(a - b) <= tol,
                }
            )
        traj = {
            "q (rad), max abs difference": float(np.abs(runs[first.label].q - other.q).max()),
            "f_true (N), max abs difference": float(np.abs(runs[first.label].f - other.f).max()),
        }
        for key, value in traj.items():
            cross.append(
                {
                    "metric": key,
                    params.plant: float("nan"),
                    params.cross_check_plant: float("nan"),
                    "difference": value,
                    "tolerance": float("nan"),
                    "within": "reported",
                }
            )
    env = {
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d"),
        "cpu": cpu_name(),
        "python": platform.python_version(),
        "mujoco": version("mujoco"),
        "casadi": version("casadi"),
    }
    skipped = [d.label for d in params.distributions if d not in ready]
    return ClosedLoopStudy(params, finger, runs, rows, cross, env, skipped)


def closed_loop_figures(study: ClosedLoopStudy) -> dict[str, Figure]:
    """The table as bars (one quantity per axis) and the runs over time."""
    model = planning_model(study.params.model, 0.0)
    return {
        "closed_loop": _table_figure(study, model),
        "closed_loop_runs": _runs_figure(study, model),
    }


def _table_figure(study: ClosedLoopStudy, model: HandModel) -> Figure:
    """The table's quantities as bars, one per axis, one bar per distribution (the solver
    time in orange where it is the Python call's, not C's)."""
    rows, labels = study.rows, [r["distribution"] for r in study.rows]
    y = np.arange(len(rows))
    panels = [
        ("torque_error_rms_mNm", "delivered torque error, RMS (mN m)", False),
        ("torque_error_max_mNm", "delivered torque error, max (mN m)", False),
        ("K_mech_error_pct", "tendon stiffness K_mech vs (8.2) target, mean error (%)", False),
        ("K_eff_measured_error_pct", "measured K_eff error, after the K_imp correction (%)", False),
        ("below_f_min_ms", "time with a true force below f_min (ms)", False),
        ("slack_events", "slack events (count)", False),
        ("peak_force_rate_N_per_s", "peak true force rate (N/s)", False),
        ("time_median_us", "solver time per tick, median (us, log)", True),
    ]
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 2.0 * len(panels) + 0.5), sharey=True)
    for ax, (key, title, log) in zip(axes, panels, strict=True):
        values = np.array([float(r[key]) for r in rows])
        colors = [
            "tab:blue" if r.get("time_per_tick") == "C" or key != "time_median_us" else "tab:orange"
            for r in rows
        ]
        ax.barh(y, values, color=colors)
        for yi, v in zip(y, values, strict=True):
            ax.text(v, yi, f" {v:.3g}", va="center", fontsize=7)
        if log:
            ax.set_xscale("log")
        elif values.max() == 0:
            ax.set_xlim(0, 1)
            ax.text(0.5, y.mean(), "all zero", ha="center", va="center", fontsize=8)
        ax.set_xlabel(title, fontsize=9)
        ax.set_yticks(y, labels, fontsize=8)
        ax.grid(axis="x", alpha=0.3)
    axes[-1].legend(
        handles=[
            Rectangle((0, 0), 1, 1, color="tab:blue", label="timed in C"),
            Rectangle((0, 0), 1, 1, color="tab:orange", label="Python call time"),
        ],
        fontsize=7,
        loc="upper left",
        bbox_to_anchor=(1.01, 1),
    )
    axes[0].invert_yaxis()
    fig.suptitle(
        f"Closed loop on {model.name}, plant: {study.params.plant}, "
        f"{study.params.loop.duration:g} s grasp and release, {study.params.stiffness} K_eff,des"
    )
    fig.tight_layout()
    return fig


def _runs_figure(study: ClosedLoopStudy, model: HandModel) -> Figure:
    """The runs over time: the load, the delivered torque error at the most loaded joint and
    the smallest true tendon force, one line per distribution."""
    fig2, axes2 = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    first = next(iter(study.runs.values()))
    axes2[0].plot(first.t, first.tau_ext, lw=1)
    axes2[0].set(ylabel="external torque (N m)", title="The load: grasp, hold, release, probe")
    for ax_line, j in zip(axes2[0].get_lines(), range(first.tau_ext.shape[1]), strict=True):
        ax_line.set_label(joint_label(model, j))
    legend_outside(axes2[0], "joint")
    j = int(np.argmax(np.abs(first.tau_ext).max(axis=0)))
    for label, run in study.runs.items():
        axes2[1].plot(run.t, 1e3 * (run.tau_des - run.tau)[:, j], lw=0.8, label=label)
        axes2[2].plot(run.t, run.f.min(axis=1), lw=0.8, label=label)
    axes2[1].set(
        ylabel="torque error (mN m)",
        title=f"Delivered torque error tau_des - P^T f_true, {joint_label(model, j)}",
    )
    legend_outside(axes2[1], "distribution")
    axes2[2].axhline(float(model.f_min.min()), color="k", ls="--", lw=0.8, label="f_min")
    axes2[2].set(
        ylabel="smallest true tendon force (N)", xlabel="time (s)", title="Smallest true force"
    )
    legend_outside(axes2[2], "distribution")
    for ax in axes2:
        ax.grid(alpha=0.3)
    fig2.tight_layout()
    return fig2


def joint_modes(
    M: FloatArray, K_mech: FloatArray, damping: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """(frequencies in Hz, damping ratios) of the joint modes of M q_dd + D q_d + K_mech q = 0,
    D = diag(``damping``), lowest first. On a plant at the start of a run (its M(q), K_mech of
    the true forces with the motors held, its joints' viscous damping), an undamped mode near
    the tendon force loops' bandwidth (omega / 2 pi of (10.9)) is one they cannot hold: the
    loops assume links that move slowly against their rate."""
    lam, V = scipy.linalg.eigh(K_mech, M)  # V^T M V = I
    omega = np.sqrt(np.maximum(lam, 0.0))
    zeta = np.einsum("ik,i,ik->k", V, damping, V) / (2.0 * np.where(omega > 0, omega, np.nan))
    return omega / (2.0 * np.pi), zeta


def _plant_damping(study: ClosedLoopStudy) -> FloatArray:
    if study.params.plant == "mujoco":
        from forcedist.control.mujoco_finger import joint_damping

        return joint_damping(study.finger)
    return np.asarray(study.finger.link_damping, dtype=float)


def _summary(study: ClosedLoopStudy) -> dict[str, Any]:
    p = study.params
    summary: dict[str, Any] = {
        **study.environment,
        "plant": f"{p.plant} (timestep {p.loop.control_period / p.loop.substeps:g} s), "
        f"control at {1 / p.loop.control_period:g} Hz",
        "force margin of the distribution (N)": p.force_margin,
        "time per tick": "C: the generated code's timing program (clock_gettime) on every "
        f"{p.c_timing_every}th request of the run, cold-started, {p.c_timing_repeats} repeats; "
        "Python call: the solver's call time in the loop, warm-started",
    }
    if study.not_installed:
        summary["not run (solver not installed)"] = ", ".join(study.not_installed)
    first = next(iter(study.runs.values()))
    hz, zeta = joint_modes(first.M[0], first.K_mech[0], _plant_damping(study))
    summary["tendon force loops' bandwidth omega / 2 pi (Hz)"] = p.loop.controller.omega / (
        2.0 * np.pi
    )
    summary["plant's joint modes at the start, motors held (Hz)"] = [float(v) for v in hz]
    summary["their damping ratios"] = [float(v) for v in zeta]
    if study.cross_check:
        ok = all(r["within"] is True for r in study.cross_check if r["within"] != "reported")
        summary[f"cross-check {p.plant} vs {p.cross_check_plant}"] = (
            "every metric within its tolerance" if ok else "OUTSIDE a tolerance (see the table)"
        )
    return summary


def best_stiffness_error(params: ClosedLoopParams) -> float:
    """||K_q(f*) - K_mech,des||_F / ||K_mech,des||_F (%) of IPOPT's forces f* at zero torque
    for the target of ``params``: how far the tendons' best stiffness is from the (8.2) target
    (zero where it is reachable)."""
    model = planning_model(params.model, params.force_margin)
    K_mech_des = params.target() * params.loop.eps
    result = make_solver("ipopt", model, formulation="7.6").run(
        Request(tau_des=np.zeros(model.n), K_des=K_mech_des)
    )
    K_q = model.evaluate(result.f)[2]
    return 100 * float(np.linalg.norm(K_q - K_mech_des) / np.linalg.norm(K_mech_des))


def run_closed_loop_simulation(out_dir: Path, params: ClosedLoopParams | None = None) -> list[Path]:
    """Run the closed-loop benchmark, on the reachable target of ``params`` and on the
    unreachable one, and write its report and figures to ``out_dir``."""
    params = params or ClosedLoopParams()
    study = closed_loop_study(params)
    unreachable = closed_loop_study(
        replace(params, stiffness="unreachable", cross_check_plant=None)
    )
    tables = {"Distributions in the closed loop": study.rows}
    if study.cross_check:
        tables[f"Cross-check: {study.rows[0]['distribution']} on both plants"] = study.cross_check
    tables["Distributions in the closed loop, unreachable K_eff,des"] = unreachable.rows
    summary = _summary(study)
    for scenario in (study, unreachable):
        p = scenario.params
        summary[f"K_eff,des {p.stiffness} (diagonal, N m/rad)"] = [
            float(v) for v in np.diag(p.target())
        ]
        summary[f"best K_q error at zero torque, {p.stiffness} target (IPOPT, %)"] = (
            best_stiffness_error(p)
        )
    figures = closed_loop_figures(study)
    figures |= {f"{k}_unreachable": v for k, v in closed_loop_figures(unreachable).items()}
    return write_report(
        out_dir,
        "closed-loop",
        "Closed loop: the distributions compared inside the cascade",
        study.params,
        tables,
        summary,
        figures,
    )


__all__ = [
    "ALGORITHM2_ITERATIONS",
    "GRASP_PROFILE",
    "GRASP_SHARE",
    "PROBE_DEFLECTION",
    "UNREACHABLE_FACTOR",
    "ClosedLoopParams",
    "ClosedLoopStudy",
    "Distribution",
    "GraspLoad",
    "best_stiffness_error",
    "closed_loop_figures",
    "closed_loop_study",
    "default_distributions",
    "joint_modes",
    "run_closed_loop_simulation",
]
