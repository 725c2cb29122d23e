"""C-level latency and instruction counts of a compiled solver (issue 5, "Timing the compiled
code"): the package's timing program solves every request ``repeats`` times and times each call
with ``clock_gettime`` (no interpreter in the loop); under ``valgrind --tool=callgrind`` it
counts the instructions of each solve, and a build with every iteration of the cap and the
fallback forced (``-D<P>_WORST_CASE``) gives the fixed-iteration worst case. The generated
functions are straight-line code, so these counts depend on the data only through libm."""

from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from forcedist.codegen.build import compiled_package, compiler
from forcedist.codegen.package import Package, write_vectors
from forcedist.errors import UsageError
from forcedist.exported import resolve_export
from forcedist.machine import cpu_name
from forcedist.model import HandModel
from forcedist.problem import Request


def _make(pkg: Package, target: str) -> Path:
    run = subprocess.run(
        ["make", "-s", target, f"CC={compiler()}"],
        cwd=pkg.directory,
        capture_output=True,
        text=True,
    )
    if run.returncode != 0:
        raise UsageError(f"make {target} in {pkg.directory} failed:\n{run.stderr.strip()}")
    return pkg.directory / target


def _callgrind_counts(program: Path, suite: Path, work: Path) -> list[int]:
    """Instructions of each solve: one callgrind dump per request."""
    out = work / f"{program.name}.cg"
    subprocess.run(
        ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(program), str(suite)],
        check=True,
        capture_output=True,
    )
    counts = []
    for dump in sorted(work.glob(f"{out.name}.*"), key=lambda p: int(p.suffix[1:])):
        for line in dump.read_text().splitlines():
            if line.startswith(("summary:", "totals:")):
                counts.append(int(line.split()[1]))
                break
    return counts


def c_timing(
    model: HandModel,
    solver_name: str,
    requests: list[Request],
    repeats: int = 100,
    options: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Build (or reuse) the compiled package of ``solver_name`` (``realtime``/``c:realtime``,
    ``gradient``) and time it on ``requests`` (cold starts), each solved ``repeats`` times.

    Returns solver, model, cpu, requests, repeats, median_us, p99_us, max_us, min_us, mean_us
    (over all calls), iterations_max, max_iter, instructions_max and instructions_median (over
    the requests, of one solve's instruction count; None without valgrind),
    instructions_worst_case (every iteration of the cap plus the fallback, max over the
    requests and never below instructions_max; None without valgrind) and cflags."""
    if not requests:
        raise UsageError("c_timing needs at least one request")
    r = resolve_export(solver_name, options)
    pkg = compiled_package(model, r.key, r.formulation_options, r.options)
    with tempfile.TemporaryDirectory(prefix="fd-timing-") as tmp:
        work = Path(tmp)
        suite = work / "suite.txt"
        write_vectors(suite, pkg.functions, [(r, None) for r in requests], expected=False)
        run = subprocess.run(
            [str(_make(pkg, "timing")), str(suite), str(repeats)],
            check=True,
            capture_output=True,
            text=True,
        )
        stats = json.loads(run.stdout)
        counts: list[int] = []
        worst = None
        if shutil.which("valgrind"):
            counts = _callgrind_counts(_make(pkg, "timing_callgrind"), suite, work)
            # libm's exp/log/sqrt take data-dependent paths (~0.1%): the bound is the larger
            worst = max(*_callgrind_counts(_make(pkg, "timing_worst"), suite, work), *counts)
    return {
        "solver": f"c:{r.key}",
        "model": model.name,
        "cpu": cpu_name(),
        "requests": stats["requests"],
        "repeats": stats["repeats"],
        **{k: stats[f"{k[:-3]}_ns"] / 1e3 for k in ("median_us", "p99_us", "max_us", "min_us")},
        "mean_us": stats["mean_ns"] / 1e3,
        "iterations_max": stats["iterations_max"],
        "max_iter": pkg.functions.max_iter,
        "instructions_max": max(counts) if counts else None,
        "instructions_median": float(np.median(counts)) if counts else None,
        "instructions_worst_case": worst,
        "cflags": "-std=c99 -O2",
    }


__all__ = [
    "c_timing",
]
