"""The anchors beside forcedist's exported solvers (issue 22, item 4), on requests the bench
does not use: the first ``--count`` feasible requests of a random suite drawn with ``--seed``,
their certified optima from the ``global`` solver, then per solver the callgrind instructions
of one solve (median and max), its C latency (the timing program, wall clock: it depends on
the machine's load) and how many of its judged answers are at the optimum by the bench's test.

    .venv/bin/python benchmarks/tools/anchor_counts.py [--model awiwi-index] [--count 120]
        [--seed 22] [--repeats 50]

Rows: ``anchor:casadi-sqp-qrqp-gn`` and ``anchor:daqp-gn-sqp`` (forcedist.codegen.anchors),
``c:realtime`` (the default exported solver) and ``c:realtime[single-start]``; forcedist's
answers are those of its C library in-process (``make_solver("c:realtime")``, the same
generated code). One JSON object on stdout; needs valgrind and a C compiler.
"""

from __future__ import annotations

import argparse
import dataclasses
import json

import numpy as np

from forcedist.bench.anchors import anchor_rows, reaches_optimum
from forcedist.bench.config import load_config
from forcedist.bench.reference import compute_optima
from forcedist.bench.suites import make_suite
from forcedist.codegen import c_timing
from forcedist.codegen.anchors import ANCHORS
from forcedist.judging import judge
from forcedist.models import get_model
from forcedist.solve import make_solver

#: forcedist's rows: label -> exported solver options
FORCEDIST = {"realtime": {}, "realtime[single-start]": {"multistart": False, "max_iter": 30}}


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--model", default="awiwi-index")
    parser.add_argument("--count", type=int, default=120)
    parser.add_argument("--seed", type=int, default=22)
    parser.add_argument("--repeats", type=int, default=50)
    args = parser.parse_args()
    model, cfg = get_model(args.model), load_config()
    params = {**cfg.suite("random"), "n": 2 * args.count}
    suite = make_suite("random", model, params, args.seed)
    suite = dataclasses.replace(suite, cases=[c for c in suite.cases if c.feasible][: args.count])
    requests = [c.request for c in suite.cases]
    optima = compute_optima(model, requests)
    best = {c.index: o for c, o in zip(suite.cases, optima, strict=True)}
    cfg = dataclasses.replace(
        cfg, compiled={**cfg.compiled, "anchors": list(ANCHORS), "repeats": args.repeats}
    )
    notes: list[str] = []
    rows = anchor_rows(model, suite, cfg, best, notes)
    reached = reaches_optimum(cfg)
    for label, options in FORCEDIST.items():
        t = c_timing(model, "realtime", requests, args.repeats, options=options)
        solver = make_solver("c:realtime", model, "7.6", options)
        results = [solver.run(r) for r in requests]
        t["at_optimum"] = sum(
            bool(res.success and reached(judge(model, r, res.f), o.objective))
            for r, res, o in zip(requests, results, optima, strict=True)
        )
        t["optima_known"] = sum(bool(np.isfinite(o.objective)) for o in optima)
        rows[f"c:{label}"] = t
    keys = ("instructions_median", "instructions_max", "median_us", "p99_us", "at_optimum")
    table = {name: {k: row.get(k) for k in (*keys, "optima_known")} for name, row in rows.items()}
    print(
        json.dumps(
            {
                "model": model.name,
                "requests": len(requests),
                "seed": args.seed,
                "certified": sum(o.certified for o in optima),
                "multimodal": sum(o.multimodal for o in optima),
                "notes": notes,
                "rows": table,
            },
            indent=1,
        )
    )


if __name__ == "__main__":
    main()
