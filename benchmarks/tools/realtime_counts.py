"""Instruction counts of the exported exact solver per kind of request (issue 14): callgrind
counts of one ``fd_solve`` each, on the bench's suites of one model, and the worst-case bound
of :func:`forcedist.codegen.c_timing`; deterministic, so they hold on any x86-64 machine.

    .venv/bin/python benchmarks/tools/realtime_counts.py [--model awiwi-index] [--solver realtime]
        [--option k=v ...]

Rows: feasible requests of the random suite (cold), its infeasible torques plus as many again
from the same generator with every torque made infeasible (the fallback), the trajectory suite
warm-started from the previous tick's answer, the stress suite (cold), and the bound (every
iteration of the cap and the fallback, times the margin). Median and max per row, and the
median C latency (the timing program, 20 repeats: wall clock, so it depends on the machine's
load); one JSON object on stdout; needs valgrind and a C compiler.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np

from forcedist.bench.config import load_config
from forcedist.bench.suites import make_suite
from forcedist.codegen import c_timing, compiled_package
from forcedist.codegen.timing import instruction_counts, vector_timing
from forcedist.exported import resolve_export
from forcedist.models import get_model


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--model", default="awiwi-index")
    parser.add_argument("--solver", default="realtime", help="an exported (7.6) solver")
    parser.add_argument("--option", action="append", default=[], help="solver option k=v")
    args = parser.parse_args()
    model, cfg = get_model(args.model), load_config()
    options = dict(pair.split("=", 1) for pair in args.option)
    r = resolve_export(args.solver, options)
    pkg = compiled_package(model, r.key, r.formulation_options, r.options)
    random = make_suite("random", model, dict(cfg.suite("random")), cfg.seed)
    hard = make_suite(
        "random", model, {**cfg.suite("random"), "n": 100, "infeasible_share": 1.0}, cfg.seed + 1
    )
    feasible = [c.request for c in random.cases if c.feasible]
    infeasible = [c.request for c in random.cases + hard.cases if not c.feasible]
    trajectory = make_suite("trajectory", model, cfg.suite("trajectory"), cfg.seed).cases
    trajectory = [c.request for c in trajectory]
    stress = [c.request for c in make_suite("stress", model, cfg.suite("stress"), cfg.seed).cases]
    warm, prev = [], None
    for req in trajectory:  # the previous tick's answer of the same functions (= C to 1e-9 N)
        warm.append((req, prev))
        q = model.q_nominal if req.q is None else req.q
        prev = pkg.functions.run(req.tau_des, req.K_des, q, prev)[0]
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, pairs in (
            ("feasible", [(q, None) for q in feasible]),
            ("infeasible", [(q, None) for q in infeasible]),
            ("trajectory_warm", warm),
            ("stress", [(q, None) for q in stress]),
        ):
            work = Path(tmp) / name
            work.mkdir()
            counts = instruction_counts(pkg, pairs, work)
            rows[name] = {
                "requests": len(counts),
                "median": float(np.median(counts)),
                "max": int(max(counts)),
                "c_median_us": vector_timing(pkg, pairs, work, 20)["median_ns"] / 1e3,
            }
    t = c_timing(model, args.solver, feasible, repeats=20, options=options)
    rows["bound"] = {"measured": t["instructions_worst_case"], "bound": t["instructions_bound"]}
    rows["c_median_us_feasible"] = t["median_us"]
    print(json.dumps({"model": model.name, "solver": r.key, "options": options, **rows}, indent=1))


if __name__ == "__main__":
    main()
