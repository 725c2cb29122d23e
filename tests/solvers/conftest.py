"""Request sets for the solver tests (the shared seeded generator of :mod:`forcedist.sampling`,
plus torques at the corners of the force box) and the IPOPT reference on them."""

from __future__ import annotations

import numpy as np
import pytest

from forcedist import Request, get_model, make_solver
from forcedist.model import HandModel
from forcedist.sampling import random_requests


def vertex_requests(model: HandModel, count: int, seed: int, q_range: float = 0.0) -> list[Request]:
    """Feasible torques near the corners of the force box (each force within 2 N of f_min or
    f_max, some exactly at a bound), where torque-only methods must handle active bounds."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        at_max = rng.random(model.m) < 0.5
        f = np.where(at_max, model.f_max, model.f_min) + np.where(at_max, -1, 1) * rng.uniform(
            0, 2, model.m
        ) * (i % 2)
        q = rng.uniform(-q_range, q_range, model.n) if q_range > 0 else None
        _, tau, K = model.evaluate(f, q)
        out.append(Request(tau_des=tau, K_des=K, q=q, id=f"vertex-{i}"))
    return out


def ipopt_objectives(model: HandModel, requests: list[Request], **options: object) -> np.ndarray:
    """IPOPT's objective of (7.6) on each request (the reference; ``options`` such as norm)."""
    ipopt = make_solver("ipopt", model, "7.6", dict(options))
    results = [ipopt.run(r) for r in requests]
    assert all(r.status == "solved" for r in results)
    key = "stiffness_error_max" if options.get("norm") == "max" else "objective"
    return np.array([getattr(r.metrics, key) for r in results])


@pytest.fixture(scope="session")
def ipopt_reference():
    """:func:`ipopt_objectives`."""
    return ipopt_objectives


@pytest.fixture(scope="session")
def index_model() -> HandModel:
    return get_model("awiwi-index")


@pytest.fixture(scope="session")
def thumb_model() -> HandModel:
    return get_model("awiwi-thumb")


@pytest.fixture(scope="session")
def index_requests(index_model: HandModel) -> list[Request]:
    return random_requests(index_model, 12, seed=3)


@pytest.fixture(scope="session")
def index_reference(index_model: HandModel, index_requests: list[Request]) -> np.ndarray:
    return ipopt_objectives(index_model, index_requests)


@pytest.fixture(scope="session")
def thumb_requests(thumb_model: HandModel) -> list[Request]:
    return random_requests(thumb_model, 6, seed=4, q_range=0.3)


@pytest.fixture(scope="session")
def thumb_reference(thumb_model: HandModel, thumb_requests: list[Request]) -> np.ndarray:
    return ipopt_objectives(thumb_model, thumb_requests)


@pytest.fixture(scope="session")
def vertex_sets(index_model: HandModel, thumb_model: HandModel) -> dict[str, list[Request]]:
    return {
        "awiwi-index": vertex_requests(index_model, 10, seed=5),
        "awiwi-thumb": vertex_requests(thumb_model, 10, seed=6, q_range=0.3),
    }


@pytest.fixture(scope="session")
def infeasible() -> Request:
    """50 Nm at every joint: about ten times what the force limits allow on the built-in
    models (moment arms <= 9 mm, forces <= 120 N)."""
    return Request(tau_des=np.full(4, 50.0), K_des=np.eye(4), id="infeasible")
