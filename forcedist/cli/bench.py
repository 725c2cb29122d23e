"""``forcedist bench``: run the benchmark suites and write results/<suite>/.

Each suite folder gets ``results.csv`` (long format: one row per request x solver x
formulation), ``report.md``, ``summary.json`` and PNG figures. Runs resume by default: rows
already in the CSV are not run again, and rows are written as they finish, so an interrupted run
(Ctrl-C) loses at most the solve in progress; ``--fresh`` starts the CSV over instead.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from forcedist.bench.config import DEFAULT_CONFIG, REFERENCE_DIR, BenchConfig, load_config
from forcedist.bench.plan import describe, load_timings, planned_run, record_timing
from forcedist.bench.runner import SuiteRun, make_reference, run_bench
from forcedist.errors import UsageError
from forcedist.model import HandModel
from forcedist.models import get_model

#: the model of a run with --suite and no --model
DEFAULT_MODEL = "awiwi-index"


# over 60 lines by design: the command's flags as one flat list, in the order --help prints them
def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "bench",
        help="benchmark solvers and formulations; write results/",
        description="Run the benchmark suites (benchmarks/suites.toml) for every installed "
        "solver and formulation and write <out>/<suite>/: results.csv, report.md, "
        "summary.json and figures. Without options: the default suites on the default model "
        "into results/. Resumes by default: rows already in the CSV are skipped.",
    )
    p.add_argument(
        "--suite",
        "-s",
        default=None,
        help="comma-separated suites: random, trajectory, stress, or all "
        "(default: the default_runs of the configuration)",
    )
    p.add_argument(
        "--model",
        "-m",
        default=None,
        help="built-in model name or a model file (.toml, or an MJCF .xml) (default: the "
        f"default_runs of the configuration without --suite, {DEFAULT_MODEL} with it)",
    )
    p.add_argument("--solvers", default=None, help="comma-separated solver names or labels")
    p.add_argument("--formulations", default=None, help="comma-separated, e.g. 7.6,7.7")
    p.add_argument("--n", type=int, default=None, help="requests per suite (ticks: trajectory)")
    p.add_argument("--seed", type=int, default=None, help="suite seed (default: configuration)")
    p.add_argument("--out", default="results", help="output folder (default: results)")
    p.add_argument(
        "--quick", action="store_true", help="a small run: few requests per suite and solver"
    )
    p.add_argument(
        "--recommend",
        action="store_true",
        help="print the chosen solver and its ranking (every run of the random suite records "
        "it in <out>/recommendation.json)",
    )
    p.add_argument(
        "--fresh",
        action="store_true",
        help="start each suite's results.csv over instead of resuming (replaces that file)",
    )
    p.add_argument(
        "--make-reference",
        action="store_true",
        help="only recompute the certified global (7.6) optima of the suites (solver "
        "'global', on Dask) and store them in benchmarks/reference/; runs no benchmark",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="with --make-reference: the dask.distributed scheduler to run on (e.g. "
        "tcp://host:8786; its workers need forcedist and the model files); default: a local "
        "cluster of one worker process per core",
    )
    p.add_argument("--config", default=str(DEFAULT_CONFIG), help="benchmark configuration (TOML)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--plan",
        action="store_true",
        help="print what would run (requests x configurations per model and suite) and the "
        "estimate from the last measured runs in <out>/timings.json, then stop",
    )
    p.set_defaults(run=run)


def _list(value: str | None, flag: str) -> list[str] | None:
    """The comma-separated names of a flag; None when it is not given, an error when it is
    given and names none (``--suite ""`` is not the default)."""
    if value is None:
        return None
    items = [v.strip() for v in value.split(",") if v.strip()]
    if not items:
        raise UsageError(f"{flag} names nothing: give comma-separated names or leave it out")
    return items


def run(args: argparse.Namespace) -> int:
    cfg = load_config(args.config)
    names, solvers, formulations = (
        _list(args.suite, "--suite"),
        _list(args.solvers, "--solvers"),
        _list(args.formulations, "--formulations"),
    )
    _check_flags(args)
    if args.quick:
        cfg = cfg.quick_run()
    plan = _plan(args, cfg, names)
    models = {name: get_model(name) for name, _ in plan}
    out = Path(args.out)
    if args.make_reference:
        for name, suites in plan:
            _make_references(args, cfg, models[name], suites)
        return 0
    sizes = {
        (name, suite): planned_run(
            models[name],
            suite,
            cfg,
            solvers=solvers,
            formulations=formulations,
            n=args.n,
            quick=args.quick,
        )
        for name, suites in plan
        for suite in suites
    }
    print("\n".join(describe(list(sizes.values()), load_timings(out))), flush=True)
    if args.plan:
        return 0
    started: set[str] = set()  # --fresh restarts a suite's CSV once, not for every model
    for name, suites in plan:
        model = models[name]
        for suite in suites:
            t0 = time.monotonic()
            (r,) = run_bench(
                model,
                [suite],
                cfg,
                out=out,
                command=_command(args),
                solvers=solvers,
                formulations=formulations,
                n=args.n,
                seed=args.seed,
                fresh=args.fresh and suite not in started,
                reference_dir=REFERENCE_DIR,
                progress=not args.no_progress,
            )
            started.add(suite)
            record_timing(out, sizes[name, suite], r.rows_run, r.rows_s, time.monotonic() - t0)
            print(f"{suite} on {name}: wrote {r.folder}/ (report.md, summary.json, results.csv)")
            if args.recommend and suite == cfg.recommend_suite:
                _print_recommendation(r, model.name, cfg.recommend_budget, args.out)
    return 0


def _check_flags(args: argparse.Namespace) -> None:
    """The flags that do not go together, refused before anything is read."""
    if args.scheduler and not args.make_reference:
        raise UsageError(
            "--scheduler ADDRESS goes with --make-reference (latency rows are measured here)"
        )
    if args.quick and args.make_reference:
        raise UsageError("--make-reference stores the full reference; drop --quick")


def _plan(
    args: argparse.Namespace, cfg: BenchConfig, names: list[str] | None
) -> list[tuple[str, list[str]]]:
    """(model, suites) to run: the configuration's default runs without --model and --suite;
    with --recommend, the recommendation's suite too; every suite checked to exist."""
    if args.model is None and args.suite is None:
        plan = [(model, list(suites)) for model, suites in cfg.default_runs]
    else:
        suites = names or list(cfg.default_runs[0][1])
        plan = [(args.model or DEFAULT_MODEL, list(cfg.suites) if suites == ["all"] else suites)]
    for _, suites in plan:
        if args.recommend and cfg.recommend_suite not in suites:
            suites.append(cfg.recommend_suite)
        for s in suites:
            cfg.suite(s)
    return plan


def _command(args: argparse.Namespace) -> str:
    """The command line a report says it was written by."""
    command = "forcedist bench" + (" --quick" if args.quick else "")
    if args.suite:
        command += f" --suite {args.suite}"
    if args.model:
        command += f" --model {args.model}"
    return command


def _make_references(
    args: argparse.Namespace, cfg: BenchConfig, model: HandModel, suites: list[str]
) -> None:
    for path in make_reference(
        model,
        suites,
        cfg,
        n=args.n,
        seed=args.seed,
        directory=REFERENCE_DIR,
        scheduler=args.scheduler,
        progress=not args.no_progress,
    ):
        print(f"wrote {path}")


def _pct(x: float) -> str:
    return "    —" if math.isnan(x) else f"{100 * x:5.1f}%"


def _print_recommendation(run: SuiteRun, model: str, budget: str, out: str) -> None:
    print(f"\nranking on {model} ({budget} budget at the configured latency quantile):")
    for e in run.ranking:
        ok = "meets" if e["meets_budget"] else "misses"
        print(
            f"  {e['solver']:<24} ({e['formulation']})  {ok} budget  "
            f"latency {e['latency_us']:9.1f} us  at optimum {_pct(e['at_optimum'])}  "
            f"success {_pct(e['success_rate'])}  stiffness rel {e['stiffness_rel_median']:.3g}"
        )
    c = run.recommendation
    if c is None:
        print(f"\nno configuration meets the {budget} budget")
    else:
        print(f"\nthe chosen solver: {c['solver']} ({c['formulation']})")
    print(f"recorded in {out}/recommendation.json")


__all__ = [
    "DEFAULT_MODEL",
    "add_parser",
    "run",
]
