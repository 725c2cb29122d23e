"""Seeded requests for the solver tests (as chapter 8 and issue 3 describe them) and the IPOPT
reference on them."""

from __future__ import annotations

import numpy as np
import pytest

from forcedist import Request, get_model, make_solver
from forcedist.model import HandModel

KINDS = ("diagonal", "full", "scaled")


def random_requests(
    model: HandModel, count: int, seed: int, q_range: float = 0.0
) -> list[Request]:
    """Feasible requests: forces f uniform in [15, 100] N, tau = P(q)^T f, and K_des cycling
    through a diagonal matrix, a full SPD matrix (both of the magnitude of K_q(f), scaled by
    factors in [0.5, 2]), and 1.5 K_q(f) (eps = 1.5 of (8.2), as in the experiments of 8.4).
    ``q_range`` > 0 draws q uniform in [-q_range, q_range] (rad)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        f = rng.uniform(15.0, 100.0, model.m)
        q = rng.uniform(-q_range, q_range, model.n) if q_range > 0 else None
        _, tau, K = model.evaluate(f, q)
        kind = KINDS[i % 3]
        if kind == "diagonal":
            K_des = np.diag(np.diag(K) * rng.uniform(0.5, 2.0, model.n))
        elif kind == "full":
            Q = np.linalg.qr(rng.standard_normal((model.n, model.n)))[0]
            lam = np.linalg.eigvalsh(K) * rng.uniform(0.5, 2.0, model.n)
            K_des = Q @ np.diag(lam) @ Q.T
        else:
            K_des = 1.5 * K
        out.append(Request(tau_des=tau, K_des=0.5 * (K_des + K_des.T), q=q, id=f"{kind}-{i}"))
    return out


def ipopt_objectives(model: HandModel, requests: list[Request], **options) -> np.ndarray:
    """IPOPT's (7.6) objective on each request (the reference)."""
    ipopt = make_solver("ipopt", model, "7.6", options)
    return np.array([ipopt.run(r).metrics.objective for r in requests])


@pytest.fixture(scope="session")
def index_model() -> HandModel:
    return get_model("awiwi-index")


@pytest.fixture(scope="session")
def index_requests(index_model: HandModel) -> list[Request]:
    return random_requests(index_model, 12, seed=3)


@pytest.fixture(scope="session")
def index_reference(index_model: HandModel, index_requests: list[Request]) -> np.ndarray:
    return ipopt_objectives(index_model, index_requests)
