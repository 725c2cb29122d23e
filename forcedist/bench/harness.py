"""Which configurations run, and the timing loop.

Configurations: every installed solver of :data:`forcedist.solvers.REGISTRY` on every
formulation it declares, with default options (so solvers added later appear without a change
here), plus the settings profiles and the extra names of the configuration file.

Timing: the latency of a row is :attr:`Result.solve_time_us`, which :meth:`BoundSolver.run`
measures with ``time.perf_counter_ns`` around the solver's ``solve`` call only (validation, the
judge and the infeasible-torque LP are outside it); the build (symbolic graphs, factorisations)
is :attr:`BoundSolver.build_time_us`, reported apart. Around the loop the harness runs
``warmup`` untimed solves of the first request (JIT compilation, caches) and pauses the garbage
collector. These are Python call latencies: they include interpreter overhead, which for
problems this small is many times the arithmetic.
"""

from __future__ import annotations

import gc
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from forcedist.bench.config import BenchConfig, Profile
from forcedist.bench.suites import Case
from forcedist.errors import UnknownNameError, UsageError
from forcedist.formulations import get_formulation
from forcedist.model import HandModel
from forcedist.problem import Result
from forcedist.solve import BoundSolver, make_solver
from forcedist.solvers import REGISTRY, get_solver


def profiles(
    cfg: BenchConfig, solvers: list[str] | None = None, formulations: list[str] | None = None
) -> tuple[list[Profile], list[str]]:
    """The configurations to run, filtered by solver names (or labels, or aliases) and
    formulations; and one note per solver left out, with the reason."""
    notes: list[str] = []
    found = _registered(notes)
    found += _extra(cfg, found, notes)
    found += _configured(cfg, found, notes)
    found = [p for p in found if p.label not in cfg.exclude and p.key not in cfg.exclude]
    if solvers is not None:
        wanted = {_canonical(s) for s in solvers}
        found = [p for p in found if p.label in solvers or _canonical(p.solver) in wanted]
    if formulations is not None:
        keys = {get_formulation(f).key for f in formulations}
        found = [p for p in found if p.formulation in keys]
    if not found:
        raise UsageError("no solver configuration left to run (see --solvers, --formulations)")
    return found, notes


def _registered(notes: list[str]) -> list[Profile]:
    """Every installed registered solver on every formulation it declares."""
    found: list[Profile] = []
    for name, spec in REGISTRY.items():
        if not spec.installed:
            notes.append(f"`{name}` not installed ({spec.install_hint})")
            continue
        found += [Profile(name, name, form) for form in spec.formulations]
    return found


def _extra(cfg: BenchConfig, found: list[Profile], notes: list[str]) -> list[Profile]:
    """The configuration's ``extra`` solvers not already among ``found``."""
    extra: list[Profile] = []
    for name in cfg.extra_solvers:
        # a compiled "c:<name>" solves what <name> solves; make_solver builds it (or says why
        # it cannot, noted when it is built)
        try:
            spec = get_solver(name.removeprefix("c:"))
        except UnknownNameError:
            notes.append(f"`{name}` is not available in this build (no such solver yet)")
            continue
        if not any(p.label == name for p in [*found, *extra]):
            extra += [Profile(name, name, form) for form in spec.formulations]
    return extra


def _configured(cfg: BenchConfig, found: list[Profile], notes: list[str]) -> list[Profile]:
    """The configuration's profiles of the solvers among ``found`` (by any of their names)."""
    kept: list[Profile] = []
    for p in cfg.profiles:
        if any(_canonical(q.solver) == _canonical(p.solver) for q in [*found, *kept]):
            kept.append(p)
        else:
            notes.append(f"profile `{p.label}`: solver `{p.solver}` is not available")
    return kept


def _canonical(name: str) -> str:
    try:
        return get_solver(name).name
    except UnknownNameError:
        return name


@contextmanager
def gc_paused() -> Iterator[None]:
    """The garbage collector off (after a collection), so that no collection lands in a
    timed solve."""
    was_enabled = gc.isenabled()
    gc.collect()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def build(model: HandModel, profile: Profile) -> BoundSolver:
    """The solver of a configuration (a :class:`UsageError` when it cannot be built here)."""
    return make_solver(profile.solver, model, profile.formulation, profile.options)


def run_cases(
    solver: BoundSolver,
    cases: list[Case],
    *,
    chained: bool,
    warmup: int,
    warm_start: np.ndarray | None,
    on_result: Callable[[Case, Result], None],
) -> None:
    """Solve ``cases`` in order; each result goes to ``on_result`` as it finishes. ``chained``
    solves tick by tick, warm-started from the previous tick's forces (``warm_start`` for the
    first one)."""
    if not cases:
        return
    with gc_paused():
        for _ in range(warmup):
            solver.run(cases[0].request, warm_start)
        previous = warm_start
        for case in cases:
            result = solver.run(case.request, previous if chained else None)
            on_result(case, result)
            previous = result.f if np.all(np.isfinite(result.f)) else previous


def algorithm2_histories(
    model: HandModel, cases: list[Case], iterations: int
) -> dict[str, Any] | None:
    """Convergence of Algorithm 2 on (7.7), its three variants (printed, errata, corrected):
    per request the relative gap (C_best(k) - C*) / |C*| at the iterations ``checkpoints``, C*
    from IPOPT on (7.7) with the same cost, and whether the result is a success (solved, and
    the judge's checks pass). None when the NumPy ``gradient`` solver is not installed."""
    if "gradient" not in REGISTRY or not REGISTRY["gradient"].installed:
        return None
    ipopt = make_solver("ipopt", model, "7.7")
    variants = {
        v: make_solver("gradient", model, "7.7", {"variant": v, "record": True, "iterations": n})
        for v, n in (("printed", iterations), ("errata", iterations), ("corrected", iterations))
    }
    # the gap at log-spaced iterations (and at 10, 100, 1000 and N, the table's columns): the
    # summary stays small with 50 requests of 3 variants
    marks = [k for k in (10, 100, 1000) if k < iterations] + [iterations]
    log_spaced = np.round(np.logspace(0, np.log10(iterations), 60)).astype(int)
    checkpoints = sorted({int(k) for k in log_spaced} | set(marks))
    gaps: dict[str, list[list[float]]] = {v: [] for v in variants}
    success: dict[str, list[bool]] = {v: [] for v in variants}
    for case in cases:
        c_star = ipopt.run(case.request).info["objective"]
        for v, solver in variants.items():
            result = solver.run(case.request)
            history = np.asarray(result.info["history"])
            gap = (history - c_star) / max(abs(c_star), 1e-300)
            # 4 digits: a figure, not data
            gaps[v].append([float(f"{gap[k - 1]:.4g}") for k in checkpoints])
            success[v].append(bool(result.success))
    return {
        "iterations": iterations,
        "checkpoints": checkpoints,
        "requests": [c.request.id for c in cases],
        "gaps": gaps,
        "success": success,
    }


__all__ = [
    "algorithm2_histories",
    "build",
    "gc_paused",
    "profiles",
    "run_cases",
]
