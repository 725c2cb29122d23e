"""The report's figures (matplotlib; PNG without a timestamp). Every figure is saved and
closed, never shown, so no backend is forced: importing this module (``forcedist bench`` inside
a notebook) leaves the caller's backend, e.g. a notebook's inline figures, as it was."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import Normalize
from matplotlib.lines import Line2D

_META = {"Software": None}


def _label(solver: str, form: str) -> str:
    return f"{solver} ({form})"


def latency(
    rows: list[dict[str, Any]], budgets_us: dict[str, float], title: str, path: Path
) -> None:
    """Latency distribution per configuration (box: quartiles, whiskers: 1st-99th
    percentile, dots: beyond), with the budget lines."""
    groups: dict[tuple[str, str], list[float]] = {}
    for r in rows:
        groups.setdefault((r["solver"], r["formulation"]), []).append(r["solve_time_us"])
    keys = sorted(groups, key=lambda k: np.median(groups[k]), reverse=True)
    fig, ax = plt.subplots(figsize=(10, 0.35 * len(keys) + 1.6))
    ax.boxplot(
        [groups[k] for k in keys],
        orientation="horizontal",
        whis=(1, 99),
        flierprops={"markersize": 2},
        tick_labels=[_label(*k) for k in keys],
    )
    for (name, budget), style in zip(budgets_us.items(), ("--", ":", "-."), strict=False):
        ax.axvline(budget, color="crimson", linestyle=style, label=f"{name} budget ({budget:g} us)")
    ax.set_xscale("log")
    ax.set_xlabel("solve latency per Python call (us, log)")
    ax.set_title(title)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1), fontsize=8)  # outside the boxes
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata=_META)
    plt.close(fig)


def tradeoff(aggregates: list[dict[str, Any]], title: str, path: Path) -> None:
    """The trade-off, one point per configuration: median latency against the median excess
    of the (7.6) objective over the certified optimum (suboptimality); colour: success rate; a
    cross: success below 99% (the answer leaves the torque or the bounds, or the solver gave
    up). Points are numbered, the key is at the side. A suboptimality of at most 1e-12 (zero, or
    the optimum to round-off) is drawn on the dashed line at 1e-12, which says so."""
    pts = sorted(
        (s for s in aggregates if np.isfinite(s["subopt_median"])), key=lambda s: s["median_us"]
    )
    fig, ax = plt.subplots(figsize=(10, 5.5))
    handles = []
    floor = 1e-12
    at_floor = 0
    for i, s in enumerate(pts, start=1):
        ok = s["success_rate"] >= 0.99
        y = max(s["subopt_median"], floor)
        colour = plt.cm.viridis(s["success_rate"] if np.isfinite(s["success_rate"]) else 0.0)
        ax.scatter([s["median_us"]], [y], color=colour, marker="o" if ok else "x", s=40)
        # points on the floor line share a y: stack their numbers above and below it
        offset = (3, 3)
        if y == floor:
            offset = (
                (3, 4 + 8 * (at_floor % 3)) if at_floor % 2 == 0 else (3, -10 - 8 * (at_floor % 3))
            )
            at_floor += 1
        ax.annotate(
            str(i), (s["median_us"], y), fontsize=7, xytext=offset, textcoords="offset points"
        )
        handles.append(
            Line2D([], [], linestyle="", label=f"{i}  {_label(s['solver'], s['formulation'])}")
        )
    sm = plt.cm.ScalarMappable(cmap="viridis", norm=Normalize(0.0, 1.0))
    fig.colorbar(sm, ax=ax, label="success rate", pad=0.01)
    ax.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(1.12, 1.0),
        fontsize=7,
        handlelength=0,
        frameon=False,
    )
    ax.axhline(floor, color="0.4", ls="--", lw=0.8)
    ax.annotate(
        "<= 1e-12 (at the optimum) drawn here",
        (0.01, floor),
        xycoords=("axes fraction", "data"),
        xytext=(0, -12),
        textcoords="offset points",
        fontsize=7,
        color="0.3",
    )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("median solve latency per Python call (us, log)")
    ax.set_ylabel("median suboptimality (J - J*) / J* of (7.6) (log)")
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata=_META)
    plt.close(fig)


def convergence(conv: dict[str, Any], title: str, path: Path) -> None:
    """Algorithm 2: relative gap to the (7.7) optimum against iterations, for the printed,
    errata and corrected variants (one thin line per request, the median thick). Gaps at or
    below 1e-16 (the optimum to round-off) are drawn on the dashed line at 1e-16."""
    floor = 1e-16
    fig, ax = plt.subplots(figsize=(9, 5))
    k = np.asarray(conv["checkpoints"])
    order = {"printed": 0, "errata": 1, "corrected": 2}
    items = sorted(conv["gaps"].items(), key=lambda kv: order.get(kv[0], 3))
    for (variant, gaps), color in zip(items, ("C0", "C2", "C1"), strict=False):
        G = np.maximum(np.asarray(gaps, float), floor)
        for g in G:
            ax.plot(k, g, color=color, alpha=0.15, linewidth=0.6)
        ax.plot(k, np.median(G, axis=0), color=color, linewidth=2, label=f"{variant} (median)")
    ax.axhline(floor, color="k", ls="--", lw=0.8, label="gap <= 1e-16 drawn here")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("iteration (count, log)")
    ax.set_ylabel("relative gap (C_best - C*) / |C*| of (7.7) (log)")
    ax.set_title(title)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1))
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata=_META)
    plt.close(fig)


def forces(
    series: dict[str, list[dict[str, Any]]],
    rate_hz: float,
    f_min: np.ndarray,
    f_max: np.ndarray,
    title: str,
    path: Path,
    tendons: tuple[str, ...] = (),
) -> None:
    """Tendon forces over time, one panel per configuration, with the force limits and a key
    of the tendons (``tendons``: their names, t1..tm when empty)."""
    fig, axes = plt.subplots(len(series), 1, figsize=(9, 2.6 * len(series) + 0.6), squeeze=False)
    for ax, (label, rows) in zip(axes[:, 0], series.items(), strict=True):
        t = np.array([r["index"] for r in rows]) / rate_hz
        F = np.array([r["f"] for r in rows])
        for i in range(F.shape[1]):
            ax.plot(t, F[:, i], linewidth=1, label=tendons[i] if tendons else f"t{i + 1}")
        ax.axhline(float(np.min(f_min)), color="k", linestyle=":", linewidth=0.8, label="f_min")
        ax.axhline(float(np.max(f_max)), color="k", linestyle="--", linewidth=0.8, label="f_max")
        ax.set_ylabel("tendon force (N)")
        ax.set_title(label, fontsize=9)
    axes[0, 0].legend(
        title="tendon", fontsize=7, title_fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1)
    )
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata=_META)
    plt.close(fig)


__all__ = [
    "convergence",
    "forces",
    "latency",
    "tradeoff",
]
