"""Seeded random feasible requests of the kind the solvers issue measures (issue 3): torques from
forces drawn uniformly in [15, 100] N; desired stiffness diagonal, full SPD, or 1.5 K_q(f) (the
eps-scaled target of chapter 8, errata 10), in turn. Shared by the tests and by
``check_realtime.py``."""

from __future__ import annotations

import numpy as np

from forcedist.model import HandModel
from forcedist.problem import Request

KINDS = ("diagonal", "full", "scaled")


def random_requests(
    model: HandModel, count: int, seed: int, vary_q: bool | None = None
) -> list[Request]:
    """``count`` feasible requests; ``vary_q`` (default: for a position-dependent coupling) draws
    q uniformly in [-0.4, 0.4] rad per joint."""
    rng = np.random.default_rng(seed)
    vary_q = not model.constant_coupling if vary_q is None else vary_q
    out = []
    for i in range(count):
        q = rng.uniform(-0.4, 0.4, model.n) if vary_q else None
        f = rng.uniform(15.0, 100.0, model.m)
        _, tau, K_f = model.evaluate(f, q)
        kind = KINDS[i % 3]
        if kind == "diagonal":
            K = np.diag(np.diag(K_f) * rng.uniform(0.5, 2.0, model.n))
        elif kind == "full":
            A = rng.normal(size=(model.n, model.n))
            K = np.linalg.norm(K_f) * (A @ A.T + 0.1 * np.eye(model.n)) / np.linalg.norm(A @ A.T)
        else:
            K = 1.5 * K_f
        out.append(Request(tau_des=tau, K_des=0.5 * (K + K.T), q=q, id=f"{kind}-{i}"))
    return out
