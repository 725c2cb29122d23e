"""The acceptance check of the exact real-time solver (issue 12, item 3): on the benchmark's
suites (benchmarks/suites.toml; the trajectory tick by tick, warm-started from the previous
tick's forces, as the bench runs it), the share of feasible requests at which ``realtime`` (and
the same algorithm as compiled C, ``c:realtime``) reaches the certified global optimum of (7.6)
of the cached reference (benchmarks/reference/<model>-<suite>.json, made by
``forcedist bench --make-reference``; requests without a certified entry are left out and
counted).

    .venv/bin/python benchmarks/tools/check_realtime.py --model awiwi-thumb \
        --suite random multimodal
        [--solvers realtime,c:realtime] [--option multistart=false --option max_iter=30]

``--sample K``: for a suite without a cached reference (the thumb's trajectory: ``global`` takes
seconds per tick there), the certified optimum of every K-th feasible request is computed here.

"At the optimum" is the bench's: success (solved, torque and bounds within the bench's
tolerances) and suboptimality (J - J*) / max(J*, subopt_floor) <= subopt_tol. Bar: >= 99 % of
the certified requests of every suite at the optimum, tau_error <= 1e-9 Nm and bound_violation
== 0 on every solved one. Prints one line per solver and suite (share, iterations median and
max, statuses, worst suboptimality, forces steps between ticks on the trajectory); exit status
1 if the bar is missed. The C instruction counts and the worst-case bound:
``benchmarks/tools/realtime_counts.py``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter

import numpy as np

from forcedist.bench.config import REFERENCE_DIR, BenchConfig, load_config, resolve_model
from forcedist.bench.metrics import suboptimality
from forcedist.bench.reference import cache_path, load_cache
from forcedist.bench.suites import Case, make_suite
from forcedist.model import HandModel
from forcedist.models import get_model
from forcedist.problem import Result, Status
from forcedist.solve import make_solver


def _option(text: str) -> tuple[str, object]:
    key, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(f"--option {text!r}: expected KEY=VALUE")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value


#: certified optima computed here (--sample), by (model, suite, request id)
_COMPUTED: dict[tuple[str, str, str], dict | None] = {}


class _Reference:
    """The certified optima of one suite's feasible requests: the cached ones (made for this
    request, certified) and, with ``sample`` > 0, of every ``sample``-th request without one,
    computed here (``global``, serial; once for all solvers of this run)."""

    def __init__(self, model: HandModel, suite: str, sample: int) -> None:
        self.model, self.suite, self.sample = model, suite, sample
        self.cache = load_cache(cache_path(REFERENCE_DIR, model, suite))
        self.best = make_solver("global", model) if sample else None
        self.missing = 0

    def optimum(self, case: Case) -> dict | None:
        """``{"objective": J*, ...}`` of ``case``, or None when it has no certified optimum."""
        entry = self.cache.get(case.request.id)
        if entry is not None and entry["hash"] == case.fingerprint and entry["certified"]:
            return entry
        self.missing += 1
        if self.best is None or (self.missing - 1) % self.sample != 0:
            return None
        key = (self.model.name, self.suite, case.request.id)
        if key not in _COMPUTED:
            ref = self.best.run(case.request)
            J = ref.metrics.objective if ref.metrics is not None else None
            ok = ref.success and J is not None and ref.info["certified"]
            _COMPUTED[key] = {"objective": J} if ok else None
        return _COMPUTED[key]


def _row(result: Result, optimum: float, cfg: BenchConfig) -> dict:
    """One answer against its certified optimum: at the optimum (the bench's success and
    suboptimality bar), suboptimality, status, iterations, torque error, bound violation."""
    m = result.metrics
    success = (
        result.status == Status.SOLVED
        and m is not None
        and m.tau_error <= cfg.tau_tol
        and m.bound_violation <= cfg.bound_tol
    )
    sub = suboptimality(m.objective, optimum, cfg.subopt_floor) if m else np.inf
    return {
        "at": success and sub <= cfg.subopt_tol,
        "sub": sub,
        "status": str(result.status),
        "iterations": result.iterations,
        "tau_error": m.tau_error if m else np.inf,
        "bound": m.bound_violation if m else np.inf,
    }


def _measures(rows: list[dict]) -> dict:
    """The measures of the certified rows of one solver on one suite (after their count)."""
    at = np.array([r["at"] for r in rows])
    its = [r["iterations"] for r in rows]
    solved = [r for r in rows if r["status"] == "solved"]
    return {
        "at_optimum": int(at.sum()),
        "share": float(at.mean()) if rows else float("nan"),
        "subopt_max": max((r["sub"] for r in rows), default=float("nan")),
        "iterations_median": float(np.median(its)) if its else float("nan"),
        "iterations_max": max(its, default=0),
        "statuses": dict(Counter(r["status"] for r in rows)),
        "tau_error_max": max((r["tau_error"] for r in solved), default=0),
        "bound_max": max((r["bound"] for r in solved), default=0),
    }


def check(
    model_name: str, suite_name: str, solver_name: str, options: dict, sample: int = 0
) -> dict:
    """The measures of one solver on one suite against the certified reference; ``sample`` >
    0: for the feasible requests without a cached certified entry, the certified optimum of
    every ``sample``-th one is computed here (``global``, serial) and the others are left out."""
    cfg = load_config()
    model = get_model(resolve_model(model_name))
    suite = make_suite(suite_name, model, dict(cfg.suite(suite_name)), cfg.seed)
    solver = make_solver(solver_name, model, options=options)
    reference = _Reference(model, suite_name, sample)
    rows, previous, uncertified, steps = [], None, 0, []
    for case in suite.cases:
        result = solver.run(case.request, previous if suite.chained else None)
        if previous is not None and case.feasible:
            steps.append(float(np.abs(result.f - previous).max()))
        previous = result.f if np.all(np.isfinite(result.f)) else previous
        if not case.feasible:
            continue
        entry = reference.optimum(case)
        if entry is None:
            uncertified += 1
            continue
        rows.append(_row(result, entry["objective"], cfg))
    return {
        "model": model.name,
        "suite": suite_name,
        "solver": solver_name,
        "certified": len(rows),
        "uncertified": uncertified,
        **_measures(rows),
        "max_force_step": max(steps, default=0.0) if suite.chained else None,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--model", default="awiwi-index")
    parser.add_argument("--suite", nargs="+", default=["random"])
    parser.add_argument("--solvers", default="realtime,c:realtime")
    parser.add_argument("--option", type=_option, action="append", default=[])
    parser.add_argument(
        "--sample",
        type=int,
        default=0,
        help="without a cached reference: certify every SAMPLE-th request here (serial)",
    )
    parser.add_argument("--json", help="also write the measures to this file")
    args = parser.parse_args()
    options = dict(args.option)
    out, ok = [], True
    for suite_name in args.suite:
        for solver_name in args.solvers.split(","):
            r = check(args.model, suite_name, solver_name, options, args.sample)
            out.append(r)
            passed = r["share"] >= 0.99 and r["tau_error_max"] <= 1e-9 and r["bound_max"] == 0
            ok &= passed
            step = r["max_force_step"]
            step = "" if step is None else f", max force step {step:.3g} N"
            print(
                f"{r['model']} {r['suite']} {r['solver']}: at the certified optimum "
                f"{r['at_optimum']}/{r['certified']} ({r['share']:.1%}; {r['uncertified']} without "
                f"a certified reference), worst subopt {r['subopt_max']:.2e}, iterations median "
                f"{r['iterations_median']:g} max {r['iterations_max']}, statuses {r['statuses']}"
                f"{step}: {'PASS' if passed else 'FAIL'}",
                flush=True,
            )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
