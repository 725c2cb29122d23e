"""The benchmark suites: seeded, reproducible request sets built from the parameters in
``benchmarks/suites.toml``.

- ``random``: :func:`forcedist.sampling.random_requests` (torques from forces drawn in the force
  range; diagonal, full SPD and eps-scaled K_des, chapter 8 (8.2)), with a share of requests
  whose torque is replaced by one beyond the largest feasible torque along a random direction.
- ``trajectory``: a grasp and release at the control rate (desired torque, stiffness and, for a
  position-dependent coupling such as the thumb's, the joint position q(t)), run tick by tick
  with warm starts.
- ``stress``: torques near the limit of what the force bounds allow, desired stiffness far
  outside the achievable range, and optima with nearly active force bounds.
- ``multimodal``: random requests on which (7.6) has two or more local minima (found by the
  global solver's local searches), to measure which solvers end in a non-global one.

Every request is labelled ``expected`` = solved or infeasible_torque by the torque-feasibility
LP of :mod:`forcedist.feasibility` (never by a solver).
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import linprog

from forcedist.bench.config import _get
from forcedist.errors import FieldError
from forcedist.feasibility import TORQUE_TOL, closest_torque_forces
from forcedist.formulations.base import StiffnessOptions
from forcedist.kernel import KernelForm, local_minima
from forcedist.model import HandModel
from forcedist.problem import Request, Status
from forcedist.sampling import closure, random_requests


@dataclass(frozen=True, eq=False)
class Case:
    """One request of a suite, with its position in the suite and its stiffness kind."""

    index: int
    request: Request
    kind: str
    expected: Status

    @property
    def feasible(self) -> bool:
        return self.expected == Status.SOLVED

    @property
    def fingerprint(self) -> str:
        """A short hash of the request data (10 significant digits), to detect a CSV or a
        cached reference made from other requests."""
        r = self.request
        parts = [r.tau_des, r.K_des.ravel(), [] if r.q is None else r.q]
        text = ",".join(f"{x:.10g}" for part in parts for x in np.ravel(part))
        return hashlib.sha1(text.encode()).hexdigest()[:12]


@dataclass(frozen=True)
class Suite:
    name: str
    cases: list[Case]
    #: solved tick by tick, each warm-started from the previous tick's forces
    chained: bool
    rate_hz: float | None = None


def max_torque_along(model: HandModel, q: np.ndarray | None, direction: np.ndarray) -> float:
    """The largest t with t * direction a feasible torque at q (an LP over in-bounds forces)."""
    P = model.P(q)
    c = np.zeros(model.m + 1)
    c[-1] = -1.0
    A_eq = np.hstack([P.T, -direction[:, None]])
    bounds = [*zip(model.f_min, model.f_max, strict=True), (0.0, None)]
    res = linprog(c, A_eq=A_eq, b_eq=np.zeros(model.n), bounds=bounds, method="highs")
    if res.status != 0:
        raise RuntimeError(f"max-torque LP failed: {res.message}")
    return float(res.x[-1])


def _unit(rng: np.random.Generator, n: int) -> np.ndarray:
    d = rng.normal(size=n)
    return d / np.linalg.norm(d)


def _pair(params: dict[str, Any], key: str, where: str) -> tuple[float, float]:
    value = _get(params, key, list, where)
    if len(value) != 2 or not all(isinstance(v, int | float) for v in value):
        raise FieldError(f"{where}.{key}", "must be a pair of numbers [low, high]")
    return float(value[0]), float(value[1])


def _q(model: HandModel, rng: np.random.Generator, q_range: float) -> np.ndarray | None:
    """A random joint position for a position-dependent coupling; None for a constant one."""
    if model.constant_coupling:
        return None
    return model.q_nominal + rng.uniform(-q_range, q_range, model.n)


def _label(model: HandModel, index: int, request: Request, kind: str) -> Case:
    _, err = closest_torque_forces(model, model.P(request.q), request.tau_des)
    expected = Status.SOLVED if err <= TORQUE_TOL else Status.INFEASIBLE_TORQUE
    return Case(index, request, kind, expected)


def _random_requests(
    model: HandModel, params: dict[str, Any], count: int, seed: int, where: str
) -> list[Request]:
    """``count`` seeded random requests drawn with the suite's ``kinds``, ``force_range``,
    ``q_range`` (position-dependent couplings only) and ``eps``."""
    return random_requests(
        model,
        count,
        seed,
        kinds=tuple(_get(params, "kinds", list, where)),
        force_range=_pair(params, "force_range", where),
        q_range=0.0 if model.constant_coupling else _get(params, "q_range", float, where),
        eps=_get(params, "eps", float, where),
    )


def random_suite(model: HandModel, params: dict[str, Any], seed: int) -> Suite:
    where = "suites.random"
    count = _get(params, "n", int, where)
    requests = _random_requests(model, params, count, seed, where)
    share = _get(params, "infeasible_share", float, where)
    lo, hi = _pair(params, "infeasible_factor", where)
    # a separate stream, so that request i is the same for every count
    rng = np.random.default_rng([seed, 1])
    cases = []
    for i, req in enumerate(requests):
        kind = req.id.split("-")[0]
        pick, d, factor = rng.random(), _unit(rng, model.n), rng.uniform(lo, hi)
        if pick < share:
            tau = factor * max_torque_along(model, req.q, d) * d
            req = Request(tau_des=tau, K_des=req.K_des, q=req.q, id=f"{req.id}-infeasible")
        cases.append(_label(model, i, req, kind))
    return Suite("random", cases, chained=False)


def trajectory_suite(model: HandModel, params: dict[str, Any], seed: int) -> Suite:
    where = "suites.trajectory"
    rate = float(_get(params, "rate_hz", int, where))
    ticks = suite_size("trajectory", params)
    rng = np.random.default_rng(seed)
    lo, hi = _pair(params, "grasp_force_range", where)
    f_free = np.full(model.m, _get(params, "free_force", float, where))
    f_grasp, f_stiff = rng.uniform(lo, hi, model.m), rng.uniform(lo, hi, model.m)
    travel = 0.0 if model.constant_coupling else _get(params, "q_travel", float, where)
    q_open, q_closed = model.q_nominal, model.q_nominal + travel
    _, tau_free, K_free = model.evaluate(f_free, q_open)
    _, tau_grasp, _ = model.evaluate(f_grasp, q_closed)
    K_grasp = _get(params, "grasp_eps", float, where) * model.evaluate(f_stiff, q_closed)[2]
    wobble = _get(params, "wobble", float, where)
    wobble_hz = _get(params, "wobble_hz", float, where)
    t = np.arange(ticks) / rate
    s = closure(t, _get(params, "profile", list, where))
    cases = []
    for k in range(ticks):
        ripple = 1.0 + wobble * s[k] * np.sin(2.0 * np.pi * wobble_hz * t[k])
        req = Request(
            tau_des=(1.0 - s[k]) * tau_free + s[k] * ripple * tau_grasp,
            K_des=(1.0 - s[k]) * K_free + s[k] * K_grasp,
            q=None if model.constant_coupling else q_open + s[k] * (q_closed - q_open),
            id=f"tick-{k}",
        )
        cases.append(_label(model, k, req, "trajectory"))
    return Suite("trajectory", cases, chained=True, rate_hz=rate)


def stress_suite(model: HandModel, params: dict[str, Any], seed: int) -> Suite:
    where = "suites.stress"
    count = _get(params, "n", int, where)
    kinds = _get(params, "kinds", list, where)
    unknown = sorted(set(kinds) - set(_STRESS))
    if unknown:
        raise FieldError(f"{where}.kinds", f"unknown kind {unknown[0]!r}; known: {_STRESS}")
    f_lo, f_hi = _pair(params, "force_range", where)
    q_range = _get(params, "q_range", float, where)
    limit_lo, limit_hi = _pair(params, "torque_limit", where)
    factors = _get(params, "unreachable_factors", list, where)
    margin = _get(params, "active_margin", float, where)
    rng = np.random.default_rng([seed, 2])
    cases = []
    for i in range(count):
        kind = kinds[i % len(kinds)]
        q = _q(model, rng, q_range)
        f = rng.uniform(f_lo, f_hi, model.m)
        K_s = model.evaluate(rng.uniform(f_lo, f_hi, model.m), q)[2]
        if kind == "torque_limit":
            d = _unit(rng, model.n)
            tau = rng.uniform(limit_lo, limit_hi) * max_torque_along(model, q, d) * d
            K_des = K_s
        elif kind == "unreachable":
            tau = model.P(q).T @ f
            K_des = float(factors[(i // len(kinds)) % len(factors)]) * K_s
        else:  # active_bounds: K_des = K_q(f) for f with some forces within margin of a bound
            active = rng.choice(model.m, size=rng.integers(1, model.kernel_dim + 1), replace=False)
            upper = rng.random(active.size) < 0.5
            gap = rng.uniform(0.0, margin, active.size)
            f[active] = np.where(upper, model.f_max[active] - gap, model.f_min[active] + gap)
            _, tau, K_des = model.evaluate(f, q)
        req = Request(tau_des=tau, K_des=K_des, q=q, id=f"{kind}-{seed}-{i}")
        cases.append(_label(model, i, req, kind))
    return Suite("stress", cases, chained=False)


_STRESS = ("torque_limit", "unreachable", "active_bounds")


def multimodal_suite(model: HandModel, params: dict[str, Any], seed: int) -> Suite:
    """The first ``n`` requests of a seeded pool of ``pool`` random requests (as the random
    suite draws them) on which the global solver's local searches find two or more local
    minima of (7.6) (:func:`forcedist.kernel.local_minima`)."""
    where = "suites.multimodal"
    count, pool = _get(params, "n", int, where), _get(params, "pool", int, where)
    requests = _random_requests(model, params, pool, seed, where)
    form = KernelForm(model, StiffnessOptions())
    cases: list[Case] = []
    for req in requests:
        if len(cases) == count:
            break
        if len(local_minima(form.problem(req.validated(model.n)))) > 1:
            cases.append(_label(model, len(cases), req, req.id.split("-")[0]))
    return Suite("multimodal", cases, chained=False)


SUITES: dict[str, Callable[[HandModel, dict[str, Any], int], Suite]] = {
    "random": random_suite,
    "trajectory": trajectory_suite,
    "stress": stress_suite,
    "multimodal": multimodal_suite,
}


def suite_size(name: str, params: dict[str, Any]) -> int:
    """How many requests suite ``name`` has with ``params``, without drawing them: ``n``, or
    for the trajectory without ``n`` its ticks, ``duration_s x rate_hz``."""
    where = f"suites.{name}"
    if name == "trajectory" and "n" not in params:
        rate = _get(params, "rate_hz", int, where)
        return round(_get(params, "duration_s", float, where) * rate)
    return _get(params, "n", int, where)


def make_suite(name: str, model: HandModel, params: dict[str, Any], seed: int) -> Suite:
    """The requests of suite ``name`` for ``model``."""
    if name not in SUITES:
        raise FieldError("suite", f"unknown suite {name!r}; known: {', '.join(SUITES)}")
    return SUITES[name](model, params, seed)


__all__ = [
    "SUITES",
    "Case",
    "Suite",
    "make_suite",
    "max_torque_along",
    "random_suite",
    "stress_suite",
    "suite_size",
    "trajectory_suite",
]
