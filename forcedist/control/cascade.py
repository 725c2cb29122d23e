"""The whole chain on the finger at 1 kHz: user K_eff,des -> (8.2) K_mech,des -> force
distribution (a registered solver of the library) -> one tendon force controller (10.2) per
tendon -> tendons and links under an external torque, with the K_imp correction of (8.1).

The built-in 4-joint index finger by default; any model with :meth:`CascadeParams.for_model`
(``forcedist simulate cascade --model M``): targets and disturbance scaled to it, the loops
holding it at its :func:`posture`, and as the plant its own MJCF file where it has one."""

from __future__ import annotations

import functools
from collections import Counter
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from forcedist.control.finger import Finger
from forcedist.control.loop import Disturbance, LoopRun, LoopSettings, simulate_loop
from forcedist.control.loop_metrics import loop_metrics, measured_stiffness
from forcedist.control.plant import FloatArray, TendonSpring
from forcedist.control.report import Row, joint_label, legend_outside, plt, write_report
from forcedist.control.stiffness import ImpedanceGuard
from forcedist.control.tendon import TendonPlant
from forcedist.errors import UnknownNameError, UsageError
from forcedist.model import HandModel
from forcedist.models import get_model
from forcedist.problem import Request
from forcedist.solve import BoundSolver, make_solver
from forcedist.solvers import available
from forcedist.springs import QuadraticSpring


@dataclass(frozen=True)
class CascadeParams:
    """The cascade runs. ``solvers`` is a preference list: the first registered one is used (the
    real-time solver once it exists, IPOPT before). Targets: a soft one that the finger's
    tendons can carry in series (K_mech - K_eff,des stays positive definite) and a stiffer one
    that they cannot at low force, where the guard must act."""

    model: str = "awiwi-index"
    solvers: tuple[str, ...] = ("realtime", "ipopt")
    formulation: str = "7.6"
    targets: dict[str, tuple[float, ...]] = field(
        default_factory=lambda: {"soft": (0.3, 0.6, 0.3, 0.1), "stiff": (0.5, 1.0, 0.5, 0.15)}
    )  # diagonal K_eff,des per target, N m/rad
    link_inertia: tuple[float, ...] = (5.0e-4, 5.0e-4, 3.0e-4, 2.0e-4)  # kg m^2
    link_damping: tuple[float, ...] = (0.05, 0.05, 0.03, 0.02)  # N m s/rad
    # one frequency per joint, so that the stiffness fit of the metrics sees every joint apart
    disturbance: Disturbance = field(
        default_factory=lambda: Disturbance(
            amplitude=(0.06, 0.12, 0.06, 0.02),
            frequency=(0.7, 1.0, 1.3, 1.7),
            phase=(0.0, np.pi / 2, np.pi, 3 * np.pi / 2),
            start=0.1,
        )
    )
    #: N: the distribution plans within [f_min + margin, f_max - margin], so that the true
    #: forces, which follow the planned ones within the tendon loops' tracking error (0.11 N
    #: below f_min at the worst sample without the margin, measured), stay within the limits
    force_margin: float = 0.25
    # k_max is a stability bound here too: the loop tau_des -> forces -> elongation -> q_m has
    # gain K_mech^-1 K_imp; with k_max = 5 N m/rad the stiff run already oscillates, and with
    # the tendon loops tracking closely (f_dot_des fed) a gain of 4 does: the guard caps it at 3
    loop: LoopSettings = field(
        default_factory=lambda: LoopSettings(
            duration=3.0, guard=ImpedanceGuard(k_min=0.05, k_max=2.0, loop_gain_max=3.0)
        )
    )

    @classmethod
    def for_model(cls, name: str) -> CascadeParams:
        """The runs on the model ``name``: the built-in index finger's parameters as they are;
        for another model, targets and disturbance scaled to it (:func:`scaled_targets`) and
        the MuJoCo plant of its own MJCF file when it has one."""
        params = cls(model=name)
        model = get_model(name)
        if name == cls.model:
            return params
        soft = scaled_targets(model, params.force_margin)
        n = model.n
        return replace(
            params,
            targets={"soft": _floats(soft), "stiff": _floats(STIFF_OVER_SOFT * soft)},
            link_inertia=per_joint(params.link_inertia, n),
            link_damping=per_joint(params.link_damping, n),
            disturbance=Disturbance(
                amplitude=_floats(DEFLECTION * soft),
                frequency=_floats(0.7 + 0.3 * np.arange(n)),
                phase=_floats(0.5 * np.pi * np.arange(n)),
                start=params.disturbance.start,
            ),
            loop=replace(params.loop, plant="mujoco" if model.mjcf else params.loop.plant),
        )


#: on a model other than the built-in index finger: the soft target is this share of the joint
#: stiffness (diagonal) that every tendon at its lowest planned force gives through (8.2), so
#: that the tendons carry it in series; the stiff one is STIFF_OVER_SOFT times it, and the
#: disturbance deflects each joint by about DEFLECTION rad against the soft target (the
#: built-in finger's ratios: 0.1-0.35, 1.5-1.7 and 0.2 rad)
SOFT_SHARE, STIFF_OVER_SOFT, DEFLECTION = 0.25, 1.6, 0.2


def scaled_targets(model: HandModel, margin: float) -> FloatArray:
    """The soft diagonal target (N m/rad) of a model: SOFT_SHARE of diag(K_q(f_min + margin))
    at the model's posture, divided by the eps of (8.2)."""
    planning = planning_model(model, margin)
    K_q = planning.evaluate(planning.f_min)[2]
    return SOFT_SHARE * np.diag(K_q) / LoopSettings.eps


def _floats(values: FloatArray) -> tuple[float, ...]:
    return tuple(map(float, values))


def per_joint(values: tuple[float, ...], n: int) -> tuple[float, ...]:
    """The built-in finger's per-joint ``values`` for a model of ``n`` joints: the first n, the
    last one repeated where the model has more joints."""
    return tuple(values[:n]) + (values[-1],) * max(0, n - len(values))


class SolverDistribution:
    """The library's solver as the loop's distribution; it keeps each request's outcome.

    A result whose forces are not finite is not applied: the previous forces are kept (and
    counted), so one numerical failure does not end the run.
    """

    def __init__(self, solver: BoundSolver) -> None:
        self.solver = solver
        self.statuses: Counter[str] = Counter()
        self.kept_previous = 0
        self.requests: list[Request] = []
        self.solve_times_us: list[float] = []  # the solver's own call time, per tick

    def __call__(
        self, tau_des: FloatArray, K_des: FloatArray, warm: FloatArray | None
    ) -> FloatArray:
        request = Request(tau_des=tau_des, K_des=K_des)
        result = self.solver.run(request, warm_start=warm)
        self.requests.append(request)
        self.solve_times_us.append(result.solve_time_us)
        self.statuses[str(result.status)] += 1
        if not np.all(np.isfinite(result.f)):
            if warm is None:
                raise RuntimeError(f"the distribution failed on the first request: {result.error}")
            self.kept_previous += 1
            return warm
        return result.f


def posture(model: HandModel) -> FloatArray:
    """The joint position the loops hold (their q = 0): the middle of each joint's range where
    the model file limits it (away from the limits the plant enforces), else ``q_nominal``."""
    if model.q_range is None:
        return np.asarray(model.q_nominal, dtype=float)
    middle = np.mean(model.q_range, axis=1)
    return np.where(np.isfinite(middle), middle, model.q_nominal)


def planning_model(name: str | HandModel, margin: float) -> HandModel:
    """The model ``name`` with its force limits moved inwards by ``margin`` (N), at its
    :func:`posture`: what the distribution plans with."""
    return _planning(get_model(name) if isinstance(name, str) else name, float(margin))


# one planning model per (model, margin): its numeric functions and its coupling at the posture
# are built once (a wrapped hand's take seconds), not at every call of a study
@functools.lru_cache(maxsize=16)
def _planning(model: HandModel, margin: float) -> HandModel:
    if not 0.0 <= 2 * margin < float(np.min(model.f_max - model.f_min)):
        raise UsageError(f"force_margin = {margin} N leaves no force range on {model.name}")
    return replace(
        model, f_min=model.f_min + margin, f_max=model.f_max - margin, q_nominal=posture(model)
    )


def choose_solver(params: CascadeParams) -> BoundSolver:
    """The first of ``params.solvers`` registered (by name or alias), built for the model with
    the force margin."""
    model = planning_model(params.model, params.force_margin)
    for name in params.solvers:
        try:
            return make_solver(name, model, formulation=params.formulation)
        except UnknownNameError:
            continue
    raise UsageError(
        f"none of the solvers {list(params.solvers)} is registered; known: {available()}"
    )


def finger_of(params: CascadeParams) -> Finger:
    """The plant of ``params.model``: its coupling at its :func:`posture`, its spring, the
    chapter 10 tendon drives, and its MJCF file when it has one."""
    model = get_model(params.model)
    spring = model.springs[0]
    if any(s != spring for s in model.springs) or not isinstance(spring, QuadraticSpring):
        raise UsageError(
            f"the cascade plant needs one quadratic spring for every tendon of {model.name}"
        )
    q = posture(model)
    for what, values in (
        ("link_inertia", params.link_inertia),
        ("link_damping", params.link_damping),
    ):
        if len(values) != model.n:
            raise UsageError(
                f"{what}: {len(values)} values for the {model.n} joints of {model.name}"
            )
    P, spring_law = model.P(q), TendonSpring(spring.k0, spring.c)
    geometric = ()
    if not model.constant_coupling:
        # K_q(e_i) less its elastic part: the derivative term of a unit force on tendon i
        unit = np.eye(model.m)
        geometric = tuple(
            tuple(
                map(_floats, model.evaluate(e, q)[2] - P.T @ (spring_law.stiffness(e)[:, None] * P))
            )
            for e in unit
        )
    return Finger(
        coupling=tuple(map(tuple, P)),
        link_inertia=params.link_inertia,
        link_damping=params.link_damping,
        tendon=TendonPlant(spring=spring_law),
        joints=model.joints,
        tendons=model.tendons,
        mjcf=model.mjcf,
        posture=_floats(q),
        geometric=geometric,
    )


@dataclass
class CascadeStudy:
    params: CascadeParams
    solver: str
    runs: dict[str, LoopRun]
    rows: list[Row]


def _metrics(
    name: str,
    run: LoopRun,
    params: CascadeParams,
    target: FloatArray,
    dist: SolverDistribution,
    correction: bool,
) -> Row:
    model = get_model(params.model)
    dev = run.stiffness_deviation(target)
    k_imp_eigs = np.linalg.eigvalsh(run.K_imp)
    delivered = loop_metrics(
        run,
        target,
        float(model.f_min.min()),
        float(model.f_max.max()),
        params.disturbance.start,
    )
    return {
        "run": name,
        "correction": "on" if correction else "off",
        **{k: v for k, v in delivered.items() if not k.endswith("_diag")},
        "K_eff_dev_max_pct": 100 * float(dev.max()),
        "K_eff_dev_rms_pct": 100 * float(np.sqrt(np.mean(dev**2))),
        "guard_active_pct": 100 * float(run.projected.mean()),
        "K_imp_eig_min": float(k_imp_eigs.min()),
        "K_imp_eig_max": float(k_imp_eigs.max()),
        "solver_statuses": ", ".join(f"{k}: {v}" for k, v in sorted(dist.statuses.items())),
        "kept_previous": dist.kept_previous,
    }


def cascade_study(params: CascadeParams | None = None) -> CascadeStudy:
    """The soft target with and without the correction, and the stiff target with it."""
    params = params or CascadeParams()
    finger = finger_of(params)
    cases = [("soft", True), ("soft", False), ("stiff", True)]
    runs, rows, solver_name = {}, [], ""
    for target_name, correction in cases:
        solver = choose_solver(params)  # a fresh solver per run: no state carried across runs
        solver_name = solver.name
        dist = SolverDistribution(solver)
        target = np.diag(params.targets[target_name])
        name = f"{target_name}, correction {'on' if correction else 'off'}"
        runs[name] = simulate_loop(
            finger, params.loop, dist, target, params.disturbance, correction
        )
        rows.append(_metrics(name, runs[name], params, target, dist, correction))
    return CascadeStudy(params, solver_name, runs, rows)


def cascade_figures(study: CascadeStudy) -> dict[str, Figure]:
    """Joint torque error, tendon forces and effective stiffness over time (soft target)."""
    params = study.params
    main = study.runs["soft, correction on"]
    model = get_model(params.model)
    target = np.diag(params.targets["soft"])
    fig, axes = plt.subplots(4, 1, figsize=(10, 12), sharex=True)
    err = main.tau_des - main.tau
    for j in range(err.shape[1]):
        axes[0].plot(main.t, 1e3 * err[:, j], lw=0.8, label=joint_label(model, j))
    axes[0].set(
        ylabel="torque error (mN m)",
        title="Delivered torque: tau_des - P^T f_true, soft target, correction on",
    )
    legend_outside(axes[0], "joint")
    for i in range(main.f.shape[1]):
        (line,) = axes[1].plot(main.t, main.f[:, i], lw=0.9, label=model.tendons[i])
        axes[1].plot(main.t, main.f_des[:, i], ":", color=line.get_color(), lw=0.9)
    axes[1].axhline(float(model.f_min.min()), color="k", ls="--", lw=0.8, label="f_min")
    axes[1].set(
        ylabel="tendon force (N)",
        title="True tendon forces (solid) and the distribution's output (dotted)",
    )
    legend_outside(axes[1], "tendon")
    K_fit = measured_stiffness(main, params.disturbance.start)
    for j in range(target.shape[0]):
        ref = target[j, j]
        (line,) = axes[2].plot(
            main.t, 100 * (main.K_eff[:, j, j] / ref - 1), lw=1, label=f"{joint_label(model, j)}"
        )
        axes[2].axhline(100 * (K_fit[j, j] / ref - 1), color=line.get_color(), ls="--", lw=1)
    axes[2].axhline(0.0, color="k", lw=0.6)
    axes[2].set(
        ylabel="K_eff[j,j] / K_eff,des[j,j] - 1 (%)",
        title="K_eff diagonal: (8.1) over time (solid), measured by the deflection fit (dashed)",
    )
    legend_outside(axes[2], "joint")
    for name, run in study.runs.items():
        K_des = np.diag(params.targets[name.split(",")[0]])
        axes[3].plot(run.t, 100 * run.stiffness_deviation(K_des), lw=1, label=name)
    axes[3].set(
        ylabel="||K_eff - K_eff,des||_F / ||K_eff,des||_F (%)",
        xlabel="time (s)",
        title=f"Deviation of K_eff (8.1) from its target (distribution: {study.solver})",
    )
    legend_outside(axes[3], "run")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return {"cascade": fig}


def run_cascade_simulation(out_dir: Path, params: CascadeParams | None = None) -> list[Path]:
    """Run the cascade and write its metrics and figures to ``out_dir``."""
    study = cascade_study(params)
    summary = {"distribution solver": study.solver, "formulation": study.params.formulation}
    return write_report(
        out_dir,
        "cascade",
        "The cascade around the distribution (chapters 8-10)",
        study.params,
        {"Runs": study.rows},
        summary,
        cascade_figures(study),
    )


__all__ = [
    "DEFLECTION",
    "SOFT_SHARE",
    "STIFF_OVER_SOFT",
    "CascadeParams",
    "CascadeStudy",
    "SolverDistribution",
    "cascade_figures",
    "cascade_study",
    "choose_solver",
    "finger_of",
    "per_joint",
    "planning_model",
    "posture",
    "run_cascade_simulation",
    "scaled_targets",
]
