"""Seeded random requests, the one generator that tests, scripts and benchmarks share.

A feasible request draws forces f uniformly in ``force_range`` (default [15, 100] N, inside the
limits), sets tau_des = P(q)^T f, and a desired stiffness of one of three kinds:

- ``diag``:   a diagonal K_des with entries uniform in the (positive) diagonal range of K_q
              at the force limits, at q_nominal;
- ``full``:   a random symmetric positive definite K_des of the same scale;
- ``scaled``: eps K_q(f) with eps = 1.5 as in the experiments of chapter 8 (8.2).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from forcedist.errors import FieldError
from forcedist.model import HandModel
from forcedist.problem import Request

KINDS = ("diag", "full", "scaled")


def random_requests(
    model: HandModel,
    count: int,
    seed: int = 0,
    kinds: Sequence[str] = KINDS,
    force_range: tuple[float, float] = (15.0, 100.0),
    q_range: float = 0.0,
    eps: float = 1.5,
) -> list[Request]:
    """``count`` feasible requests cycling through ``kinds``; joint positions uniform in
    q_nominal +- ``q_range`` (rad) for position-dependent couplings."""
    rng = np.random.default_rng(seed)
    k_at_limits = [
        np.diag(model.evaluate(f, model.q_nominal)[2]) for f in (model.f_min, model.f_max)
    ]
    # the derivative term of (7.1) can make a diagonal entry fall with force (the thumb's base):
    # draw desired stiffnesses from the positive part of the range
    hi_k = np.maximum(np.maximum(*k_at_limits), 1e-3)
    lo_k = np.clip(np.minimum(*k_at_limits), 0.05 * hi_k, None)
    requests = []
    for i in range(count):
        q = model.q_nominal + rng.uniform(-q_range, q_range, model.n)
        f = rng.uniform(*force_range, model.m)
        _, tau, K = model.evaluate(f, q)
        kind = kinds[i % len(kinds)]
        if kind == "diag":
            K_des = np.diag(rng.uniform(lo_k, hi_k))
        elif kind == "full":
            A = rng.normal(size=(model.n, model.n))
            scale = np.sqrt(rng.uniform(lo_k, hi_k))
            K_des = np.outer(scale, scale) * (A @ A.T / model.n + 0.5 * np.eye(model.n)) / 1.5
        elif kind == "scaled":
            K_des = eps * K
        else:
            raise ValueError(f"unknown stiffness kind {kind!r}; known: {', '.join(KINDS)}")
        requests.append(
            Request(tau_des=tau, K_des=K_des, q=q if q_range else None, id=f"{kind}-{seed}-{i}")
        )
    return requests


def _smoothstep(x: np.ndarray) -> np.ndarray:
    """The quintic smoothstep 6x^5 - 15x^4 + 10x^3 on [0, 1] (C2 joins)."""
    x = np.clip(x, 0.0, 1.0)
    return x**3 * (10.0 - 15.0 * x + 6.0 * x * x)


def closure(
    t: np.ndarray, knots: Sequence[Sequence[float]], where: str = "suites.trajectory.profile"
) -> np.ndarray:
    """The grasp closure s(t) in [0, 1]: the (time, value) knots joined by smoothsteps (the
    benchmark's trajectory suite and the closed-loop load); ``where`` names the knots' field in
    the error for knots that do not increase in time."""
    times = np.array([k[0] for k in knots], float)
    values = np.array([k[1] for k in knots], float)
    if times.size < 2 or np.any(np.diff(times) <= 0):
        raise FieldError(where, "needs increasing times, two or more")
    j = np.clip(np.searchsorted(times, t, side="right") - 1, 0, times.size - 2)
    x = (t - times[j]) / (times[j + 1] - times[j])
    return values[j] + (values[j + 1] - values[j]) * _smoothstep(x)


__all__ = [
    "KINDS",
    "closure",
    "random_requests",
]
