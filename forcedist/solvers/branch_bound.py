"""The certified global solver of (7.6): spatial branch and bound in the kernel coordinates.

    f(alpha) = f_0 + W alpha  (torque exact, 7.7),   alpha in R^r,  r = m - rank P
    min_alpha  J(alpha) = 0.5 ||r(alpha)||^2,   r = w o (A k_t(f) + B f - vec K_des)      (7.6)
    s.t.       f_min <= f(alpha) <= f_max

At the request's q, K_q(f) of (7.1) is affine in the per-tendon stiffnesses k_t,i(f_i) and in f:
column i of A is the unique entries of P_i^T P_i (P_i row i of P(q)), column i of B those of
d^2 h_i / dq^2 (zero for a constant coupling), w the weight W (off-diagonal entries times
sqrt 2 for a symmetric W, so 0.5 ||r||^2 is the judge's objective). The only nonconvexity is
k_t, one monotone-or-not scalar function per tendon.

Branch and bound over boxes of alpha (root: the bounding box of the feasible polytope, 2r LPs),
best first, bisecting the widest side (relative to the root). Per box:

- **bound tightening**: the box is shrunk by interval propagation of f_min <= f0 + W alpha <=
  f_max, which also gives each force's interval [l_i, u_i];
- **envelope bound**: the convex QP in (alpha, t) with t_i in the bands e_lo(s) <= t_i - s f_i
  <= e_hi(s) of :mod:`forcedist.spring_bounds` for s = the secant slope, both end tangents' slopes
  and 0 (the convex hull of k_t's graph for a convex or concave law); solved by DAQP, and
  bounded from below by the Lagrangian dual at the returned multipliers with the box treated
  exactly (so the bound is valid whatever the QP's accuracy);
- **convexity bound** (alphaBB): a lower bound lambda_lo on the smallest eigenvalue of the
  Hessian of J over the box from interval ranges of k_t, k_t', k_t''; with gamma = max(0,
  -lambda_lo), J - gamma/2 sum (alpha_j - lo_j)(hi_j - alpha_j) is convex on the box: its
  minimum (local SQP) minus the linearisation's dual bound is a lower bound within gamma sum
  w_j^2 / 8 of J's minimum on the box; where J is convex (gamma = 0) it is exact, which removes
  the cluster of boxes around the minimiser;
- **upper bound**: J at the relaxation's alpha, and a local SQP (DAQP subproblems) from
  there when it improves the incumbent. Before the search, local SQP runs from structured starts
  (the warm start, mid-range, the 2r extreme points of the polytope along the kernel axes, and
  the same pulled 10 % to the centre) give the incumbent and the distinct local minima seen.

Certificate: UB - LB <= max(rel_gap |UB|, abs_gap) with LB the smallest bound of any box not
explored further; the bounds are exact computations without directed rounding (ranges widened
by 1e-12 relative), and it is stated for the forces returned (clipped to the bounds).
Stopping at ``max_nodes`` or ``time_limit`` (checked before each local search too) returns the
incumbent with status ``iteration_limit`` and the bound and gap reached. The max-norm (7.10) is
not handled.
"""

from __future__ import annotations

import ctypes
import heapq
import math
import time
from dataclasses import dataclass, field, replace
from typing import Any

import casadi as ca
import clarabel as clarabel_module
import daqp
import numpy as np
from scipy import sparse
from scipy.linalg import null_space
from scipy.optimize import linprog, nnls

from forcedist.backend import CASADI
from forcedist.errors import UsageError
from forcedist.feasibility import TORQUE_TOL, closest_torque_forces, midrange_forces
from forcedist.formulations.base import Formulation, StiffnessOptions
from forcedist.judging import judge
from forcedist.model import HandModel
from forcedist.problem import Request, Status
from forcedist.solvers.registry import Output, register
from forcedist.spring_bounds import LawBounds, SymbolicLaw, law_bounds

# the extension ships stubs without its solver classes: typed as what it is, a module
clarabel: Any = clarabel_module


@dataclass(frozen=True)
class GlobalOptions:
    rel_gap: float = 1e-6  #: certified when UB - LB <= max(rel_gap |UB|, abs_gap)
    abs_gap: float = 1e-9  #: (Nm/rad)^2, for optima at about zero
    max_nodes: int = 200000
    time_limit: float = 120.0  #: s per request
    #: local minima closer than this (N, max-abs in f) are one
    minimum_tol: float = 1e-5

    def __post_init__(self) -> None:
        if not (self.rel_gap >= 0 and self.abs_gap > 0):
            raise ValueError("rel_gap must be >= 0 and abs_gap > 0")
        if self.max_nodes < 1 or not self.time_limit > 0:
            raise ValueError("max_nodes must be >= 1 and time_limit > 0")

    def gap_tolerance(self, upper: float) -> float:
        """The largest gap certified at the objective ``upper``."""
        return max(self.rel_gap * abs(upper), self.abs_gap)


# -- the per-request problem ------------------------------------------------------------------


@dataclass
class Problem:
    """(7.6) at one request in kernel coordinates (see the module docstring)."""

    A: np.ndarray  #: R x m
    B: np.ndarray  #: R x m
    w: np.ndarray  #: R
    kd: np.ndarray  #: R
    f0: np.ndarray  #: m
    W: np.ndarray  #: m x r
    f_min: np.ndarray
    f_max: np.ndarray
    laws: list[LawBounds | SymbolicLaw]

    def __post_init__(self) -> None:
        #: the polytope: lower <= W alpha <= upper, and as C alpha <= h
        self.lower, self.upper = self.f_min - self.f0, self.f_max - self.f0
        self.C = np.vstack([self.W, -self.W])
        self.h = np.concatenate([self.upper, -self.lower])
        self.scale = float(np.max(np.abs(self.h)))
        self.Aw = self.w[:, None] * self.A
        self.Bw = self.w[:, None] * self.B
        self.m, self.r = self.W.shape

    def forces(self, alpha: np.ndarray) -> np.ndarray:
        return self.f0 + self.W @ alpha

    def stiffness(self, f: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(k_t, k_t', k_t'') at forces f."""
        vals = np.array([law.at(x) for law, x in zip(self.laws, f.tolist(), strict=True)])
        return vals[:, 0], vals[:, 1], vals[:, 2]

    def residual(self, alpha: np.ndarray) -> np.ndarray:
        f = self.forces(alpha)
        return self.Aw @ self.stiffness(f)[0] + self.Bw @ f - self.w * self.kd

    def objective(self, alpha: np.ndarray) -> float:
        res = self.residual(alpha)
        return 0.5 * float(res @ res)

    def derivatives(self, alpha: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """(J, grad, Hessian) in alpha."""
        f = self.forces(alpha)
        k, k1, k2 = self.stiffness(f)
        res = self.Aw @ k + self.Bw @ f - self.w * self.kd
        G = (self.Aw * k1 + self.Bw) @ self.W
        curv = k2 * (self.Aw.T @ res)
        H = G.T @ G + self.W.T @ (curv[:, None] * self.W)
        return 0.5 * float(res @ res), G.T @ res, H


def _qp(
    H: np.ndarray,
    g: np.ndarray,
    x_lo: np.ndarray,
    x_hi: np.ndarray,
    A: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> tuple[np.ndarray, np.ndarray] | None:
    """min 0.5 x^T H x + g^T x s.t. x_lo <= x <= x_hi, lower <= A x <= upper (H positive
    definite): (x, signed multipliers of the rows of A: > 0 at the upper side). By DAQP (a dual
    active set with an iteration cap), by Clarabel (interior point) where DAQP fails; None when
    neither solves it."""
    nb, rows = len(x_lo), len(lower)
    x, _, flag, info = daqp.solve(
        np.ascontiguousarray(H),
        np.ascontiguousarray(g, float),
        np.ascontiguousarray(A),
        np.concatenate([x_hi, upper]),
        np.concatenate([x_lo, lower]),
        np.zeros(nb + rows, dtype=ctypes.c_int),
    )
    if flag in (1, 2):
        return np.asarray(x), np.asarray(info["lam"])[nb:]
    eye = np.eye(nb)
    solver = clarabel.DefaultSolver(
        sparse.csc_matrix(np.triu(H)),
        np.asarray(g, float),
        sparse.csc_matrix(np.vstack([A, -A, eye, -eye])),
        np.concatenate([upper, -lower, x_hi, -x_lo]),
        [clarabel.NonnegativeConeT(2 * rows + 2 * nb)],
        _CLARABEL,
    )
    sol = solver.solve()
    if str(sol.status) not in ("Solved", "AlmostSolved"):
        return None
    z = np.asarray(sol.z)
    return np.asarray(sol.x), z[:rows] - z[rows : 2 * rows]


_CLARABEL = clarabel.DefaultSettings()
_CLARABEL.verbose = False


def _row_dual(lam: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """-(lam+ . upper - lam- . lower): the rows' part of a Lagrangian dual bound."""
    return float(-np.maximum(lam, 0) @ upper + np.maximum(-lam, 0) @ lower)


def _sqp(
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
        out = _qp(eye, -a, lo, hi, W, prob.lower, prob.upper)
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
        H = H + gamma * eye
        # modified Newton: |eigenvalues|, floored (negative curvature gives a step of its
        # own scale; the line search and the constraints do the rest)
        ev, V = np.linalg.eigh(H)
        ev = np.abs(ev)
        H = (V * np.maximum(ev, 1e-8 * max(float(ev.max()), 1e-300))) @ V.T
        Wa = W @ alpha
        sol = _qp(H, g, lo - alpha, hi - alpha, W, prob.lower - Wa, prob.upper - Wa)
        if sol is None:
            break
        d, lam = sol
        slope = float(g @ d)
        if not slope < 0 or np.max(np.abs(d)) <= 1e-13 * (1 + np.max(np.abs(alpha))):
            break
        t = 1.0
        while t > 1e-10:
            trial = feasible(alpha + t * d)
            Jt = value(trial)
            if Jt <= J + 1e-4 * t * slope:
                break
            t *= 0.5
        else:
            break
        alpha, J_old, J = trial, J, Jt
        if J_old - J <= 1e-15 * max(abs(J), 1e-300) and t == 1.0:
            break
    _, g, _ = prob.derivatives(alpha)
    g = g + 0.5 * gamma * (2 * alpha - lo - hi)
    return alpha, value(alpha), g, lam


def _linear_dual_bound(
    prob: Problem, g: np.ndarray, alpha: np.ndarray, lam: np.ndarray, lo, hi
) -> float:
    """A lower bound of min g^T (a - alpha) over the box [lo, hi] and the polytope: the
    Lagrangian dual at the force rows' multipliers lam, the box exactly."""
    Wa = prob.W @ alpha
    coef = g + prob.W.T @ lam
    box = np.minimum(coef * (lo - alpha), coef * (hi - alpha)).sum()
    return _row_dual(lam, prob.lower - Wa, prob.upper - Wa) + float(box)


def stationarity(prob: Problem, alpha: np.ndarray) -> float:
    """The first-order residual of (7.6) at a feasible point: min over multipliers >= 0 of the
    active rows of |grad + N^T lam| / (1 + |grad|) (NNLS)."""
    _, g, _ = prob.derivatives(alpha)
    active = prob.h - prob.C @ alpha <= 1e-7 * (1 + np.abs(prob.h))
    N = prob.C[active]
    res = nnls(N.T, -g)[1] if N.shape[0] else float(np.linalg.norm(g))
    return res / (1.0 + float(np.linalg.norm(g)))


def is_local_minimum(prob: Problem, alpha: np.ndarray, tol: float = 1e-6) -> bool:
    """Second-order check of a feasible point: the gradient is minus a nonnegative combination
    of the active rows' normals (NNLS residual <= tol (1 + |grad|)), and the Hessian is
    positive semidefinite (to tol relative) on the null space of the strongly active rows."""
    _, g, H = prob.derivatives(alpha)
    slack = prob.h - prob.C @ alpha
    active = slack <= 1e-7 * (1 + np.abs(prob.h))
    scale = 1.0 + float(np.linalg.norm(g))
    N = prob.C[active]
    if N.shape[0]:
        lam, res = nnls(N.T, -g)
    else:
        lam, res = np.zeros(0), float(np.linalg.norm(g))
    if res > tol * scale:
        return False
    strong = N[lam > tol * scale / max(1.0, float(np.abs(N).max(initial=1.0)))]
    basis = null_space(strong) if strong.shape[0] else np.eye(prob.r)
    if basis.shape[1] == 0:
        return True
    reduced = np.linalg.eigvalsh(basis.T @ H @ basis)
    return bool(reduced[0] >= -tol * max(1.0, float(np.abs(np.linalg.eigvalsh(H)).max())))


# -- boxes ------------------------------------------------------------------------------------


def _tighten(prob: Problem, lo: np.ndarray, hi: np.ndarray):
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


def _empty(prob: Problem, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether the box holds no feasible point (HiGHS LP), when the QP said so."""
    res = linprog(
        np.zeros(prob.r),
        A_ub=prob.C,
        b_ub=prob.h,
        bounds=list(zip(lo, hi, strict=True)),
        method="highs",
    )
    return res.status == 2


def _envelope_bound(prob: Problem, lo, hi, f_lo, f_hi, ranges):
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
    sol = _qp(Q, Ms.T @ cs, -ones, ones, Gs, ls, us)
    if sol is None:
        return None
    z, lam = sol
    nu = Ms @ z + cs
    coef = Ms.T @ nu + Gs.T @ lam
    lb = -0.5 * float(nu @ nu) + float(nu @ cs) + _row_dual(lam, ls, us) - float(np.abs(coef).sum())
    return lb, xc[:r] + D[:r] * z[:r]


def _hessian_floor(prob: Problem, lo, hi, f_lo, f_hi, ranges) -> float:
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


# -- the search ------------------------------------------------------------------------------


#: local minima whose objectives agree to this (relative, or absolute below 1e-3) are one
SAME_VALUE = 1e-6


@dataclass
class _Incumbent:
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


def _local_searches(
    prob: Problem, lo, hi, extremes, starts, tol: float, deadline: float = math.inf
) -> _Incumbent:
    """Local SQP from the given starts, the centre of the extreme points, the extreme points
    and the same pulled 10 % to the centre; after the first, none starts past ``deadline``
    (a ``time.perf_counter`` value)."""
    centre = np.mean(extremes, axis=0)
    inc = _Incumbent()
    for k, a0 in enumerate(
        [*starts, centre, *extremes, *(0.9 * p + 0.1 * centre for p in extremes)]
    ):
        if k and time.perf_counter() > deadline:
            break
        out = _sqp(prob, a0, lo, hi)
        if out is not None:
            inc.offer(prob, out[0], out[1], tol)
    return inc


def local_minima(prob: Problem, tol: float = GlobalOptions.minimum_tol) -> list[float]:
    """The objective values (ascending) of the distinct local minima that the branch and
    bound's local searches reach before the search (no certificate: a cheap multimodality
    test)."""
    root = root_box(prob)
    if root is None:
        return []
    return sorted(v for v, _ in _local_searches(prob, *root, [], tol).minima)


def search(
    prob: Problem, opts: GlobalOptions, starts: list[np.ndarray], deadline: float | None = None
) -> tuple[_Incumbent, dict]:
    """Branch and bound (module docstring): the incumbent and the certificate. It stops at
    ``deadline`` (a ``time.perf_counter`` value; default: ``time_limit`` from now)."""
    t_end = time.perf_counter() + opts.time_limit if deadline is None else deadline
    root = root_box(prob)
    if root is None:
        return _Incumbent(), {"infeasible": True}
    lo, hi, extremes = root
    inc = _local_searches(prob, lo, hi, extremes, starts, opts.minimum_tol, t_end)
    width = np.maximum(hi - lo, 1e-12)

    def tol() -> float:
        return opts.gap_tolerance(inc.value)

    heap: list[tuple[float, int, np.ndarray, np.ndarray]] = [(-math.inf, 0, lo, hi)]
    closed_min, nodes, counter, tiny = math.inf, 0, 1, 0
    stopped = False
    while heap:
        key, _, blo, bhi = heapq.heappop(heap)
        if key >= inc.value - 0.5 * tol():  # every open box is bounded by key
            closed_min = min(closed_min, key)
            heap = []
            break
        if nodes >= opts.max_nodes or time.perf_counter() > t_end:
            heapq.heappush(heap, (key, 0, blo, bhi))
            stopped = True
            break
        nodes += 1
        box = _tighten(prob, blo, bhi)
        if box is None:
            continue
        blo, bhi, f_lo, f_hi = box
        ranges = [
            law.derivative_ranges(a, b) for law, a, b in zip(prob.laws, f_lo, f_hi, strict=True)
        ]
        env = _envelope_bound(prob, blo, bhi, f_lo, f_hi, ranges)
        if env is None and _empty(prob, blo, bhi):
            continue
        lb, a_rel = (key, 0.5 * (blo + bhi)) if env is None else env
        lb = max(lb, key)
        if env is not None:
            value = prob.objective(a_rel)
            if value < inc.value - 0.5 * tol():
                out = _sqp(prob, a_rel, lo, hi)
                if out is not None and out[1] < value:
                    inc.offer(prob, out[0], out[1], opts.minimum_tol)
                elif np.all(prob.C @ a_rel <= prob.h + 1e-12 * (1 + prob.scale)):
                    inc.offer(prob, a_rel, value, opts.minimum_tol, minimum=False)
        if lb < inc.value - 0.5 * tol():
            floor = _hessian_floor(prob, blo, bhi, f_lo, f_hi, ranges)
            gamma = max(0.0, -floor)
            if gamma * float(((bhi - blo) ** 2).sum()) / 8 < inc.value - lb:
                out = _sqp(prob, a_rel, blo, bhi, gamma)
                if out is not None:
                    a_hat, val, g, lam = out
                    lb = max(lb, val + _linear_dual_bound(prob, g, a_hat, lam, blo, bhi))
                    true_val = prob.objective(a_hat)
                    if true_val < inc.value:
                        inc.offer(prob, a_hat, true_val, opts.minimum_tol)
        if lb >= inc.value - 0.5 * tol():
            closed_min = min(closed_min, lb)
            continue
        scaled = (bhi - blo) / width
        j = int(np.argmax(scaled))
        if scaled[j] < 1e-9:  # numerically a point: J at the centre, less its first order
            tiny += 1
            centre, radius = 0.5 * (blo + bhi), 0.5 * (bhi - blo)
            J_c, g_c, H_c = prob.derivatives(centre)
            curv = float(np.linalg.norm(H_c, 2)) * float(radius @ radius)
            closed_min = min(closed_min, max(lb, J_c - float(np.abs(g_c) @ radius) - curv))
            continue
        mid = 0.5 * (blo[j] + bhi[j])
        left_hi, right_lo = bhi.copy(), blo.copy()
        left_hi[j], right_lo[j] = mid, mid
        heapq.heappush(heap, (lb, counter, blo, left_hi))
        heapq.heappush(heap, (lb, counter + 1, right_lo, bhi))
        counter += 2
    open_min = min((k for k, *_ in heap), default=math.inf)
    lower = min(closed_min, open_min, inc.value)
    gap = inc.value - lower
    info = {
        "lower_bound": lower,
        "gap": gap,
        "rel_gap": gap / abs(inc.value) if inc.value != 0 else (0.0 if gap == 0 else math.inf),
        "nodes": nodes,
        "stopped": stopped,
        "point_boxes": tiny,
        "certified": (not stopped) and gap <= tol(),
    }
    return inc, info


# -- the registered solver --------------------------------------------------------------------


class KernelForm:
    """The per-model part of :class:`Problem`: the weights and the geometry function
    q -> (P(q), d^2 h / dq^2 as an n^2 x m matrix), built once."""

    def __init__(self, model: HandModel, fopts: StiffnessOptions) -> None:
        self.model = model
        n, m = model.n, model.m
        self.laws = [law_bounds(s) for s in model.springs]
        weight = fopts.weight_matrix(n)
        symmetric = np.allclose(weight, weight.T)
        rows, cols = np.triu_indices(n) if symmetric else np.indices((n, n))
        self.rows, self.cols = rows.ravel(), cols.ravel()
        factor = np.where(symmetric & (self.rows != self.cols), np.sqrt(2.0), 1.0)
        self.w = factor * weight[self.rows, self.cols]
        f, q = ca.SX.sym("f", m), ca.SX.sym("q", n)
        D = model.coupling.derivative_term(CASADI, f, q)
        D = ca.SX.zeros(n, n) if D is None else D
        self.geometry = ca.Function(
            "geometry", [q], [model.coupling_matrix(CASADI, q), ca.jacobian(ca.vec(D), f)]
        )

    def problem(self, request: Request) -> Problem:
        """(7.6) at a validated ``request`` in the form of :class:`Problem`."""
        model = self.model
        q = model.q_nominal if request.q is None else request.q
        P, Dj = (np.asarray(x) for x in self.geometry(q))
        n = model.n
        A = (P[:, self.rows] * P[:, self.cols]).T
        pinv, W = model.torque_basis(q)
        return Problem(
            A=A,
            B=Dj[self.cols * n + self.rows],
            w=self.w,
            kd=np.ravel(request.K_des)[self.rows * n + self.cols],
            f0=pinv @ request.tau_des,
            W=W,
            f_min=model.f_min,
            f_max=model.f_max,
            laws=self.laws,
        )


@register(
    "global",
    aliases=("branch-and-bound",),
    formulations=("7.6",),
    options=GlobalOptions,
    requires=("daqp",),
    optimality="certified",
    summary="(7.6) globally: spatial branch and bound in the kernel, certified gap",
)
class BranchAndBound:
    def __init__(
        self,
        model: HandModel,
        formulation: Formulation,
        fopts: StiffnessOptions,
        options: GlobalOptions,
    ) -> None:
        if fopts.norm != "fro":
            raise UsageError("solver 'global' solves (7.6) with norm=fro only, not (7.10)")
        model.require_internal_forces()
        self.model, self.options = model, options
        self.form = KernelForm(model, fopts)
        self.weight = fopts.weight_matrix(model.n)
        for tendon, law in zip(model.tendons, self.form.laws, strict=True):
            if not law.bounded:
                raise UsageError(
                    f"solver 'global' needs interval bounds of every spring law (quadratic, "
                    f"polynomial, table); tendon {tendon!r} has "
                    f"{getattr(law, 'name', type(law).__name__)}"
                )

    def problem(self, request: Request) -> Problem:
        return self.form.problem(request)

    def solve(self, request: Request, warm_start: np.ndarray | None) -> Output:
        """The torque's feasibility is decided as the front decides it (the closest-torque LP,
        ``TORQUE_TOL``). A feasible torque whose polytope is numerically empty (at a vertex of
        the reachable set, or up to ``TORQUE_TOL`` outside it) is searched at the closest
        reachable torque instead; where that polytope is empty too, the closest-torque forces
        are its only point. The certificate is for the forces returned (clipped to the
        bounds): its lower bound is at most their objective."""
        model = self.model
        deadline = time.perf_counter() + self.options.time_limit
        P = model.P(request.q)
        f_close, err = closest_torque_forces(model, P, request.tau_des)
        if err > TORQUE_TOL:
            return Output(f=f_close, status=Status.INFEASIBLE_TORQUE, info={"certified": False})
        for tau in (request.tau_des, P.T @ f_close):
            prob = self.problem(replace(request, tau_des=tau))
            f_mid = midrange_forces(model, tau, request.q)
            starts = [prob.W.T @ (f_mid - prob.f0)]
            if warm_start is not None:
                starts.insert(0, prob.W.T @ (warm_start - prob.f0))
            inc, info = search(prob, self.options, starts, deadline)
            if inc.alpha is not None or info.get("stopped"):
                break
        if inc.alpha is None:
            status = Status.ITERATION_LIMIT if info.get("stopped") else Status.SOLVED
            return Output(f=f_close, status=status, info={"certified": False})
        f = np.clip(prob.forces(inc.alpha), model.f_min, model.f_max)
        objective = judge(model, request, f, self.weight).objective
        lower = min(info["lower_bound"], objective)
        gap = objective - lower
        info.update(
            objective=objective,
            lower_bound=lower,
            gap=gap,
            rel_gap=gap / objective if objective else (0.0 if gap == 0 else math.inf),
            minima=sorted(v for v, _ in inc.minima),
            certified=not info["stopped"] and gap <= self.options.gap_tolerance(objective),
        )
        status = Status.ITERATION_LIMIT if info["stopped"] else Status.SOLVED
        return Output(f=f, status=status, iterations=info["nodes"], info=info)


__all__ = [
    "SAME_VALUE",
    "BranchAndBound",
    "GlobalOptions",
    "KernelForm",
    "Problem",
    "is_local_minimum",
    "local_minima",
    "root_box",
    "search",
    "stationarity",
]
