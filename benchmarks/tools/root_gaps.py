"""Why the real-time certificate stays at about a third of random requests (issue 22): per
feasible request, the relative gap (J - bound) / J of the certificate at the ``realtime``
answer (:func:`forcedist.kernel.certificate.certify`, the Lagrangian bound of the separable
hull relaxation), the tendons whose terms leave a gap (those inside their range whose law bends
against the residual), the linearised bound's certificate at the same answer
(:func:`forcedist.kernel.linearized.linearized_certify`: certified or not, its gap and its LPs),
and the nodes the certified ``global`` solver's tree needs for the same request (its envelope
and convexity bounds, a QP per node; without the linearised bound, which would answer at the
root). A real-time proof within one further local solve needs a root gap near the
certificate's tolerance (1e-6 relative); one line per request, then the summary.

    .venv/bin/python benchmarks/tools/root_gaps.py --model awiwi-index --suite random --count 40
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from forcedist.bench.config import load_config, resolve_model
from forcedist.bench.suites import make_suite
from forcedist.formulations.base import StiffnessOptions
from forcedist.kernel.certificate import certify, dual_bound, multipliers
from forcedist.kernel.linearized import linearized_certify
from forcedist.kernel.problem import KernelForm, Problem
from forcedist.models import get_model
from forcedist.solve import make_solver


def gapped_tendons(prob: Problem, f: np.ndarray) -> int:
    """The tendons whose term of the bound leaves a gap above 1e-9 J: the bound rises by a
    tendon's share when that tendon's force range shrinks to the answer's force."""
    lam = multipliers(prob, f)
    full = dual_bound(prob, f, lam)
    objective = prob.objective(prob.W.T @ (f - prob.f0))
    count = 0
    for i in range(prob.m):
        lo, hi = prob.f_min.copy(), prob.f_max.copy()
        lo[i] = hi[i] = f[i]
        shrunk = dual_bound(dataclasses.replace(prob, f_min=lo, f_max=hi), f, lam)
        count += shrunk - full > 1e-9 * max(objective, 1e-300)
    return count


def main() -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--model", default="awiwi-index")
    parser.add_argument("--suite", default="random")
    parser.add_argument("--count", type=int, default=40, help="feasible requests measured")
    args = parser.parse_args()
    cfg = load_config()
    model = get_model(resolve_model(args.model))
    suite = make_suite(args.suite, model, dict(cfg.suite(args.suite)), cfg.seed)
    form = KernelForm(model, StiffnessOptions())
    realtime = make_solver("realtime", model)
    tree = make_solver("global", model, options={"linearized": False})
    rows = []
    for case in [c for c in suite.cases if c.feasible][: args.count]:
        res = realtime.run(case.request)
        prob = form.problem(case.request)
        f = np.clip(res.f, model.f_min, model.f_max)
        objective = prob.objective(prob.W.T @ (f - prob.f0))
        cert = certify(prob, f, objective)
        lin = linearized_certify(prob, f, objective)
        ref = tree.run(case.request)
        nodes = (ref.info or {}).get("nodes")
        gap, lin_gap = cert.gap / max(objective, 1e-300), lin.gap / max(objective, 1e-300)
        tendons = gapped_tendons(prob, f) if not cert.certified else 0
        rows.append((cert.certified, gap, tendons, nodes, lin.certified, lin_gap, lin.lps))
        print(
            f"{case.request.id}: certified {cert.certified}, root gap {gap:.2e} J, tendons "
            f"with a gap {tendons}; linearised: certified {lin.certified}, gap {lin_gap:.2e} J, "
            f"{lin.lps} LPs; tree nodes {nodes} ({ref.optimality.value})",
            flush=True,
        )
    open_ = [r for r in rows if not r[0]]
    certified = len(rows) - len(open_)
    lin_certified = [r for r in rows if r[4]]
    print(
        f"{model.name} {args.suite}: {len(rows)} feasible requests, certified {certified}, by "
        f"the linearised bound {len(lin_certified)}"
    )
    if open_:
        gaps = np.array([r[1] for r in open_])
        nodes = np.array([r[3] for r in open_ if r[3] is not None])
        print(
            f"  not certified: root gap median {np.median(gaps):.2e} J (min {gaps.min():.2e}, max "
            f"{gaps.max():.2e}); tendons with a gap median {np.median([r[2] for r in open_]):g}; "
            f"tree nodes median {np.median(nodes):g} (min {nodes.min()}, max {nodes.max()})"
        )
    if rows:
        lps = np.array([r[6] for r in rows])
        print(f"  linearised bound: LPs median {np.median(lps):g}, max {lps.max()}")
        if lin_certified:
            lps = np.array([r[6] for r in lin_certified])
            print(f"  linearised, certified ones: LPs median {np.median(lps):g}, max {lps.max()}")
        still = np.array([r[5] for r in rows if not r[4]])
        if still.size:
            print(
                f"  not certified by the linearised bound: gap median {np.median(still):.2e} J "
                f"(min {still.min():.2e}, max {still.max():.2e})"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
