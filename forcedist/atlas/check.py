"""``forcedist models --check``: what a user needs to know about a hand model before solving
(here, beside the atlas it reuses).

- the rank and condition number of P(q) at q_nominal and over sampled joint positions (the
  model's joint ranges when its file gives them, else q_nominal +- ``SPAN`` rad), hence the
  kernel dimension m - rank: the internal forces that set the stiffness;
- the torque-free pretension with the largest margin to the force limits (an LP):
  max s s.t. P^T f = 0, f_min + s <= f <= f_max - s. With s < 0 no force inside the box makes
  zero torque: the hand cannot be held still, let alone stiffened;
- the achievable torque box: per joint, the least and greatest torque with every other joint
  torque zero (two LPs each, :func:`forcedist.atlas.torque_extent`);
- the range of each diagonal joint stiffness at zero torque
  (:func:`forcedist.atlas.stiffness_ranges`);
- the spring laws' k_t(f) over the force range (a PNG);
- warnings for what makes solvers struggle: a nearly rank-deficient P (condition number above
  ``COND_WARN``), a stiffness law that falls somewhere in [f_min, f_max] (non-monotone), a
  law whose calibrated range does not cover the limits (the continuation is used), limits that
  leave little room (margin below ``ROOM_WARN`` of the half-range), a joint whose stiffness
  cannot be changed at zero torque.

``fatal`` lists the reasons the model cannot work (rank below n somewhere in the sampled range,
no torque-free pretension, a joint that cannot carry torque alone); the command exits 2 then.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np
from scipy.optimize import linprog

from forcedist.atlas.ranges import stiffness_ranges, too_many_vertices, torque_extent
from forcedist.backend import CASADI
from forcedist.errors import FieldError
from forcedist.model import NO_INTERNAL_FORCES, HandModel
from forcedist.springs import PiecewiseSpring

#: a condition number of P above this is "nearly rank-deficient"
COND_WARN = 1.0e3
#: a rank below n counts where the smallest singular value is below this times the largest
RANK_TOL = 1.0e-9
#: warn when the pretension's margin is below this share of the smallest half-range
ROOM_WARN = 0.05
#: sampled joint positions (besides q_nominal), and the half-width (rad) without joint ranges
SAMPLES, SPAN = 200, 0.5


@dataclass
class CheckReport:
    model: str
    n: int
    m: int
    rank_nominal: int
    rank_min: int
    rank_min_q: list[float]
    cond_nominal: float
    cond_max: float
    kernel_dim: int
    pretension: list[float] | None
    pretension_margin: float
    torque_box: list[tuple[float, float]]
    stiffness_ranges: list[tuple[float, float]] | None
    warnings: list[str] = field(default_factory=list)
    fatal: list[str] = field(default_factory=list)

    def lines(self, joints: tuple[str, ...]) -> list[str]:
        """The report as text lines."""
        out = [
            f"{self.model}: {self.n} joints, {self.m} tendons",
            f"  rank of P: {self.rank_nominal} at q_nominal, at least {self.rank_min} over the "
            f"sampled positions; kernel dimension {self.kernel_dim}",
            f"  condition number of P: {self.cond_nominal:.3g} at q_nominal, at most "
            f"{self.cond_max:.3g} over the sampled positions",
        ]
        if self.pretension is None:
            out.append("  torque-free pretension: none inside the force limits")
        else:
            forces = ", ".join(f"{f:.4g}" for f in self.pretension)
            out.append(
                f"  torque-free pretension: [{forces}] N, margin {self.pretension_margin:.4g} N "
                "to the limits"
            )
        for j, (lo, hi) in enumerate(self.torque_box):
            out.append(f"  torque box {joints[j]}: [{lo:.4g}, {hi:.4g}] Nm (others at zero)")
        for j, (lo, hi) in enumerate(self.stiffness_ranges or []):
            out.append(f"  stiffness K[{joints[j]}] at zero torque: [{lo:.4g}, {hi:.4g}] Nm/rad")
        out += [f"  warning: {w}" for w in self.warnings]
        out += [f"  cannot work: {f}" for f in self.fatal]
        return out


def sample_positions(model: HandModel, count: int = SAMPLES, seed: int = 0) -> np.ndarray:
    """q_nominal and ``count`` uniform samples of the joint ranges (q_nominal +- SPAN where the
    model has none); q_nominal alone for a constant coupling."""
    if model.constant_coupling:
        return model.q_nominal[None, :]
    lo, hi = model.q_nominal - SPAN, model.q_nominal + SPAN
    if model.q_range is not None:
        limited = np.isfinite(model.q_range).all(axis=1)
        lo = np.where(limited, model.q_range[:, 0], lo)
        hi = np.where(limited, model.q_range[:, 1], hi)
    rng = np.random.default_rng(seed)
    return np.vstack([model.q_nominal, rng.uniform(lo, hi, size=(count, model.n))])


def _rank_and_cond(P: np.ndarray) -> tuple[int, float]:
    s = np.linalg.svd(P, compute_uv=False)
    rank = int(np.sum(s > RANK_TOL * s[0])) if s[0] > 0 else 0
    return rank, float(s[0] / s[-1]) if s[-1] > 0 else np.inf


def pretension(model: HandModel, q: np.ndarray) -> tuple[np.ndarray | None, float]:
    """(f, s): the torque-free forces with the largest margin s to the limits; f is None when
    none exists inside the limits (s < 0 or the LP infeasible)."""
    P = model.P(q)
    m = model.m
    c = np.zeros(m + 1)
    c[-1] = -1.0
    # f - s >= f_min, f + s <= f_max
    A_ub = np.block([[-np.eye(m), np.ones((m, 1))], [np.eye(m), np.ones((m, 1))]])
    b_ub = np.concatenate([-model.f_min, model.f_max])
    A_eq = np.hstack([P.T, np.zeros((model.n, 1))])
    res = linprog(
        c,
        A_ub=A_ub,
        b_ub=b_ub,
        A_eq=A_eq,
        b_eq=np.zeros(model.n),
        bounds=[(None, None)] * (m + 1),
        method="highs",
    )
    if res.status != 0:
        return None, -np.inf
    s = float(res.x[-1])
    return (res.x[:m] if s >= 0 else None), s


def _law_curves(model: HandModel, points: int = 400) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(f, k_t, dk_t/df) per tendon over [f_min - 10%, f_max + 10%] (m x points each)."""
    x = ca.SX.sym("f")
    curves = []
    for law in model.springs:
        k = law.stiffness(CASADI, x)
        curves.append(ca.Function("k", [x], [k, ca.gradient(k, x)]).map(points))
    width = model.f_max - model.f_min
    s = np.linspace(-0.1, 1.1, points)
    F = model.f_min[:, None] + s[None, :] * width[:, None]
    K, dK = np.empty_like(F), np.empty_like(F)
    for i, fn in enumerate(curves):
        k, dk = fn(F[i][None, :])
        K[i], dK[i] = np.asarray(k).ravel(), np.asarray(dk).ravel()
    return F, K, dK


def check_model(model: HandModel, png: Path | None = None) -> CheckReport:
    """The checks of the module docstring; ``png``: where to draw the k_t(f) curves."""
    n, m = model.n, model.m
    warnings: list[str] = []
    fatal: list[str] = []
    qs = sample_positions(model)
    ranks, conds = zip(*(_rank_and_cond(model.P(q)) for q in qs), strict=True)
    worst, cond_max = _check_rank(model, qs, ranks, conds, warnings, fatal)
    kernel = m - ranks[0]
    if kernel == 0:
        fatal.append(NO_INTERNAL_FORCES)
    f_pre, margin = _check_pretension(model, warnings, fatal)
    box = _torque_box(model, fatal)
    ranges = _stiffness_ranges(model, warnings, fatal)
    F, K, dK = _law_curves(model)
    _check_laws(model, F, K, dK, warnings)
    if png is not None:
        _plot(model, F, K, png)
    return CheckReport(
        model=model.name,
        n=n,
        m=m,
        rank_nominal=int(ranks[0]),
        rank_min=int(ranks[worst]),
        rank_min_q=qs[worst].tolist(),
        cond_nominal=float(conds[0]),
        cond_max=cond_max,
        kernel_dim=kernel,
        pretension=None if f_pre is None else f_pre.tolist(),
        pretension_margin=margin,
        torque_box=box,
        stiffness_ranges=ranges,
        warnings=warnings,
        fatal=fatal,
    )


def _check_rank(
    model: HandModel,
    qs: np.ndarray,
    ranks: Sequence[int],
    conds: Sequence[float],
    warnings: list[str],
    fatal: list[str],
) -> tuple[int, float]:
    """Rank of P over the sampled positions, and its condition number where it has full rank;
    the index of the position of least rank and the largest condition number."""
    n = model.n
    worst = int(np.argmin(ranks))
    if ranks[worst] < n:
        where = "q_nominal" if worst == 0 else f"q = {np.round(qs[worst], 4).tolist()}"
        fatal.append(
            f"P has rank {ranks[worst]} < {n} joints at {where}: some joint torque cannot be "
            "produced there"
        )
    cond_max = float(np.max(conds))
    if ranks[worst] == n and cond_max > COND_WARN:
        at = np.round(qs[int(np.argmax(conds))], 4).tolist()
        warnings.append(
            f"P is nearly rank-deficient (condition number {cond_max:.3g} at q = {at}): "
            "large forces for small torques, slow convergence"
        )
    return worst, cond_max


def _check_pretension(
    model: HandModel, warnings: list[str], fatal: list[str]
) -> tuple[np.ndarray | None, float]:
    """The best torque-free pretension at q_nominal and its margin to the limits."""
    f_pre, margin = pretension(model, model.q_nominal)
    if f_pre is None:
        fatal.append(
            "no torque-free pretension inside the force limits (max margin "
            f"{margin:.4g} N): the hand cannot hold zero torque, let alone be stiffened"
        )
    elif margin < ROOM_WARN * 0.5 * float(np.min(model.f_max - model.f_min)):
        warnings.append(
            f"the force limits leave little room: the best torque-free pretension is only "
            f"{margin:.4g} N from a limit"
        )
    return f_pre, margin


def _torque_box(model: HandModel, fatal: list[str]) -> list[tuple[float, float]]:
    """The torque range of each joint alone (NaN where it cannot carry torque alone)."""
    box: list[tuple[float, float]] = []
    for j in range(model.n):
        try:
            box.append(torque_extent(model, j))
        except FieldError:
            box.append((np.nan, np.nan))
            fatal.append(f"joint {model.joints[j]} cannot carry torque alone")
    return box


def _stiffness_ranges(
    model: HandModel, warnings: list[str], fatal: list[str]
) -> list[tuple[float, float]] | None:
    """The range of each diagonal stiffness at zero torque (None when it is not computed: a
    fatal finding, or too many vertices)."""
    too_many = too_many_vertices(model.m, model.n)
    if too_many is not None:
        warnings.append(f"no stiffness ranges at zero torque: {too_many}")
        return None
    if fatal:
        return None
    ranges = [(r.low, r.high) for r in stiffness_ranges(model, np.zeros(model.n))]
    for j, (lo, hi) in enumerate(ranges):
        if hi - lo <= 1e-6 * max(abs(hi), 1e-12):
            warnings.append(f"the stiffness of {model.joints[j]} cannot be changed at zero torque")
    return ranges


def _check_laws(
    model: HandModel, F: np.ndarray, K: np.ndarray, dK: np.ndarray, warnings: list[str]
) -> None:
    """Each spring law: k_t(f) monotone in [f_min, f_max], and a calibration table that
    covers it."""
    inside = (model.f_min[:, None] <= F) & (model.f_max[:, None] >= F)
    for i, law in enumerate(model.springs):
        name = model.tendons[i]
        if np.any(dK[i][inside[i]] < -1e-9 * np.abs(K[i]).max()):
            warnings.append(
                f"the stiffness law of {name} falls somewhere in [f_min, f_max] (non-monotone "
                "k_t): the stiffness objective is not convex in the forces"
            )
        if isinstance(law, PiecewiseSpring) and (
            law.breaks[0] > model.f_min[i] or law.breaks[-1] < model.f_max[i]
        ):
            warnings.append(
                f"the spring law of {name} is calibrated on [{law.breaks[0]:.4g}, "
                f"{law.breaks[-1]:.4g}] N, not all of [{model.f_min[i]:.4g}, "
                f"{model.f_max[i]:.4g}] N: the continuation is used outside"
            )


def _plot(model: HandModel, F: np.ndarray, K: np.ndarray, png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for i, name in enumerate(model.tendons):
        ax.plot(F[i], K[i] / 1e3, label=name)
    for v in {*model.f_min.tolist(), *model.f_max.tolist()}:
        ax.axvline(v, color="0.6", lw=0.8, ls="--")
    ax.set_xlabel("tendon force f (N)")
    ax.set_ylabel("k_t(f) (kN/m)")
    ax.set_title(f"{model.name}: spring stiffness laws (dashed: force limits)")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=120)
    plt.close(fig)


__all__ = [
    "COND_WARN",
    "RANK_TOL",
    "ROOM_WARN",
    "SAMPLES",
    "SPAN",
    "CheckReport",
    "check_model",
    "pretension",
    "sample_positions",
]
