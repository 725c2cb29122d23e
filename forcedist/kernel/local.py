"""The local search of (7.6) in kernel coordinates: an SQP over a box and the polytope (DAQP
subproblems, modified Newton), run from structured starts, and the incumbent that keeps the
best point and the distinct local minima seen."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from forcedist.kernel.bounds import root_box
from forcedist.kernel.problem import Problem, is_local_minimum
from forcedist.qp.dense import dense_qp

#: local minima closer than this (N, max-abs in f) are one
MINIMUM_TOL = 1e-5


def _modified_newton(H: np.ndarray) -> np.ndarray:
    """The modified Newton matrix of a symmetric ``H``: its eigenvalues replaced by their
    absolute values, floored at 1e-8 of the largest (negative curvature gives a step of its
    own scale; the line search and the constraints do the rest)."""
    ev, V = np.linalg.eigh(H)
    ev = np.abs(ev)
    return (V * np.maximum(ev, 1e-8 * max(float(ev.max()), 1e-300))) @ V.T


def _backtrack(
    value: Callable[[np.ndarray], float],
    feasible: Callable[[np.ndarray], np.ndarray],
    alpha: np.ndarray,
    d: np.ndarray,
    J: float,
    slope: float,
) -> tuple[np.ndarray, float, float] | None:
    """The Armijo line search along ``d`` from ``alpha`` (value ``J``, directional derivative
    ``slope``): t halved from 1 while above 1e-10, each trial point made ``feasible``, until
    value <= J + 1e-4 t slope. The point, its value and t; None when no step decreases enough."""
    t = 1.0
    while t > 1e-10:
        trial = feasible(alpha + t * d)
        Jt = value(trial)
        if Jt <= J + 1e-4 * t * slope:
            return trial, Jt, t
        t *= 0.5
    return None


def local_sqp(
    prob: Problem,
    alpha: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    gamma: float = 0.0,
    max_iter: int = 60,
) -> tuple[np.ndarray, float, np.ndarray, np.ndarray] | None:
    """A local minimum of J (+ the alphaBB term gamma/2 sum (a - lo)(a - hi)) over the box and
    the polytope, from alpha (projected first): (alpha, value, gradient, signed multipliers of
    the force rows), or None when the QPs find the feasible set empty."""
    r, W = prob.r, prob.W
    eye = np.eye(r)

    def project(a: np.ndarray) -> np.ndarray | None:
        out = dense_qp(eye, -a, lo, hi, W, prob.lower, prob.upper)
        return None if out is None else out[0]

    start = project(alpha)
    if start is None:
        return None
    alpha = start

    def value(a: np.ndarray) -> float:
        return prob.objective(a) + 0.5 * gamma * float((a - lo) @ (a - hi))

    def feasible(a: np.ndarray) -> np.ndarray:
        # the QP answers can violate rows by ~1e-4 on ill-conditioned Hessians
        viol = max(np.max(W @ a - prob.upper), np.max(prob.lower - W @ a))
        if viol <= 1e-12 * (1 + prob.scale) and np.all(a >= lo) and np.all(a <= hi):
            return a
        p = project(a)
        return a if p is None else p

    lam = np.zeros(len(prob.lower))
    J = value(alpha)
    for _ in range(max_iter):
        _, g, H = prob.derivatives(alpha)
        g = g + 0.5 * gamma * (2 * alpha - lo - hi)
        H = _modified_newton(H + gamma * eye)
        Wa = W @ alpha
        sol = dense_qp(H, g, lo - alpha, hi - alpha, W, prob.lower - Wa, prob.upper - Wa)
        if sol is None:
            break
        d, lam = sol
        slope = float(g @ d)
        if not slope < 0 or np.max(np.abs(d)) <= 1e-13 * (1 + np.max(np.abs(alpha))):
            break
        step = _backtrack(value, feasible, alpha, d, J, slope)
        if step is None:
            break
        J_old = J
        alpha, J, t = step
        if J_old - J <= 1e-15 * max(abs(J), 1e-300) and t == 1.0:
            break
    _, g, _ = prob.derivatives(alpha)
    g = g + 0.5 * gamma * (2 * alpha - lo - hi)
    return alpha, value(alpha), g, lam


#: local minima whose objectives agree to this (relative, or absolute below 1e-3) are one
SAME_VALUE = 1e-6


@dataclass
class Incumbent:
    value: float = math.inf
    alpha: np.ndarray | None = None
    minima: list[tuple[float, np.ndarray]] = field(default_factory=list)

    def offer(
        self, prob: Problem, alpha: np.ndarray, value: float, tol: float, minimum: bool = True
    ) -> None:
        """A feasible point; ``minimum``: a local SQP's answer, kept in ``minima`` when it passes
        :func:`is_local_minimum`, unless its forces are within ``tol`` (N) of a kept one or its
        value within ``SAME_VALUE`` relative."""
        f = prob.forces(alpha)
        if (
            minimum
            and is_local_minimum(prob, alpha)
            and not any(
                np.max(np.abs(f - g)) <= tol or abs(v - value) <= SAME_VALUE * max(abs(v), 1e-3)
                for v, g in self.minima
            )
        ):
            self.minima.append((value, f))
        if value < self.value:
            self.value, self.alpha = value, alpha


def local_searches(
    prob: Problem, lo, hi, extremes, starts, tol: float, deadline: float = math.inf
) -> Incumbent:
    """Local SQP from the given starts, the centre of the extreme points, the extreme points
    and the same pulled 10 % to the centre; after the first, none starts past ``deadline``
    (a ``time.perf_counter`` value)."""
    centre = np.mean(extremes, axis=0)
    inc = Incumbent()
    for k, a0 in enumerate(
        [*starts, centre, *extremes, *(0.9 * p + 0.1 * centre for p in extremes)]
    ):
        if k and time.perf_counter() > deadline:
            break
        out = local_sqp(prob, a0, lo, hi)
        if out is not None:
            inc.offer(prob, out[0], out[1], tol)
    return inc


def local_minima(prob: Problem, tol: float = MINIMUM_TOL) -> list[float]:
    """The objective values (ascending) of the distinct local minima that the branch and
    bound's local searches reach before the search (no certificate: a cheap multimodality
    test)."""
    root = root_box(prob)
    if root is None:
        return []
    return sorted(v for v, _ in local_searches(prob, *root, [], tol).minima)


__all__ = ["MINIMUM_TOL", "SAME_VALUE", "Incumbent", "local_minima", "local_searches", "local_sqp"]
