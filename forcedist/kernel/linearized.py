"""The linearised bound: a certificate of a local answer of (7.6) that keeps the torque's
polytope exact (:func:`linearized_certify`; issue 22).

With y(f) = Aw k_t(f) + Bw f, c = w o vec K_des and nu = y(f^) - c the residual at the answer
f^, the convexity of 0.5 ||.||^2 gives, for every f,

    J(f) = J(f^) + nu^T (y(f) - y(f^)) + 0.5 ||y(f) - y(f^)||^2 >= J(f^) + phi(f) - phi(f^),
    phi(f) = nu^T y(f) = sum_i h_i(f_i),   h_i(x) = rho_i k_i(x) + beta_i x,

rho = Aw^T nu, beta = Bw^T nu. So J* >= J(f^) + min_F phi - phi(f^) over the feasible set
F = {f0 + W alpha : f_min <= f <= f_max}. The Lagrangian bound of
:mod:`.certificate` minimises the same terms over the box with the torque dualised (the
tendons separate); where a tendon's term is concave (its law bends against the residual) it
moves that tendon alone to an end of its range, which the torque forbids, and the bound falls
short (measured: 0.66 J median on awiwi-index random requests, :mod:`benchmarks.tools.root_gaps`).
Here phi, which is separable, is minimised over F itself, by LP branch and bound over boxes of
forces: in a box each term is bounded below by lines x -> e_i(s) + s x with e_i(s) =
min h_i(x) - s x over the box's range (:meth:`forcedist.spring_bounds.LawBounds.band`, exact up
to its 1e-12 widening), for the slopes of the chord, of h_i at the range's ends and at f^, and of
h_i at the LP points of the cutting rounds; the LP min sum_i t_i over (alpha, t) with t_i above
those lines and f in the box is solved by HiGHS (:func:`forcedist.qp.highs.solve_lp`) and
bounded from below by its dual multipliers with the box treated exactly (valid whatever the
LP's accuracy; an LP HiGHS calls infeasible is an empty box, as the global solver's
:func:`.bounds.is_empty` takes it). Where the lines leave a gap at the LP point after
``CUT_ROUNDS`` rounds, the box is split across the force of the tendon with the largest gap (at
the LP point's force, or the middle). Best first, at most ``max_lps`` LPs; it stops early when
an LP point (a feasible f) has phi below the target, which proves that this bound cannot
certify f^.

The result is a sound lower bound on the (7.6) optimum, at least the Lagrangian bound of
:func:`.certificate.certify`; certified by the same rule (:func:`.certificate.gap_tolerance`).
The global solver tries it before its tree (:mod:`forcedist.solvers.branch_bound`). The
generated real-time solvers (and so C) compute the same bound by a fixed-size search of their
own, without LPs (:mod:`forcedist.exported.box_certificate`).
"""

from __future__ import annotations

import functools
import heapq
import math
from dataclasses import dataclass

import numpy as np

from forcedist.kernel.certificate import ABS_GAP, REL_GAP, Certificate, certify, gap_tolerance
from forcedist.kernel.problem import Problem
from forcedist.qp.highs import solve_lp
from forcedist.spring_bounds import LawBounds

#: LPs per certificate at most (measured: at most 35 on every request it certified, 40 each of
#: the random and stress suites of awiwi-index and awiwi-thumb, benchmarks/tools/root_gaps.py)
MAX_LPS = 64
#: tangent-cut rounds per box before it is split
CUT_ROUNDS = 6


@dataclass(frozen=True)
class LinearizedCertificate(Certificate):
    lps: int = 0  #: the LPs solved


@dataclass
class _Terms:
    """The terms h_i(x) = rho_i k_i(x) + beta_i x of phi at the answer."""

    laws: list[LawBounds]
    rho: np.ndarray
    beta: np.ndarray

    def value(self, f: np.ndarray) -> np.ndarray:
        k = np.array([law.at(x)[0] for law, x in zip(self.laws, f.tolist(), strict=True)])
        return self.rho * k + self.beta * f

    def at(self, i: int, x: float) -> float:
        return self.rho[i] * self.laws[i].at(x)[0] + self.beta[i] * x

    def slope(self, i: int, x: float) -> float:
        return self.rho[i] * self.laws[i].at(x)[1] + self.beta[i]

    def convex(self, i: int, lo: float, hi: float) -> bool:
        """Whether h_i is convex on [lo, hi] (rho_i k_i'' >= 0 there: the laws are C1)."""
        k2_lo, k2_hi = self.laws[i].derivative_ranges(lo, hi)[2]
        return bool(self.rho[i] * (k2_lo if self.rho[i] >= 0 else k2_hi) >= 0)

    def floor(self, i: int, lo: float, hi: float, s: float) -> float:
        """e_i(s): a lower bound of h_i(x) - s x on [lo, hi]."""
        a = self.rho[i]
        if a == 0.0:
            return min((self.beta[i] - s) * lo, (self.beta[i] - s) * hi)
        e_lo, e_hi = self.laws[i].band(lo, hi, (s - self.beta[i]) / a)
        return a * (e_lo if a > 0 else e_hi)


def _alpha_box(prob: Problem, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A box holding alpha = W^T (f - f0) for every f in [lo, hi] (W orthonormal columns)."""
    a, b = prob.W * (lo - prob.f0)[:, None], prob.W * (hi - prob.f0)[:, None]
    return np.minimum(a, b).sum(0), np.maximum(a, b).sum(0)


def _node_lp(prob: Problem, lo, hi, slopes, floors):
    """The box's LP (module docstring) with the lines of ``slopes`` and their ``floors`` (per
    tendon): (its sound lower bound, the LP point's forces and t) or None when HiGHS finds the
    box empty."""
    m, r, W, f0 = prob.m, prob.r, prob.W, prob.f0
    rows, rhs, owner, cut_slope, cut_floor = [], [], [], [], []
    for i in range(m):
        for s, e in zip(slopes[i], floors[i], strict=True):
            row = np.zeros(r + m)
            row[:r], row[r + i] = s * W[i], -1.0  # s f_i - t_i <= -e
            rows.append(row)
            rhs.append(-(e + s * f0[i]))
            owner.append(i)
            cut_slope.append(s)
            cut_floor.append(e)
    Wz = np.hstack([W, np.zeros((m, m))])
    A = np.vstack([np.array(rows), Wz, -Wz])
    b = np.concatenate([rhs, hi - f0, f0 - lo])
    cost = np.concatenate([np.zeros(r), np.ones(m)])
    status, x, duals = solve_lp(cost, A, b)
    if status == "infeasible":
        return None
    if x is None or duals is None:
        return -math.inf, None, None
    mu = np.maximum(-duals, 0.0)
    n_cut = len(owner)
    owner_a, slope_a, floor_a = np.array(owner), np.array(cut_slope), np.array(cut_floor)
    # per tendon a convex combination of its lines: sum_i h_i(f_i) >= E + c^T f
    weight = mu[:n_cut]
    total = np.bincount(owner_a, weights=weight, minlength=m)
    first = np.array([owner.index(i) for i in range(m)])
    norm = np.where(total[owner_a] > 0, weight / np.where(total > 0, total, 1.0)[owner_a], 0.0)
    norm[first[total <= 0]] = 1.0
    E = float(norm @ floor_a)
    c = np.bincount(owner_a, weights=norm * slope_a, minlength=m)
    # min of c^T f over the box and the polytope: the rows' multipliers, alpha's box exactly
    lam_hi, lam_lo = mu[n_cut : n_cut + m], mu[n_cut + m :]
    coef = c + lam_hi - lam_lo
    g = W.T @ coef
    a_lo, a_hi = _alpha_box(prob, lo, hi)
    linear = float(coef @ f0 + lam_lo @ lo - lam_hi @ hi + np.minimum(g * a_lo, g * a_hi).sum())
    return E + linear, f0 + W @ x[:r], x[r:]


def _split(lo, hi, f, j):
    """The box split across tendon j's force: at f_j when it lies inside, else the middle."""
    width = hi[j] - lo[j]
    at = f[j] if lo[j] + 1e-6 * width < f[j] < hi[j] - 1e-6 * width else 0.5 * (lo[j] + hi[j])
    left_hi, right_lo = hi.copy(), lo.copy()
    left_hi[j], right_lo[j] = at, at
    return (lo, left_hi), (right_lo, hi)


def phi_minimum(
    prob: Problem, terms: _Terms, f_hat: np.ndarray, target: float, max_lps: int
) -> tuple[float, int]:
    """A lower bound of min_F phi (module docstring) and the LPs solved; it reaches ``target``
    or more when every box is closed there."""
    phi_hat = float(terms.value(f_hat).sum())
    slopes = [
        [terms.slope(i, a) for a in (prob.f_min[i], prob.f_max[i], f_hat[i])] for i in range(prob.m)
    ]
    # a split leaves the other tendons' ranges, so their lines' floors are met again
    floor = functools.cache(terms.floor)
    heap = [(-math.inf, 0, prob.f_min.copy(), prob.f_max.copy())]
    closed, lps, counter = math.inf, 0, 1
    while heap:
        key, _, lo, hi = heapq.heappop(heap)
        if lps >= max_lps:
            heapq.heappush(heap, (key, counter, lo, hi))
            break
        node = [list(s) for s in slopes]
        for i in range(prob.m):  # the chord of each range
            if hi[i] > lo[i]:
                node[i].append((terms.at(i, hi[i]) - terms.at(i, lo[i])) / (hi[i] - lo[i]))
        convex = np.array([terms.convex(i, lo[i], hi[i]) for i in range(prob.m)])
        bound, f, t = -math.inf, None, None
        for _ in range(CUT_ROUNDS):
            floors = [[floor(i, lo[i], hi[i], s) for s in node[i]] for i in range(prob.m)]
            out = _node_lp(prob, lo, hi, node, floors)
            lps += 1
            if out is None:  # empty
                bound = math.inf
                break
            bound, f, t = out
            bound = max(bound, key)
            if bound >= target or f is None:
                break
            if float(terms.value(f).sum()) < target:  # a feasible point below: cannot certify
                return min([bound, closed, *(k for k, *_ in heap)]), lps
            # a tangent where a convex term's lines leave a gap (a bent one needs a split)
            loose = (terms.value(f) - t > 1e-9 * (1.0 + abs(phi_hat))) & convex
            if not loose.any() or lps >= max_lps:
                break
            for i in np.flatnonzero(loose).tolist():
                node[i].append(terms.slope(i, float(f[i])))
        if bound >= target or f is None or t is None:
            closed = min(closed, bound)
            continue
        # split a term that is not convex on its range (cuts close the convex ones)
        excess = terms.value(f) - t
        j = int(np.argmax(np.where(convex, -np.inf, excess) if not convex.all() else excess))
        for box in _split(lo, hi, f, j):
            heapq.heappush(heap, (bound, counter, *box))
            counter += 1
    return min([closed, *(k for k, *_ in heap)]), lps


def linearized_certify(
    prob: Problem,
    f: np.ndarray,
    objective: float,
    rel_gap: float = REL_GAP,
    abs_gap: float = ABS_GAP,
    max_lps: int = MAX_LPS,
) -> LinearizedCertificate:
    """The certificate of the local answer ``f`` (in bounds) of objective ``objective`` (J at
    f) by the linearised bound (module docstring), at least the Lagrangian one of
    :func:`.certificate.certify`; certified when the gap is within
    max(rel_gap |J|, abs_gap); ``max_lps`` 0: the Lagrangian bound alone. The laws need
    interval bounds (as the global solver's)."""
    tol = gap_tolerance(objective, rel_gap, abs_gap)
    base = certify(prob, f, objective)
    if objective - base.lower_bound <= tol or max_lps == 0:
        return LinearizedCertificate(base.lower_bound, base.gap, base.gap <= tol)
    k, _, _ = prob.stiffness(f)
    nu = prob.Aw @ k + prob.Bw @ f - prob.w * prob.kd
    terms = _Terms(list(prob.laws), prob.Aw.T @ nu, prob.Bw.T @ nu)  # type: ignore[arg-type]
    phi_hat = float(terms.value(f).sum())
    low, lps = phi_minimum(prob, terms, f, phi_hat - tol, max_lps)
    lower = min(max(objective + (low - phi_hat), base.lower_bound, 0.0), objective)
    gap = objective - lower
    return LinearizedCertificate(lower, gap, gap <= tol, lps)


__all__ = ["CUT_ROUNDS", "MAX_LPS", "LinearizedCertificate", "linearized_certify", "phi_minimum"]
