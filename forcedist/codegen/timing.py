"""C-level latency and instruction counts of a compiled solver (issue 5, "Timing the compiled
code"): the package's timing program solves every request ``repeats`` times and times each call
with ``clock_gettime`` (no interpreter in the loop); under ``valgrind --tool=callgrind`` it
counts the instructions of each solve, and a build with every iteration of the cap and the
fallback forced (``-D<P>_WORST_CASE``) gives the fixed-iteration worst case. The generated
functions are straight-line code, so these counts depend on the data only through libm."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from forcedist.codegen.build import compiled_package, compiler, make_command
from forcedist.codegen.package import Package, write_vectors
from forcedist.errors import UsageError
from forcedist.exported import resolve_export
from forcedist.exported.request import INPUT_LIMIT
from forcedist.machine import cpu_name
from forcedist.model import HandModel
from forcedist.problem import Request


def _make(pkg: Package, target: str) -> Path:
    run = subprocess.run(
        make_command(target, f"CC={compiler()}"),
        cwd=pkg.directory,
        capture_output=True,
        text=True,
    )
    if run.returncode != 0:
        raise UsageError(f"make {target} in {pkg.directory} failed:\n{run.stderr.strip()}")
    return pkg.directory / target


def callgrind_counts(program: Path, suite: Path, work: Path) -> list[int]:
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


def instruction_counts(
    pkg: Package, pairs: Sequence[tuple[Request, np.ndarray | None]], work: Path
) -> list[int]:
    """The callgrind instruction count of one ``fd_solve`` per (request, previous forces or
    None) pair, in the package's ``timing_callgrind`` build."""
    suite = work / "counts.txt"
    write_vectors(suite, pkg.functions, list(pairs), expected=False)
    return callgrind_counts(_make(pkg, "timing_callgrind"), suite, work)


def _chained(pkg: Package, requests: list[Request]) -> list[tuple[Request, np.ndarray | None]]:
    """The requests of a trajectory, each with the previous one's answer as f_prev."""
    pairs, prev, model = [], None, pkg.model
    for req in requests:
        pairs.append((req, prev))
        q = model.q_nominal if req.q is None else req.q
        prev = pkg.functions.run(req.tau_des, req.K_des, q, prev)[0]
    return pairs


def vector_timing(
    pkg: Package, pairs: Sequence[tuple[Request, np.ndarray | None]], work: Path, repeats: int
) -> dict[str, Any]:
    """The timing program's statistics (nanoseconds: median_ns, p99_ns, ...) on these
    (request, previous forces or None) pairs, each solved ``repeats`` times."""
    suite = work / "timed.txt"
    write_vectors(suite, pkg.functions, list(pairs), expected=False)
    run = subprocess.run(
        [str(_make(pkg, "timing")), str(suite), str(repeats)],
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(run.stdout)


#: the documented worst-case bound is the largest instruction count of the forced worst-case
#: build (every iteration of the cap and the fallback) over the timed requests and
#: :func:`adversarial_requests`, times this margin: libm's exp, log and sqrt cost depends on
#: their arguments, so no single run bounds every input (one valid input exceeded a bound
#: measured on random requests by 9 %)
WORST_CASE_MARGIN = 1.25


def adversarial_requests(model: HandModel, count: int = 64, seed: int = 0) -> list[Request]:
    """Valid requests at the extremes the input check lets through, for the worst-case count:
    torques exactly on the boundary of what the force box allows (tau = P^T f, f at a corner
    or on a face), entries near the input limit, subnormal and tiny entries, zero, huge and
    indefinite stiffness, joint positions far from nominal (position-dependent couplings)."""
    rng = np.random.default_rng(seed)
    n, lo, hi = model.n, model.f_min, model.f_max
    limit = 0.999 * INPUT_LIMIT
    out = []
    for k in range(count):
        q = model.q_nominal if model.constant_coupling else rng.uniform(-1.5, 1.5, n)
        f = np.where(rng.random(model.m) < 0.5, lo, hi)
        if k % 2:
            face = rng.integers(model.m)
            f = lo + rng.random(model.m) * (hi - lo)
            f[face] = lo[face] if rng.random() < 0.5 else hi[face]
        tau = model.P(q).T @ f
        A = rng.normal(size=(n, n))
        K = [A + A.T, np.zeros((n, n)), limit * np.eye(n), 5e-324 * np.eye(n), -(A @ A.T)][k % 5]
        if k % 7 == 3:
            tau = np.full(n, limit) * np.sign(rng.normal(size=n))
        if k % 11 == 5:
            tau = np.full(n, 1e-310)
        out.append(Request(tau, 0.5 * (K + K.T), q))
    return out


def timing_record(solver: str, model: HandModel, stats: dict[str, Any]) -> dict[str, Any]:
    """The keys a timing record starts with: solver, model, cpu, requests, repeats, and the
    latencies median_us, p99_us, max_us, min_us, mean_us of the timing program's statistics
    (nanoseconds: median_ns, ...)."""
    return {
        "solver": solver,
        "model": model.name,
        "cpu": cpu_name(),
        "requests": stats["requests"],
        "repeats": stats["repeats"],
        **{f"{k}_us": stats[f"{k}_ns"] / 1e3 for k in ("median", "p99", "max", "min", "mean")},
    }


def _worst_case(pkg: Package, model: HandModel, suite: Path, work: Path, counts: list[int]) -> int:
    """The largest instruction count of the forced worst-case build over the timed requests
    (``suite``) and :func:`adversarial_requests`, never below the timed ``counts``."""
    hard = work / "adversarial.txt"
    write_vectors(hard, pkg.functions, [(r, None) for r in adversarial_requests(model)], False)
    forced = _make(pkg, "timing_worst")
    return max(
        *callgrind_counts(forced, suite, work),
        *callgrind_counts(forced, hard, work),
        *counts,
    )


def _instruction_record(
    pkg: Package,
    model: HandModel,
    suite: Path,
    work: Path,
    infeasible: Sequence[Request],
    warm: list[Request],
) -> dict[str, Any]:
    """The instruction counts of :func:`c_timing` (its docstring) on the timed requests
    (``suite``), the ``infeasible`` ones and the trajectory ``warm`` (none: None); all None
    without valgrind."""
    counts: list[int] = []
    worst = bound = None
    extra: dict[str, float | int | None] = {
        f"instructions_{k}_{q}": None for k in ("infeasible", "warm") for q in ("median", "max")
    }
    if shutil.which("valgrind"):
        counts = callgrind_counts(_make(pkg, "timing_callgrind"), suite, work)
        worst = _worst_case(pkg, model, suite, work, counts)
        bound = math.ceil(WORST_CASE_MARGIN * worst)
        for key, pairs in (
            ("infeasible", [(r, None) for r in infeasible]),
            ("warm", _chained(pkg, warm) if warm else []),
        ):
            if pairs:
                (work / key).mkdir()
                more = instruction_counts(pkg, pairs, work / key)
                extra[f"instructions_{key}_median"] = float(np.median(more))
                extra[f"instructions_{key}_max"] = max(more)
    return {
        "instructions_max": max(counts) if counts else None,
        "instructions_median": float(np.median(counts)) if counts else None,
        "instructions_worst_case": worst,
        "instructions_bound": bound,
        **extra,
    }


def c_timing(
    model: HandModel,
    solver_name: str,
    requests: list[Request],
    repeats: int = 100,
    options: dict[str, Any] | None = None,
    infeasible: Sequence[Request] = (),
    warm: bool = False,
) -> dict[str, Any]:
    """Build (or reuse) the compiled package of ``solver_name`` (``realtime``/``c:realtime``,
    ``gradient``) and time it on ``requests`` (cold starts), each solved ``repeats`` times.

    Returns solver, model, cpu, requests, repeats, median_us, p99_us, max_us, min_us, mean_us
    (over all calls), iterations_max, max_iter, instructions_max and instructions_median (over
    the requests, of one solve's instruction count; None without valgrind),
    instructions_worst_case (every iteration of the cap plus the fallback, max over the
    requests and :func:`adversarial_requests`, never below instructions_max; None without
    valgrind), instructions_bound (that times :data:`WORST_CASE_MARGIN`, the documented bound)
    and cflags; with valgrind also instructions_infeasible_median and _max on the
    ``infeasible`` requests (infeasible torques: the closest-torque fallback; None without
    them) and, with ``warm`` (a trajectory: each request warm-started from the previous one's
    answer, of the Python driver of the same functions, equal to C's to 1e-9 N),
    instructions_warm_median and _max (else None)."""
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
        instructions = _instruction_record(
            pkg, model, suite, work, infeasible, requests if warm else []
        )
    return {
        **timing_record(f"c:{r.key}", model, stats),
        "iterations_max": stats["iterations_max"],
        "max_iter": pkg.functions.max_iter,
        **instructions,
        "cflags": "-std=c99 -O2",
    }


__all__ = [
    "c_timing",
    "callgrind_counts",
    "instruction_counts",
    "timing_record",
    "vector_timing",
]
