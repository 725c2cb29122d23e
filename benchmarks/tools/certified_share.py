"""Certify or search (issue 22) on the benchmark's suites: per model and suite, the share of
feasible requests whose ``realtime`` answer is labelled ``certified`` (the single start's
answer, certified by :mod:`forcedist.kernel.certificate`; no further start ran), the share at
the certified optimum of the cached references (benchmarks/reference/; requests without a
certified entry are left out and counted), the iterations (step calls) of the solver and of the
single start, and the soundness check: no lower bound above J*, no certified answer above J* by
more than its gap. The trajectory is solved tick by tick, warm-started, as the bench runs it.

    .venv/bin/python benchmarks/tools/certified_share.py --model awiwi-index \
        --suite random trajectory stress [--solver active-set] [--option boxes=0 ...]

(``--option boxes=0``: the Lagrangian bound alone, as before the box search of issue 22.)
"""

from __future__ import annotations

import argparse

import numpy as np

from forcedist.bench.config import REFERENCE_DIR, load_config, resolve_model
from forcedist.bench.metrics import suboptimality
from forcedist.bench.reference import cache_path, load_cache
from forcedist.bench.suites import make_suite
from forcedist.models import get_model
from forcedist.problem import Optimality, Status
from forcedist.solve import make_solver


def measure(
    model_name: str, suite_name: str, solver_name: str, options: dict | None = None
) -> dict:
    cfg = load_config()
    model = get_model(resolve_model(model_name))
    suite = make_suite(suite_name, model, dict(cfg.suite(suite_name)), cfg.seed)
    cache = load_cache(cache_path(REFERENCE_DIR, model, suite_name))
    solver = make_solver(solver_name, model, options=options or {})
    single = make_solver(solver_name, model, options={**(options or {}), "multistart": False})
    rows, left_out, prev, prev_single = [], 0, None, None
    for case in suite.cases:
        res = solver.run(case.request, prev if suite.chained else None)
        one = single.run(case.request, prev_single if suite.chained else None)
        prev, prev_single = res.f, one.f
        if not case.feasible:
            continue
        entry = cache.get(case.request.id)
        if entry is None or entry["hash"] != case.fingerprint or not entry["certified"]:
            left_out += 1
            continue
        J_star, m = entry["objective"], res.metrics
        assert m is not None
        certified = res.optimality == Optimality.CERTIFIED
        bound = res.lower_bound
        rows.append(
            {
                "certified": certified,
                "unsound": (bound is not None and bound > J_star + 1e-9 * (1 + abs(J_star)))
                or (certified and m.objective - J_star > (res.gap or 0.0) + 1e-12),
                "at": res.status == Status.SOLVED
                and suboptimality(m.objective, J_star, cfg.subopt_floor) <= cfg.subopt_tol,
                "iterations": res.iterations,
                "single": one.iterations,
            }
        )

    def share(key: str) -> float:
        return float(np.mean([r[key] for r in rows])) if rows else float("nan")

    its = [r["iterations"] for r in rows]
    return {
        "model": model.name,
        "suite": suite_name,
        "requests": len(rows),
        "left_out": left_out,
        "certified": share("certified"),
        "unsound": sum(r["unsound"] for r in rows),
        "at_optimum": share("at"),
        "iterations_median": float(np.median(its)) if its else float("nan"),
        "iterations_mean": share("iterations"),
        "single_mean": share("single"),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--model", default="awiwi-index")
    parser.add_argument("--suite", nargs="+", default=["random"])
    parser.add_argument("--solver", default="realtime")
    parser.add_argument("--option", action="append", default=[], help="solver option k=v")
    args = parser.parse_args()
    options = dict(pair.split("=", 1) for pair in args.option)
    bad = 0
    for suite_name in args.suite:
        r = measure(args.model, suite_name, args.solver, options)
        bad += r["unsound"]
        print(
            f"{r['model']} {r['suite']} {args.solver} {options or ''}: {r['requests']} requests "
            f"({r['left_out']} left out), certified {r['certified']:.1%}, unsound "
            f"{r['unsound']}, at optimum {r['at_optimum']:.1%}, iterations median "
            f"{r['iterations_median']:g} mean {r['iterations_mean']:.1f} (single start mean "
            f"{r['single_mean']:.1f})",
            flush=True,
        )
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
