"""Writing a simulation's outputs: metrics as JSON and Markdown, figures as PNG; and the
labelling every simulation figure shares (joints numbered from 1, legends outside the data).

Importing this module does not choose a matplotlib backend (a notebook keeps its inline one);
``forcedist simulate`` selects the file-only Agg backend before it loads the simulations.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from forcedist.model import HandModel
from forcedist.serialize import to_json

Row = Mapping[str, Any]


def joint_label(model: HandModel, j: int) -> str:
    """Joint ``j`` (0-based index) as every figure names it: 1-based number and name."""
    return f"joint {j + 1} ({model.joints[j]})"


def legend_outside(ax: Axes, title: str | None = None) -> None:
    """The legend to the right of the axes, outside the data."""
    ax.legend(title=title, fontsize=7, title_fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1))


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return "n/a" if not math.isfinite(value) else f"{value:.4g}"
    return str(value)


def markdown_table(rows: Sequence[Row]) -> str:
    """A Markdown table with the keys of the first row as columns."""
    columns = list(rows[0])
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_cell(row[c]) for c in columns) + " |" for row in rows]
    return "\n".join(lines)


def write_report(
    out_dir: Path,
    name: str,
    title: str,
    params: Any,
    tables: Mapping[str, Sequence[Row]],
    summary: Mapping[str, Any],
    figures: Mapping[str, Figure],
) -> list[Path]:
    """Write ``metrics.json``, ``metrics.md`` and one PNG per figure into ``out_dir``.

    Existing files of the same names are overwritten; nothing else in ``out_dir`` is touched.
    Returns the paths written.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    payload = {"simulation": name, "summary": summary, "tables": tables, "parameters": params}
    path = out_dir / "metrics.json"
    path.write_text(json.dumps(to_json(payload), indent=2, allow_nan=False) + "\n")
    written.append(path)
    md = [f"# {title}", ""]
    md += [f"- {key}: {_cell(value)}" for key, value in summary.items()]
    for caption, rows in tables.items():
        md += ["", f"## {caption}", "", markdown_table(rows)]
    md += ["", "Figures: " + ", ".join(f"`{fig}.png`" for fig in figures), ""]
    path = out_dir / "metrics.md"
    path.write_text("\n".join(md))
    written.append(path)
    for fig_name, fig in figures.items():
        path = out_dir / f"{fig_name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


__all__ = [
    "Row",
    "joint_label",
    "legend_outside",
    "markdown_table",
    "write_report",
]
