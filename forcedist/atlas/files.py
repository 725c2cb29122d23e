"""The atlas files: ranges.png, pairs.png, grid.png, atlas.md and atlas.json of one model."""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from forcedist.atlas.ranges import (
    Entry,
    EntryRange,
    achievable_samples,
    checked_torque,
    torque_grid,
)
from forcedist.model import HandModel
from forcedist.serialize import to_json
from forcedist.validate import real_array


def default_torque(model: HandModel, q: np.ndarray | None = None) -> np.ndarray:
    """The torque of mid-range forces, the atlas's default request torque."""
    return model.P(q).T @ (0.5 * (model.f_min + model.f_max))


def write_atlas(
    model: HandModel,
    out: Path,
    tau: np.ndarray | None = None,
    q: np.ndarray | None = None,
    pairs: Sequence[tuple[Entry, Entry]] | None = None,
    joints: tuple[int, int] = (0, 1),
    points: int = 9,
    samples: int = 2000,
) -> list[Path]:
    """Write ranges.png, pairs.png, grid.png, atlas.md and atlas.json into ``out``."""
    import matplotlib

    matplotlib.use("Agg")

    q = model.q_nominal if q is None else real_array(q, (model.n,), "q")
    tau = default_torque(model, q) if tau is None else np.asarray(tau, float)
    t = checked_torque(model, tau, q)
    ranges = [t.entry_range((j, j)) for j in range(model.n)]
    if pairs is None:
        pairs = [((j, j), (j + 1, j + 1)) for j in range(model.n - 1)]
    grid = torque_grid(model, joints, points, q)
    out.mkdir(parents=True, exist_ok=True)
    paths = [_ranges_figure(model, ranges, tau, out / "ranges.png")]
    _, KS = achievable_samples(model, tau, q, samples)
    paths.append(_pairs_figure(model, t.entry_range, KS, pairs, out / "pairs.png"))
    paths.append(_grid_figure(model, grid, joints, points, out / "grid.png"))
    data = {
        "model": model.name,
        "q": q.tolist(),
        "tau": tau.tolist(),
        "joints": list(model.joints),
        "ranges": [_range_json(r) for r in ranges],
        "uniform": to_json(t.uniform().__dict__),
        "grid_joints": [model.joints[j] for j in joints],
        "grid": grid,
    }
    paths.append(out / "atlas.json")
    paths[-1].write_text(json.dumps(to_json(data), indent=1, allow_nan=False) + "\n")
    paths.append(out / "atlas.md")
    paths[-1].write_text(_markdown(data))
    return paths


def _ranges_figure(model: HandModel, ranges: list[EntryRange], tau: np.ndarray, path: Path) -> Path:
    """ranges.png: the range of each diagonal stiffness at the torque ``tau``."""
    import matplotlib.pyplot as plt

    names = list(model.joints)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    x = np.arange(model.n)
    lows, highs = np.array([r.low for r in ranges]), np.array([r.high for r in ranges])
    ax.bar(x, highs - lows, bottom=lows, color="tab:blue", alpha=0.6)
    # joints numbered from 1 in every figure, as in the control figures
    ax.set_xticks(x, [f"K[{j + 1},{j + 1}]\n{j + 1} ({names[j]})" for j in range(model.n)])
    ax.set_ylabel("joint stiffness (Nm/rad)")
    torque = ", ".join(f"{v + 0.0:.3g}" for v in np.round(tau, 3))  # + 0.0: no "-0"
    ax.set_title(f"{model.name}: diagonal stiffness ranges\nat tau = ({torque}) Nm", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def _pairs_figure(
    model: HandModel,
    entry_range: Callable[[Entry], EntryRange],
    KS: np.ndarray,
    pairs: Sequence[tuple[Entry, Entry]],
    path: Path,
) -> Path:
    """pairs.png: the sampled achievable stiffness on pairs of entries, with their exact
    ranges dashed."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(pairs), figsize=(4 * len(pairs), 3.8), squeeze=False)
    for ax, (e1, e2) in zip(axes[0], pairs, strict=True):
        ax.scatter(KS[:, e1[0], e1[1]], KS[:, e2[0], e2[1]], s=3, alpha=0.4)
        for e, line in ((e1, ax.axvline), (e2, ax.axhline)):
            r = entry_range(e)
            for v in (r.low, r.high):
                line(v, color="k", lw=0.8, ls="--")
        ax.set_xlabel(f"K[{e1[0] + 1},{e1[1] + 1}] (Nm/rad)")
        ax.set_ylabel(f"K[{e2[0] + 1},{e2[1] + 1}] (Nm/rad)")
    fig.suptitle(f"{model.name}: achievable stiffness (samples; dashed: exact ranges)")
    fig.tight_layout()
    return _save(fig, path)


def _grid_figure(
    model: HandModel,
    grid: list[dict[str, Any]],
    joints: tuple[int, int],
    points: int,
    path: Path,
) -> Path:
    """grid.png: over the torque grid of two joints, the maximum uniform stiffness and the
    smallest stiffness range."""
    import matplotlib.pyplot as plt

    names = list(model.joints)
    ta = np.array([r["tau"][joints[0]] for r in grid]).reshape(points, points)
    tb = np.array([r["tau"][joints[1]] for r in grid]).reshape(points, points)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, key, title in (
        (axes[0], "uniform_max", "max uniform stiffness (Nm/rad)"),
        (axes[1], "span_min", "smallest stiffness range over joints (Nm/rad)"),
    ):
        Z = np.array([r[key] for r in grid], float).reshape(points, points)
        mesh = ax.pcolormesh(ta, tb, Z, shading="nearest")
        fig.colorbar(mesh, ax=ax)
        ax.set_xlabel(f"tau of joint {joints[0] + 1} ({names[joints[0]]}) (Nm)")
        ax.set_ylabel(f"tau of joint {joints[1] + 1} ({names[joints[1]]}) (Nm)")
        ax.set_title(title)
    fig.suptitle(f"{model.name}: torque grid (other torques 0; blank = infeasible)")
    fig.tight_layout()
    return _save(fig, path)


def _save(fig: Any, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=120, metadata={"Software": None})
    plt.close(fig)
    return path


def _range_json(r: EntryRange) -> dict[str, Any]:
    return {
        "entry": list(r.entry),
        "low": r.low,
        "high": r.high,
        "method_low": r.method_low,
        "method_high": r.method_high,
        "f_low": r.f_low.tolist(),
        "f_high": r.f_high.tolist(),
    }


def _markdown(d: dict[str, Any]) -> str:
    names, ga, gb = d["joints"], *d["grid_joints"]
    lines = [
        f"# Stiffness atlas: {d['model']}",
        "",
        f"q = {[round(x, 6) + 0.0 for x in d['q']]} rad, "
        f"tau = {[round(x, 6) + 0.0 for x in d['tau']]} Nm.",
        "",
        "## Diagonal stiffness ranges at tau",
        "",
        "| joint | min (Nm/rad) | max (Nm/rad) | min by | max by |",
        "|---|---|---|---|---|",
    ]
    for r in d["ranges"]:
        j = r["entry"][0]
        lines.append(
            f"| {names[j]} | {r['low']:.6g} | {r['high']:.6g} | {r['method_low']} "
            f"| {r['method_high']} |"
        )
    u = d["uniform"]
    lines += [
        "",
        f"Maximum uniform stiffness at tau: {u['value']:.6g} Nm/rad ({u['method']}).",
        "",
        f"## Torque grid over ({ga}, {gb}), other torques 0",
        "",
        f"| tau {ga} (Nm) | tau {gb} (Nm) | max uniform (Nm/rad) | smallest range (Nm/rad) | "
        + " | ".join(f"range {n}" for n in names)
        + " |",
        "|---|---|---|---|" + "---|" * len(names),
    ]
    ia, ib = names.index(ga), names.index(gb)
    for r in d["grid"]:
        tau = r["tau"]
        if not r["feasible"]:
            cells = ["infeasible", "", *[""] * len(names)]
        else:
            spans = [h - lo for lo, h in zip(r["low"], r["high"], strict=True)]
            cells = [
                f"{r['uniform_max']:.4g}",
                f"{r['span_min']:.4g}",
                *[f"{s:.4g}" for s in spans],
            ]
        lines.append(f"| {tau[ia]:.4g} | {tau[ib]:.4g} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


__all__ = [
    "default_torque",
    "write_atlas",
]
