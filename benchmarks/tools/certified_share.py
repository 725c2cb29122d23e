"""The share of feasible suite requests whose first local answer (``realtime`` with
``multistart = false``) the cheap certificate of :mod:`forcedist.kernel.certificate` certifies
(issue 22), against the certified references of benchmarks/reference/ (requests without a
certified entry are left out and counted): per model and suite, the certified share, the
share at the optimum of the single start, of the default multi-start and of "certify or
search" (the single start where certified, else the multi-start), the iterations (step calls)
of the default and of certify-or-search, and the soundness check (no bound above J*).

    .venv/bin/python benchmarks/tools/certified_share.py --model awiwi-index \
        --suite random trajectory stress
"""

from __future__ import annotations

import argparse

import numpy as np

from forcedist.bench.config import REFERENCE_DIR, load_config, resolve_model
from forcedist.bench.metrics import suboptimality
from forcedist.bench.reference import cache_path, load_cache
from forcedist.bench.suites import make_suite
from forcedist.kernel import KernelForm
from forcedist.kernel.certificate import certify
from forcedist.models import get_model
from forcedist.problem import Status
from forcedist.solve import make_solver


def measure(model_name: str, suite_name: str) -> dict:
    cfg = load_config()
    model = get_model(resolve_model(model_name))
    suite = make_suite(suite_name, model, dict(cfg.suite(suite_name)), cfg.seed)
    cache = load_cache(cache_path(REFERENCE_DIR, model, suite_name))
    single = make_solver("realtime", model, options={"multistart": False})
    multi = make_solver("realtime", model)
    form = KernelForm(model, single.formulation_options)
    rows, left_out, prev_s, prev_m = [], 0, None, None
    for case in suite.cases:
        chained = suite.chained
        rs = single.run(case.request, prev_s if chained else None)
        rm = multi.run(case.request, prev_m if chained else None)
        prev_s, prev_m = rs.f, rm.f
        if not case.feasible:
            continue
        entry = cache.get(case.request.id)
        if entry is None or entry["hash"] != case.fingerprint or not entry["certified"]:
            left_out += 1
            continue
        J_star = entry["objective"]

        def at(result, J_star: float = J_star) -> bool:
            m = result.metrics
            return (
                result.status == Status.SOLVED
                and m is not None
                and suboptimality(m.objective, J_star, cfg.subopt_floor) <= cfg.subopt_tol
            )

        cert = None
        if rs.status == Status.SOLVED and rs.metrics is not None:
            prob = form.problem(case.request.validated(model.n))
            cert = certify(prob, rs.f, rs.metrics.objective)
        ok = cert is not None and cert.certified
        rows.append(
            {
                "certified": ok,
                "sound": cert is None or cert.lower_bound <= J_star + 1e-9 * (1 + abs(J_star)),
                "at_single": at(rs),
                "at_multi": at(rm),
                "at_after": at(rs) if ok else at(rm),
                "it_multi": rm.iterations,
                "it_after": rs.iterations if ok else rm.iterations,
            }
        )

    def share(key: str) -> float:
        return float(np.mean([r[key] for r in rows])) if rows else float("nan")

    return {
        "model": model.name,
        "suite": suite_name,
        "requests": len(rows),
        "left_out": left_out,
        "certified": share("certified"),
        "unsound": sum(not r["sound"] for r in rows),
        "at_single": share("at_single"),
        "at_multi": share("at_multi"),
        "at_after": share("at_after"),
        "it_multi_median": float(np.median([r["it_multi"] for r in rows])),
        "it_after_median": float(np.median([r["it_after"] for r in rows])),
        "it_multi_mean": share("it_multi"),
        "it_after_mean": share("it_after"),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--model", default="awiwi-index")
    parser.add_argument("--suite", nargs="+", default=["random"])
    args = parser.parse_args()
    bad = 0
    for suite_name in args.suite:
        r = measure(args.model, suite_name)
        bad += r["unsound"]
        print(
            f"{r['model']} {r['suite']}: {r['requests']} requests ({r['left_out']} left out), "
            f"certified {r['certified']:.1%}, unsound {r['unsound']}; at optimum: single "
            f"{r['at_single']:.1%}, multi-start {r['at_multi']:.1%}, certify-or-search "
            f"{r['at_after']:.1%}; iterations median/mean: multi-start {r['it_multi_median']:g}"
            f"/{r['it_multi_mean']:.1f}, certify-or-search {r['it_after_median']:g}"
            f"/{r['it_after_mean']:.1f}",
            flush=True,
        )
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
