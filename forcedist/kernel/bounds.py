"""Bounds on (7.6) over a box of kernel coordinates (see :mod:`forcedist.solvers.branch_bound`
for how the search uses them):

- :func:`root_box`: the bounding box of the feasible polytope (2r LPs) and its extreme points;
- :func:`tighten`: interval propagation of f_min <= f0 + W alpha <= f_max, which shrinks the box
  and gives each force's interval [l_i, u_i];
- :func:`envelope_bound`: the convex QP in (alpha, t) with t_i in the bands e_lo(s) <= t_i - s f_i
  <= e_hi(s) of :mod:`forcedist.spring_bounds` for s = the secant slope, both end tangents'
  slopes and 0 (the convex hull of k_t's graph for a convex or concave law), bounded from below
  by the Lagrangian dual at the returned multipliers with the box treated exactly (valid
  whatever the QP's accuracy);
- :func:`hessian_floor`: a lower bound on the smallest eigenvalue of J's Hessian over the box
  from interval ranges of k_t, k_t', k_t'' (the convexity bound, alphaBB);
- :func:`linear_dual_bound`: a lower bound of a linear function over the box and the polytope.

The bounds are exact computations without directed rounding (ranges widened by 1e-12 relative).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

from forcedist.kernel.problem import Problem
from forcedist.qp.dense import dense_qp


def row_dual(lam: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """-(lam+ . upper - lam- . lower): the rows' part of a Lagrangian dual bound."""
    return float(-np.maximum(lam, 0) @ upper + np.maximum(-lam, 0) @ lower)


def linear_dual_bound(
    prob: Problem, g: np.ndarray, alpha: np.ndarray, lam: np.ndarray, lo, hi
) -> float:
    """A lower bound of min g^T (a - alpha) over the box [lo, hi] and the polytope: the
    Lagrangian dual at the force rows' multipliers lam, the box exactly."""
    Wa = prob.W @ alpha
    coef = g + prob.W.T @ lam
    box = np.minimum(coef * (lo - alpha), coef * (hi - alpha)).sum()
    return row_dual(lam, prob.lower - Wa, prob.upper - Wa) + float(box)


def root_box(prob: Problem) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]] | None:
    """The polytope's bounding box and the 2r extreme points along the axes."""
    r = prob.r
    lo, hi, points = np.zeros(r), np.zeros(r), []
    for j in range(r):
        for sign in (1.0, -1.0):
            c = np.zeros(r)
            c[j] = sign
            res = linprog(c, A_ub=prob.C, b_ub=prob.h, bounds=[(None, None)] * r, method="highs")
            if res.status != 0:
                return None
            points.append(res.x)
            if sign > 0:
                lo[j] = res.x[j]
            else:
                hi[j] = res.x[j]
    return lo, hi, points


def tighten(prob: Problem, lo: np.ndarray, hi: np.ndarray):
    """Interval propagation of f_min <= f0 + W alpha <= f_max: (lo, hi, l, u) or None when the
    box holds no feasible point."""
    W, f0 = prob.W, prob.f0
    lo, hi = lo.copy(), hi.copy()
    for _ in range(2):
        a, b = W * lo, W * hi
        mn, mx = np.minimum(a, b), np.maximum(a, b)
        s_lo, s_hi = mn.sum(1), mx.sum(1)
        rest_lo, rest_hi = s_lo[:, None] - mn, s_hi[:, None] - mx
        top = (prob.f_max - f0)[:, None] - rest_lo
        bot = (prob.f_min - f0)[:, None] - rest_hi
        with np.errstate(divide="ignore", invalid="ignore"):
            use = np.abs(W) > 1e-12
            c1, c2 = bot / W, top / W
            new_lo = np.where(use, np.where(W > 0, c1, c2), -np.inf).max(0)
            new_hi = np.where(use, np.where(W > 0, c2, c1), np.inf).min(0)
        lo, hi = np.maximum(lo, new_lo), np.minimum(hi, new_hi)
        if np.any(lo > hi + 1e-12 * (1 + np.abs(hi))):
            return None
        hi = np.maximum(lo, hi)
    a, b = W * lo, W * hi
    low = np.maximum(f0 + np.minimum(a, b).sum(1), prob.f_min)
    up = np.minimum(f0 + np.maximum(a, b).sum(1), prob.f_max)
    if np.any(low > up + 1e-9):
        return None
    return lo, hi, np.minimum(low, up), np.maximum(low, up)


def is_empty(prob: Problem, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether the box holds no feasible point (HiGHS LP), when the QP said so."""
    res = linprog(
        np.zeros(prob.r),
        A_ub=prob.C,
        b_ub=prob.h,
        bounds=list(zip(lo, hi, strict=True)),
        method="highs",
    )
    return res.status == 2


def envelope_bound(prob: Problem, lo, hi, f_lo, f_hi, ranges):
    """The envelope relaxation's lower bound on the box and its alpha (None: no QP answer)."""
    r, m = prob.r, len(f_lo)
    k_lo = np.array([rg[0][0] for rg in ranges])
    k_hi = np.array([rg[0][1] for rg in ranges])
    # x = (alpha, t) = xc + D z, z in [-1, 1]
    xc = np.concatenate([0.5 * (lo + hi), 0.5 * (k_lo + k_hi)])
    D = np.concatenate([0.5 * (hi - lo), 0.5 * (k_hi - k_lo)])
    D = np.maximum(D, 1e-9 * (1 + np.abs(xc)))
    M = np.hstack([prob.Bw @ prob.W, prob.Aw])
    c = prob.Bw @ prob.f0 - prob.w * prob.kd
    Ms, cs = M * D, c + M @ xc
    rows = [np.hstack([prob.W, np.zeros((m, m))])]
    lower, upper = [prob.lower], [prob.upper]
    for i in range(m):
        law = prob.laws[i]
        slopes = {0.0, ranges[i][1][0], ranges[i][1][1]}
        if f_hi[i] > f_lo[i]:
            slopes.add((law.at(f_hi[i])[0] - law.at(f_lo[i])[0]) / (f_hi[i] - f_lo[i]))
            slopes.update((law.at(f_lo[i])[1], law.at(f_hi[i])[1]))
        for s in sorted(slopes):
            e_lo, e_hi = law.band(f_lo[i], f_hi[i], s)
            row = np.zeros(r + m)
            row[:r] = -s * prob.W[i]
            row[r + i] = 1.0
            rows.append(row[None])
            lower.append(np.array([e_lo + s * prob.f0[i]]))
            upper.append(np.array([e_hi + s * prob.f0[i]]))
    G = np.vstack(rows)
    shift = G @ xc
    Gs, ls, us = G * D, np.concatenate(lower) - shift, np.concatenate(upper) - shift
    n = r + m
    Q = Ms.T @ Ms
    Q = Q + (1e-10 * max(float(np.trace(Q)), 1e-300) / n + 1e-300) * np.eye(n)
    ones = np.ones(n)
    sol = dense_qp(Q, Ms.T @ cs, -ones, ones, Gs, ls, us)
    if sol is None:
        return None
    z, lam = sol
    nu = Ms @ z + cs
    coef = Ms.T @ nu + Gs.T @ lam
    lb = -0.5 * float(nu @ nu) + float(nu @ cs) + row_dual(lam, ls, us) - float(np.abs(coef).sum())
    return lb, xc[:r] + D[:r] * z[:r]


def hessian_floor(prob: Problem, lo, hi, f_lo, f_hi, ranges) -> float:
    """A lower bound on the smallest eigenvalue of J's Hessian over the box."""
    ac = 0.5 * (lo + hi)
    _, k1, _ = prob.stiffness(prob.forces(ac))
    G = (prob.Aw * k1 + prob.Bw) @ prob.W
    sigma = float(np.linalg.svd(G, compute_uv=False)[-1]) if G.shape[0] >= prob.r else 0.0
    d1 = np.array([rg[1] for rg in ranges])
    delta = np.maximum(np.abs(d1[:, 1] - k1), np.abs(d1[:, 0] - k1))
    spread = float(np.linalg.norm(prob.Aw * delta))
    kr = np.array([rg[0] for rg in ranges])
    k_mid, k_rad = kr.mean(1), 0.5 * (kr[:, 1] - kr[:, 0])
    f_mid, f_rad = 0.5 * (f_lo + f_hi), 0.5 * (f_hi - f_lo)
    C1, C2 = prob.Aw.T @ prob.Aw, prob.Aw.T @ prob.Bw
    rho_mid = C1 @ k_mid + C2 @ f_mid - prob.Aw.T @ (prob.w * prob.kd)
    rho_rad = np.abs(C1) @ k_rad + np.abs(C2) @ f_rad
    d2 = np.array([rg[2] for rg in ranges])
    prods = np.stack([d2[:, a] * (rho_mid + sgn * rho_rad) for a in (0, 1) for sgn in (-1.0, 1.0)])
    return max(0.0, sigma - spread) ** 2 + float(prods.min())


__all__ = [
    "envelope_bound",
    "hessian_floor",
    "is_empty",
    "linear_dual_bound",
    "root_box",
    "row_dual",
    "tighten",
]
