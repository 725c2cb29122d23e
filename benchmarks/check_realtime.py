"""The acceptance check of the exact real-time solver (solvers issue): on N seeded random
feasible requests (forcedist.sampling: torques from forces in [15, 100] N; diagonal, full and
1.5 K_q(f) desired stiffness), the ``realtime`` objective of (7.6) against IPOPT's.

    .venv/bin/python benchmarks/check_realtime.py [--model awiwi-index] [--n 500] [--seed 0]
    python -m forcedist.benchmarks.check_realtime ...     (installed: the same script)

Bar: within 1e-6 relative (or 1e-9 absolute) of IPOPT in >= 99% of requests, never worse than
1e-3 relative (or 1e-9 absolute: K_des achievable, objective ~0), tau_error <= 1e-9 Nm and
bound_violation == 0 on all. Exit status 1 if missed.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from forcedist.models import get_model
from forcedist.sampling import random_requests
from forcedist.solve import make_solver


def main() -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--model", default="awiwi-index")
    parser.add_argument("--n", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    model = get_model(args.model)
    q_range = 0.0 if model.constant_coupling else 0.4
    requests = random_requests(model, args.n, args.seed, q_range=q_range)
    ours_solver, ipopt = make_solver("realtime", model), make_solver("ipopt", model)
    excess, tau_err, bound, iters, statuses, ref_objective = [], [], [], [], [], []
    for req in requests:
        ours, ref = ours_solver.run(req), ipopt.run(req)
        if ours.metrics is None or ref.metrics is None:  # invalid input: none is sampled
            raise RuntimeError(f"request {req.id}: {ours.error or ref.error}")
        a, b = ours.metrics.objective, ref.metrics.objective
        excess.append((a - b, (a - b) / b if b > 0 else 0.0))
        ref_objective.append(b)
        tau_err.append(ours.metrics.tau_error)
        bound.append(ours.metrics.bound_violation)
        iters.append(ours.iterations)
        statuses.append(str(ours.status))
    abs_ex, rel_ex = np.array(excess).T
    close = (rel_ex <= 1e-6) | (abs_ex <= 1e-9)
    ok = (
        close.mean() >= 0.99
        and np.all((rel_ex <= 1e-3) | (abs_ex <= 1e-9))
        and max(tau_err) <= 1e-9
        and max(bound) == 0.0
    )
    print(f"model {model.name}, {args.n} requests, seed {args.seed}")
    print(f"within 1e-6 rel or 1e-9 abs of IPOPT: {close.sum()}/{args.n} ({close.mean():.2%})")
    ref = np.array(ref_objective)
    big = ref > 1e-6  # below, K_des is (nearly) achievable and relative excess meaningless
    print(
        f"objective excess over IPOPT: max rel {rel_ex[big].max(initial=0):.3e} "
        f"({big.sum()} requests with objective > 1e-6), max abs {abs_ex[~big].max(initial=0):.3e} "
        f"({(~big).sum()} with objective <= 1e-6), max abs overall {abs_ex.max():.3e}"
    )
    print(f"better than IPOPT by > 1e-6 rel: {(rel_ex < -1e-6).sum()} requests")
    print(f"max tau_error {max(tau_err):.3e} Nm, max bound_violation {max(bound)} N")
    print(f"statuses: { {s: statuses.count(s) for s in sorted(set(statuses))} }")
    print(f"iterations: median {np.median(iters):g}, max {max(iters)}")
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
