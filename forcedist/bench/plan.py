"""What ``forcedist bench`` is about to run, and how long the same run took when last measured.

Before it starts, the CLI prints one line per model and suite: the requests, the configurations
(solver x formulation x profile, as :func:`forcedist.bench.harness.profiles` chooses them) and
the rows (each configuration's requests after the caps of ``[solvers.limits]``), with an
estimate. The estimate is measured, never guessed: ``<out>/timings.json`` keeps, per model and
suite, from the last run that ran rows: the seconds per row of its timed rows alone, and its
fixed seconds (the rest of its wall time: suite construction, reference optima, compiled
timing, figures and report), with the CPU and date; rows x rate + fixed is the estimate, on the
CPU named. (A resumed run's wall time divided by the few rows it ran would count its fixed
costs once per row.) A model and suite never measured in ``<out>`` has no estimate, and the
line says so. Resumed rows are not subtracted: the estimate is for the whole run, an upper
bound when the CSV already holds rows.
"""

from __future__ import annotations

import datetime
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from forcedist.bench import environment, harness
from forcedist.bench.config import BenchConfig
from forcedist.bench.suites import suite_size
from forcedist.model import HandModel

#: the measured seconds per row of earlier runs, per ``<model>/<suite>``, in the output folder
TIMINGS = "timings.json"


@dataclass(frozen=True)
class PlannedRun:
    """One model and suite of a bench run."""

    model: str
    suite: str
    requests: int
    configurations: int
    rows: int
    #: a ``--quick`` run (its rate is measured apart: fixed costs weigh more in small runs)
    quick: bool = False

    @property
    def key(self) -> str:
        return f"{self.model}/{self.suite}" + (" --quick" if self.quick else "")


def planned_run(
    model: HandModel,
    suite: str,
    cfg: BenchConfig,
    *,
    solvers: list[str] | None = None,
    formulations: list[str] | None = None,
    n: int | None = None,
    quick: bool = False,
) -> PlannedRun:
    """The size of running ``suite`` on ``model`` with ``cfg`` (the same choice of
    configurations and caps as the run itself)."""
    chosen, _ = harness.profiles(cfg, solvers, formulations)
    params = dict(cfg.suite(suite))
    if n is not None:
        params["n"] = n
    requests = suite_size(suite, params)
    rows = 0
    for profile in chosen:
        limit = cfg.limit(profile, suite)
        rows += requests if limit is None else min(limit, requests)
    return PlannedRun(model.name, suite, requests, len(chosen), rows, quick)


def load_timings(out: Path) -> dict[str, dict[str, Any]]:
    """The measured rates of ``out/timings.json`` ({} when there is none or it is unreadable:
    an estimate is a convenience, never a reason to stop a run)."""
    try:
        doc = json.loads((out / TIMINGS).read_text())
    except (OSError, ValueError):
        return {}
    return doc if isinstance(doc, dict) else {}


def record_timing(out: Path, run: PlannedRun, rows_run: int, rows_s: float, wall_s: float) -> None:
    """Store the rate of a run that ran ``rows_run`` rows in ``rows_s`` seconds, in a wall
    time of ``wall_s`` (a run that ran none, all resumed, measures nothing and changes
    nothing)."""
    if rows_run <= 0:
        return
    doc = load_timings(out)
    doc[run.key] = {
        "seconds_per_row": rows_s / rows_run,
        "fixed_s": round(max(wall_s - rows_s, 0.0), 1),
        "rows": rows_run,
        "wall_s": round(wall_s, 1),
        "cpu": environment.machine()["cpu"],
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d"),
    }
    (out / TIMINGS).write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")


def _minutes(seconds: float) -> str:
    return f"{seconds / 60:.1f} min" if seconds >= 60 else f"{seconds:.0f} s"


def describe(runs: list[PlannedRun], timings: dict[str, dict[str, Any]]) -> list[str]:
    """The lines the CLI prints before a run: one per model and suite, then the total."""
    lines = [
        f"forcedist bench: {len(runs)} suite run(s), {sum(r.rows for r in runs)} rows "
        "(requests x configurations, after the per-solver caps)"
    ]
    total, unmeasured, cpus = 0.0, [], set()
    for r in runs:
        t = timings.get(r.key)
        rate = t.get("seconds_per_row") if isinstance(t, dict) else None
        fixed = t.get("fixed_s", 0.0) if isinstance(t, dict) else None
        if isinstance(rate, int | float) and rate >= 0 and isinstance(fixed, int | float):
            seconds = rate * r.rows + max(fixed, 0.0)
            total += seconds
            cpus.add(str(t.get("cpu", "an unnamed CPU")) if isinstance(t, dict) else "")
            when = f"about {_minutes(seconds)}"
        else:
            unmeasured.append(r.key)
            when = "not measured yet"
        lines.append(
            f"  {r.model:<18} {r.suite:<11} {r.requests:>5} requests x {r.configurations:>2} "
            f"configurations = {r.rows:>6} rows  {when}"
        )
    if len(unmeasured) < len(runs):
        on = ", ".join(sorted(cpus))
        lines.append(f"estimate: about {_minutes(total)}, from the last measured runs (on {on})")
    if unmeasured:
        lines.append(f"no estimate yet for {', '.join(unmeasured)} (measured when it runs)")
    return lines


__all__ = ["TIMINGS", "PlannedRun", "describe", "load_timings", "planned_run", "record_timing"]
