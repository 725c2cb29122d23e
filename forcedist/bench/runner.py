"""``run_bench``: one suite folder per suite: requests, reference optima, the timed runs
(resumable), aggregation, the optional sections (compiled C latency, batched throughput,
Algorithm 2 convergence), plots, report and summary."""

from __future__ import annotations

import json
import math
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from forcedist.atlas import label_achievable
from forcedist.batch import throughput
from forcedist.bench import environment, harness, plots, report
from forcedist.bench.anchors import anchor_rows
from forcedist.bench.config import REFERENCE_DIR, BenchConfig, Profile
from forcedist.bench.metrics import aggregate, make_row, max_step, multimodality, recommend
from forcedist.bench.reference import best_known, cache_path, check_scheduler
from forcedist.bench.store import Store
from forcedist.bench.suites import Case, Suite, make_suite
from forcedist.codegen import c_timing
from forcedist.errors import UsageError
from forcedist.model import HandModel
from forcedist.problem import Request, Result
from forcedist.serialize import to_json

#: show a progress bar only when a run lasts longer than this (s)
PROGRESS_DELAY_S = 2.0


@dataclass
class SuiteRun:
    """What one suite's run produced."""

    suite: str
    folder: Path
    aggregates: list[dict[str, Any]]
    recommendation: dict[str, Any] | None = None
    ranking: list[dict[str, Any]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    #: rows measured by this run (the others were resumed from the CSV)
    rows_run: int = 0
    #: seconds spent measuring them (the rest of the run's wall time is fixed costs)
    rows_s: float = 0.0


def _plan(
    suite: Suite, store: Store, model: HandModel, profile: Profile, cfg: BenchConfig
) -> tuple[list[Case], np.ndarray | None]:
    """The cases of ``profile`` still to run, and the warm start of the first one (the
    previous tick's stored forces, for a resumed trajectory)."""
    done = store.done(model.name, suite.name, profile.label, profile.formulation)
    limit = cfg.limit(profile, suite.name)
    todo = [c for c in suite.cases[:limit] if c.index not in done]
    warm = None
    if suite.chained and todo and todo[0].index - 1 in done:
        f = np.asarray(done[todo[0].index - 1]["f"], float)
        warm = f if np.all(np.isfinite(f)) else None
    return todo, warm


def run_suite(
    name: str,
    model: HandModel,
    cfg: BenchConfig,
    *,
    out: Path,
    command: str,
    solvers: list[str] | None = None,
    formulations: list[str] | None = None,
    n: int | None = None,
    seed: int | None = None,
    fresh: bool = False,
    reference_dir: Path = REFERENCE_DIR,
    progress: bool = True,
) -> SuiteRun:
    """Run one suite into ``out/<name>/`` (resuming its CSV unless ``fresh``): measure the
    configurations still to run, assemble the aggregates and sections, write the folder."""
    chosen, skipped = harness.profiles(cfg, solvers, formulations)
    params, seed, suite = _suite(name, model, cfg, n, seed)
    run = SuiteRun(name, out / name, [], notes=[f"skipped: {s}" for s in skipped])
    rows, best = _measure(
        suite, model, cfg, chosen, run, fresh, params, seed, reference_dir, progress
    )
    sections = _assemble(run, rows, suite, model, cfg, params, best)
    _write(run, rows, sections, suite, model, cfg, command, params)
    return run


def _measure(
    suite: Suite,
    model: HandModel,
    cfg: BenchConfig,
    chosen: list[Profile],
    run: SuiteRun,
    fresh: bool,
    params: dict[str, Any],
    seed: int,
    reference_dir: Path,
    progress: bool,
) -> tuple[list[dict[str, Any]], dict[int, Any]]:
    """The timed runs of every profile's cases still to run, appended to the suite's store:
    (every stored row, the best-known optima by case index)."""
    store = Store(run.folder / "results.csv", fresh=fresh, machine=environment.machine())
    run.notes += [note for note in (store.remeasured, store.skipped) if note]
    try:
        store.check(model.name, suite.name, suite.cases)
        plan = {p.key: _plan(suite, store, model, p, cfg) for p in chosen}
        best = _reference(suite, model, reference_dir, progress, write=False)
        run.notes.append(_agreement(best))
        total = sum(len(todo) for todo, _ in plan.values())
        run.rows_run = total
        labels = label_achievable(model, [c.request for c in suite.cases]) if total else []
        with tqdm(
            total=total,
            desc=f"{suite.name} on {model.name}",
            unit="solve",
            delay=PROGRESS_DELAY_S,
            disable=not progress,
        ) as bar:
            t0 = time.monotonic()
            for profile in chosen:
                todo, warm = plan[profile.key]
                if todo:
                    bar.set_postfix_str(profile.key)
                    _run_profile(
                        suite, model, cfg, profile, todo, warm, best, labels, store, run, bar
                    )
            run.rows_s = time.monotonic() - t0
    finally:
        store.close()
    return store.rows, best


def _run_profile(
    suite: Suite,
    model: HandModel,
    cfg: BenchConfig,
    profile: Profile,
    todo: list[Case],
    warm: np.ndarray | None,
    best: dict[int, Any],
    labels: list[bool],
    store: Store,
    run: SuiteRun,
    bar: tqdm,
) -> None:
    """Build one profile's solver and store a row per case (a solver that cannot be built is
    a note)."""
    try:
        solver = harness.build(model, profile)
    except UsageError as e:
        run.notes.append(f"skipped: `{profile.key}`: {e}")
        bar.update(len(todo))
        return

    def record(case: Case, result: Result) -> None:
        opt = best.get(case.index)
        objective = opt.objective if opt else math.nan
        store.append(
            make_row(
                suite.name,
                model.name,
                case,
                profile,
                result,
                objective,
                solver.build_time_us,
                bool(labels[case.index]),
                cfg,
            )
        )
        bar.update(1)

    harness.run_cases(
        solver, todo, chained=suite.chained, warmup=cfg.warmup, warm_start=warm, on_result=record
    )


def _assemble(
    run: SuiteRun,
    rows: list[dict[str, Any]],
    suite: Suite,
    model: HandModel,
    cfg: BenchConfig,
    params: dict[str, Any],
    best: dict[int, Any],
) -> dict[str, dict[str, Any]]:
    """The aggregates (into ``run``) and each model's sections: this model's measured now, the
    others' kept from the folder's previous summary; the recommendation on the recommendation
    suite."""
    run.aggregates = aggregate(rows, cfg, chained=suite.chained)
    previous, previous_notes = _previous_summary(run.folder / "summary.json")
    sections: dict[str, dict[str, Any]] = {}
    for m in sorted({r["model"] for r in rows}):
        sections[m] = previous.get(m, {}) if m != model.name else {}
    sections[model.name] = _optional_sections(model, suite, cfg, params, run.notes, best)
    run.notes = [f"{model.name}: {n}" for n in run.notes] + [
        n
        for n in previous_notes
        if any(n.startswith(f"{m}: ") for m in sections if m != model.name)
    ]
    if suite.chained:
        # the continuity of the best-known optima themselves, what an exact solver can reach
        path = [best[c.index].f for c in suite.cases if c.index in best and best[c.index].f]
        sections[model.name]["reference_max_force_step"] = max_step(path)
    sections[model.name]["multimodality"] = multimodality(rows, best, cfg, model.name)
    if suite.name == cfg.recommend_suite:
        _recommend(rows, cfg, sections)
    run.recommendation = sections[model.name].get("recommendation")
    run.ranking = sections[model.name].get("ranking", [])
    return sections


def _recommend(
    rows: list[dict[str, Any]], cfg: BenchConfig, sections: dict[str, dict[str, Any]]
) -> None:
    """Each model's recommendation and ranking into its section, the recommendation with what
    to build it with: the registry name and options of its profile."""
    known = {p.key: p for p in harness.profiles(cfg)[0]}
    for m, sec in sections.items():
        rec, sec["ranking"] = recommend(rows, cfg, m)
        if rec is not None:
            p = known.get(f"{rec['solver']}:{rec['formulation']}")
            rec["registry_solver"] = p.solver if p else rec["solver"]
            rec["options"] = p.options if p else {}
        sec["recommendation"] = rec


def _write(
    run: SuiteRun,
    rows: list[dict[str, Any]],
    sections: dict[str, dict[str, Any]],
    suite: Suite,
    model: HandModel,
    cfg: BenchConfig,
    command: str,
    params: dict[str, Any],
) -> None:
    """The suite folder's figures, ``report.md`` and ``summary.json``."""
    _plots(run.folder, rows, run.aggregates, sections, suite, model, cfg)
    env = environment.environment()
    _write_report(run.folder, suite.name, command, env, params, run, sections, cfg, suite.chained)
    summary = {
        "suite": suite.name,
        "command": command,
        "environment": env,
        "suite_parameters": params,
        "timing": {
            "shift_us": cfg.shift_us,
            "failure_time_us": cfg.failure_time_us,
            "budgets_us": cfg.budgets_us,
            "warmup": cfg.warmup,
        },
        "models": {
            m: {"configs": [a for a in run.aggregates if a["model"] == m], **sec}
            for m, sec in sections.items()
        },
        "notes": run.notes,
    }
    (run.folder / "summary.json").write_text(
        json.dumps(to_json(summary), indent=1, sort_keys=True, allow_nan=False) + "\n"
    )


def _suite(
    name: str, model: HandModel, cfg: BenchConfig, n: int | None, seed: int | None
) -> tuple[dict[str, Any], int, Suite]:
    params = dict(cfg.suite(name))
    if n is not None:
        if n < 1:
            raise UsageError("--n must be at least 1")
        params["n"] = n
    if seed is not None and seed < 0:
        raise UsageError("--seed must be >= 0 (a NumPy seed)")
    seed = cfg.seed if seed is None else seed
    return params, seed, make_suite(name, model, params, seed)


def _reference(
    suite: Suite,
    model: HandModel,
    directory: Path,
    progress: bool,
    *,
    write: bool,
    scheduler: str | None = None,
) -> dict[int, Any]:
    with tqdm(
        total=sum(c.feasible for c in suite.cases),
        desc=f"{suite.name}: certified optima",
        unit="request",
        delay=PROGRESS_DELAY_S,
        disable=not progress,
    ) as bar:
        return best_known(
            model,
            suite.name,
            suite.cases,
            directory=directory,
            write=write,
            scheduler=scheduler,
            progress=bar,
        )


def _agreement(best: dict[int, Any]) -> str:
    found = [o for o in best.values() if math.isfinite(o.objective)]
    certified = sum(o.certified for o in found)
    multimodal = sum(o.multimodal for o in found)
    return (
        f"reference: certified global optima of (7.6) (branch and bound, gap <= max(1e-6 J*, "
        f"1e-9)) for {certified} of {len(best)} feasible requests; {multimodal} of them with "
        "more than one local minimum found"
    )


def make_reference(
    model: HandModel,
    suites: list[str],
    cfg: BenchConfig,
    *,
    n: int | None = None,
    seed: int | None = None,
    directory: Path = REFERENCE_DIR,
    scheduler: str | None = None,
    progress: bool = True,
) -> list[Path]:
    """Recompute the certified (7.6) optima of ``suites`` (on Dask: ``scheduler``, or a local
    cluster) and store them in ``directory``."""
    if scheduler is not None:
        check_scheduler(scheduler)
    paths = []
    for name in suites:
        _, _, suite = _suite(name, model, cfg, n, seed)
        _reference(suite, model, directory, progress, write=True, scheduler=scheduler)
        paths.append(cache_path(directory, model, name))
    return paths


def _previous_summary(path: Path) -> tuple[dict[str, dict[str, Any]], list[str]]:
    """The optional sections and notes of the folder's previous summary, for the models that
    do not run now (they are measured only when that model runs)."""
    if not path.is_file():
        return {}, []
    summary = json.loads(path.read_text())
    keep = ("compiled", "throughput", "convergence", "reference_max_force_step", "multimodality")
    sections = {m: {k: v[k] for k in keep if k in v} for m, v in summary["models"].items()}
    return sections, summary["notes"]


def _compiled_latency(
    model: HandModel, suite: Suite, cfg: BenchConfig, requests: list[Request], notes: list[str]
) -> dict[str, dict[str, Any]]:
    """The compiled C latency of each of ``cfg.compiled["solvers"]`` on the suite's feasible
    ``requests`` (its infeasible ones for the fallback's instruction counts); a solver that
    cannot be built is noted in ``notes`` instead."""
    compiled = {}
    labelled = {p.label: p for p in cfg.profiles}
    for solver in cfg.compiled["solvers"]:
        # a profile's label: its solver with its options (e.g. the single start)
        profile = labelled.get(solver)
        try:
            compiled[solver] = c_timing(
                model,
                profile.solver if profile else solver,
                requests,
                int(cfg.compiled["repeats"]),
                options=profile.options if profile else None,
                infeasible=[c.request for c in suite.cases if not c.feasible],
                warm=suite.chained,
            )
        # a solver the code generator does not export, no C compiler, a failed build:
        # noted, so that the rest of the report is still written
        except (UsageError, OSError, subprocess.CalledProcessError) as e:
            notes.append(f"compiled C latency: compiled `{solver}`: {e}")
    return compiled


def _optional_sections(
    model: HandModel,
    suite: Suite,
    cfg: BenchConfig,
    params: dict[str, Any],
    notes: list[str],
    best: dict[int, Any],
) -> dict[str, Any]:
    """The compiled C latency (with the anchors, judged against the optima ``best``), batched
    throughput and Algorithm 2 convergence sections of the suites that ask for them."""
    sec: dict[str, Any] = {}
    requests = [c.request for c in suite.cases if c.feasible]
    if suite.name in cfg.compiled["suites"]:
        compiled = _compiled_latency(model, suite, cfg, requests, notes)
        compiled |= anchor_rows(model, suite, cfg, best, notes)
        if compiled:
            sec["compiled"] = compiled
    if suite.name in cfg.batch["suites"]:
        # the suite's feasible requests, repeated to the batch size: a batch must be large
        # enough that the per-call overhead does not dominate the rate
        size = int(cfg.batch["requests"])
        sec["throughput"] = throughput(model, [requests[i % len(requests)] for i in range(size)])
    if suite.name in cfg.plots["convergence_suites"]:
        first = [c for c in suite.cases if c.feasible][: int(cfg.plots["convergence_requests"])]
        conv = harness.algorithm2_histories(model, first, int(cfg.plots["convergence_iterations"]))
        if conv is None:
            notes.append("convergence: the NumPy `gradient` solver is not installed")
        else:
            sec["convergence"] = conv
    return sec


def _plots(
    folder: Path,
    rows: list[dict[str, Any]],
    aggregates: list[dict[str, Any]],
    sections: dict[str, dict[str, Any]],
    suite: Suite,
    model: HandModel,
    cfg: BenchConfig,
) -> None:
    for m, sec in sections.items():
        mine = [r for r in rows if r["model"] == m]
        plots.latency(mine, cfg.budgets_us, f"{suite.name} suite, {m}", folder / f"latency_{m}.png")
        plots.tradeoff(
            [a for a in aggregates if a["model"] == m],
            f"Stiffness error above the optimum vs latency: {suite.name} suite, {m}",
            folder / f"tradeoff_{m}.png",
        )
        if "convergence" in sec:
            plots.convergence(
                sec["convergence"],
                f"Algorithm 2 on (7.7): printed, errata, corrected ({m})",
                folder / f"convergence_{m}.png",
            )
        if suite.chained and m == model.name:
            _forces_plot(folder, mine, sec.get("recommendation"), suite, model, cfg)


def _forces_plot(
    folder: Path,
    rows: list[dict[str, Any]],
    rec: dict[str, Any] | None,
    suite: Suite,
    model: HandModel,
    cfg: BenchConfig,
) -> None:
    """The tendon forces over a chained suite (this model's ``rows``) of the configurations
    ``cfg.plots["trajectory_configs"]`` and the recommended one ``rec``."""
    keys = list(cfg.plots["trajectory_configs"])
    if rec is not None:
        keys.append(f"{rec['solver']}:{rec['formulation']}")
    series = {}
    for key in dict.fromkeys(keys):
        chosen = sorted(
            (r for r in rows if f"{r['solver']}:{r['formulation']}" == key),
            key=lambda r: r["index"],
        )
        if chosen:
            series[key] = chosen
    if series:
        plots.forces(
            series,
            suite.rate_hz or 1.0,
            model.f_min,
            model.f_max,
            f"Tendon forces over the grasp and release, {model.name}",
            folder / f"forces_{model.name}.png",
            model.tendons,
        )


def _write_report(
    folder: Path,
    name: str,
    command: str,
    env: dict[str, Any],
    params: dict[str, Any],
    run: SuiteRun,
    sections: dict[str, dict[str, Any]],
    cfg: BenchConfig,
    chained: bool,
) -> None:
    parts = [report.header(name, env, command, params)]
    for m, sec in sections.items():
        parts.append(f"## {m}\n")
        if "recommendation" in sec:
            parts.append(report.recommendation_text(sec["recommendation"], cfg, m))
        parts += report.metric_tables(
            run.aggregates, cfg, m, sec.get("reference_max_force_step", math.nan)
        )
        if "multimodality" in sec:
            parts.append(report.multimodality_table(sec["multimodality"], m))
        if "compiled" in sec:
            parts.append(report.compiled_table(sec["compiled"], run.aggregates, cfg, m))
        if "throughput" in sec:
            parts.append(report.throughput_table(sec["throughput"], m))
        if "convergence" in sec:
            parts.append(report.convergence_table(sec["convergence"], m))
        figures = [f"latency_{m}.png", f"tradeoff_{m}.png", f"convergence_{m}.png"]
        if chained:
            figures.append(f"forces_{m}.png")
        links = [f"![{f}]({f})" for f in figures if (folder / f).is_file()]
        parts.append(f"### Figures ({m})\n\n" + "\n\n".join(links) + "\n")
    if run.notes:
        parts.append("## Notes\n\n" + "\n".join(f"- {n}" for n in sorted(set(run.notes))) + "\n")
    report.write_report(folder / "report.md", parts)


def run_bench(
    model: HandModel,
    suites: list[str],
    cfg: BenchConfig,
    *,
    out: Path,
    command: str,
    **options: Any,
) -> list[SuiteRun]:
    """Run ``suites`` on ``model`` into ``out/<suite>/``; record the recommendation (when the
    recommendation suite ran) in ``out/recommendation.json``, one entry per model. ``options``
    are :func:`run_suite`'s (``solvers``, ``formulations``, ``n``, ``seed``, ``fresh``, ...).

    Examples:
        >>> import tempfile
        >>> from pathlib import Path
        >>> from forcedist import get_model, load_config, run_bench
        >>> with tempfile.TemporaryDirectory() as out:
        ...     runs = run_bench(get_model("awiwi-index"), ["stress"], load_config(),
        ...                      out=Path(out), command="example",
        ...                      solvers=["torque-closed-form"], progress=False)
        ...     sorted(p.name for p in runs[0].folder.glob("*.md"))
        ['report.md']
    """
    runs = [run_suite(s, model, cfg, out=out, command=command, **options) for s in suites]
    for run in runs:
        if run.suite == cfg.recommend_suite:
            path = out / "recommendation.json"
            doc = json.loads(path.read_text()) if path.is_file() else {}
            doc[model.name] = to_json(
                {
                    "chosen": run.recommendation,
                    "codegen_solver": _codegen_name(run.recommendation),
                    "budget": cfg.recommend_budget,
                    "budget_us": cfg.budget_us(cfg.recommend_budget),
                    "quantile": cfg.recommend_quantile,
                    "suite": run.suite,
                    "rule": "meets the budget at the latency quantile; then the largest share "
                    "at the best-known optimum, best success rate, lowest median relative "
                    "stiffness error, lowest median latency",
                    "ranking": run.ranking,
                }
            )
            path.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
    return runs


def _codegen_name(chosen: dict[str, Any] | None) -> str | None:
    """The name the code generator exports: a compiled ``c:<name>`` is ``<name>``."""
    if chosen is None:
        return None
    return chosen["registry_solver"].removeprefix("c:")


__all__ = [
    "PROGRESS_DELAY_S",
    "SuiteRun",
    "make_reference",
    "run_bench",
    "run_suite",
]
