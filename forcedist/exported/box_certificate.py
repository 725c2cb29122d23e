"""The box certificate of the exact real-time solvers (:class:`BoxCertificate`): the linearised
bound of :mod:`forcedist.kernel.linearized` in generated code, a fixed-size branch and bound
over boxes of forces (issue 22, "certify or search").

For any nu (weak duality, 0.5 ||r||^2 >= nu^T r - 0.5 ||nu||^2) and y(f) = A k_t(f) + B f (the
residual r = y - c is affine in (k_t, f): :func:`.realtime.affine_residual`),

    J(f) >= offset + phi(f),  phi(f) = nu^T y(f) = sum_i h_i(f_i),
    h_i(x) = rho_i k_i(x) + beta_i x,

rho = A^T nu, beta = B^T nu, so J* >= offset + min_F phi over the torque's polytope
F = {f0 + W alpha, f_min <= f <= f_max}. ``relax`` takes nu at a start's answer f^: its residual,
moved by the least change that makes f^ an exact KKT point of phi over F (then the bound at f^
is J(f^) to second order in the answer's stationarity residual; :meth:`BoxCertificate._relaxation`).

The search bounds min_F phi from below box by box. In a box [l, u] of forces each term is
replaced by a convex function below it: h_i itself where it is convex on the tendon's whole force
range (rho_i k_i'' >= 0 there: for the quadratic spring, rho_i <= 0), else the line s_i x + e_i
with s_i the chord's slope over [l_i, u_i] and e_i = min over [l_i, u_i] of h_i(x) - s_i x
(:func:`.law_minima.box_minimum`; the chord itself where h_i is concave). Any
multipliers bound the box's convex problem

    min_alpha  sum_i q_i(f_i),   f = f0 + W alpha,   l <= f <= u

from below by its Lagrangian dual, exactly as :func:`.realtime.dual_bound` does for the whole
range: with v = q'(x) + the bounds' signed multipliers at any x and pi = W W^T v - v (so
pi^T (f - f0) = 0 on F), min over the box of sum_i q_i(f_i) + pi_i (f_i - f0_i), tendon by tendon
and exact; valid whatever the multipliers' accuracy. The boxes get their multipliers in three
ways, cheapest first:

- the first boxes: f^ split across up to ``PRESPLIT`` tendons inside their range whose terms are
  not convex (the largest gaps between term and chord at f^ first), up to 2^PRESPLIT boxes with
  f^ as their corner on those tendons;
- each first box's corner bound (``corner``): the multipliers that make f^ a KKT point of the
  box's convex problem as nearly as nonnegative ones can (a nonnegative least squares over the
  rows active at f^, ``CORNER_ITER`` primal-dual active-set iterations): tight where f^ is the
  minimum of the box's relaxation;
- a box left open (``box``): ``BOX_ITER`` unrolled iterations of the interior point of
  :mod:`.interior_point` on its convex problem (its predictor-corrector and fraction-to-boundary
  rule, Newton's model of the separable objective, no line search), from the parent's point,
  bounded at the last iterate's multipliers.

Once ``WHOLE_AFTER`` first boxes stay open after their corner bounds, the whole force range
gets a ``box``: closed, it certifies at once; a feasible point below the target proves that no
split can certify, and the search ends with that box's bound (so the search gives up early where
the relaxation is too weak: the thumb's random requests).

A box closes when its bound reaches ``target`` = J(f^) - gap_tolerance(J(f^)) - offset; an
interior-point box proves that this bound cannot certify f^ when its iterate is in the box and
has phi below the target (a feasible point: stop); else it is split across the tendon whose line
lies farthest below its term at the iterate, at the iterate's force (the middle when that is
within ``SPLIT_MARGIN`` of an end). The search takes the open box of the lowest bound first (the
first of equal ones; a taken box's slot gets the last entry) and evaluates at most ``boxes``
interior-point boxes (:class:`.RealtimeOptions`); its bound is offset plus the smallest of the
closed boxes' bounds and the open boxes' parents' bounds (the whole range's box counts as
one of the ``boxes``). The loop is :meth:`BoxCertificate.run`;
the C driver repeats it. The drivers run it once, where ``choose`` says so (its ``search``
output, :func:`.driver.choose_function`: on the first start's answer when that converged in
bounds and its Lagrangian bound did not certify it), and ``choose`` takes the larger bound.

Measured (``benchmarks/tools/certified_share.py``, every suite with a certified reference): the
corner bounds close every first box of awiwi-index's random and stress requests, so that the
search certifies them with no interior-point box; the shares per model and suite are in the
docs' Multimodality page. A law with too many pieces for exact minima
(:data:`forcedist.kernel.certificate.MAX_PIECES`: the calibrated hand's) or without interval
bounds gets no search.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import cached_property

import casadi as ca
import numpy as np

from forcedist.backend import CASADI, Evaluator
from forcedist.exported.interior_point import (
    COLD_MARGIN,
    COLD_MU,
    KERNEL_TAU_MIN,
    PRIMAL_TOL,
    BarrierSystem,
    predictor_corrector,
)
from forcedist.exported.law_minima import box_minimum
from forcedist.exported.options import RealtimeOptions
from forcedist.exported.request import RequestData
from forcedist.exported.sx import (
    argmin,
    at_least,
    cholesky,
    cholesky_solve,
    clip,
    decide_above,
    finite,
    function,
    in_box,
    kernel_frame,
    max_step,
    maximum,
    minimum,
    ratio_step,
)
from forcedist.kernel.certificate import (
    ABS_GAP,
    ACTIVE_TOL,
    MAX_PIECES,
    REL_GAP,
    RIDGE,
    piece_count,
)
from forcedist.spring_bounds import LawBounds, law_bounds

#: interior-point iterations per box (measured: 4 certify as many requests as 10 on
#: awiwi-index's random suite, 3 about half of them; 6 keeps a margin)
BOX_ITER = 6
#: a box's verdict: its bound reaches the target; a feasible point below the target (the
#: bound cannot certify: stop); split it
CLOSED, BELOW, SPLIT = range(3)
#: their names, in order (the C driver's enum)
VERDICT_NAMES = ("CLOSED", "BELOW", "SPLIT")
#: the split is at the iterate's force unless that lies within this share of the width of an
#: end (then the middle)
SPLIT_MARGIN = 1.0e-3
#: primal-dual active-set iterations of the corner bound's multipliers
#: (:meth:`BoxCertificate._corner_function`). Measured on the searched requests of awiwi-index
#: (random, stress), the sheath hand and finger-3t (random, multimodal) and awiwi-thumb
#: (random): 2 certify the same requests as 3 with the same interior-point boxes (thumb: 590
#: against 578) at 2099 instead of 2537 operations per corner; 1 leaves the index's first boxes
#: open (965 interior-point boxes on its 175 searched random requests, against none)
CORNER_ITER = 2
#: the first splits: at most this many tendons (so at most 2^PRESPLIT first boxes)
PRESPLIT = 4
#: once this many first boxes stay open after their corner bounds, the whole force range gets
#: an interior-point box: closed, it certifies; a feasible point below the target ends the
#: search (no split can certify). Measured on the 192 searched requests of awiwi-thumb's random
#: suite (interior-point boxes / corners / certified): never 658 / 2117 / 21, after 1 open box
#: 595 / 623 / 20, 2: 586 / 812 / 20, 3: 578 / 1129 / 21; on its trajectory's 1182 searched
#: ticks 11504 / 2470 / 1113 never, 12606 / 2365 / 1112 after 1, 11492 / 2395 / 1113 after 3;
#: unchanged on awiwi-index's random suite (its corners close), within 1 % of the boxes on the
#: sheath hand's and finger-3t's
WHOLE_AFTER = 3
#: a box narrower than this (N) takes the tangent at its lower end as its line's slope
NARROW = 1.0e-12

#: ``affine(f) -> (A, B, nu, k_t, k_t')`` at symbolic forces (:func:`.realtime.affine_residual`)
Affine = Callable[[ca.SX], tuple[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX]]


def active_multipliers(W: ca.SX | ca.DM, active: ca.SX, grad: ca.SX) -> ca.SX:
    """The signed multipliers of the force rows active at a point (``active`` 0/1 per tendon)
    for the gradient ``grad``: the least squares (ridge ``RIDGE``) of W^T (grad + lam) = 0 with
    lam on the active tendons, :func:`forcedist.kernel.certificate.multipliers` as an
    expression, solved as lam = -D W (W^T D W + RIDGE I)^-1 W^T grad (D = diag(active); the
    same as the m x m normal equations, an r x r system)."""
    frame = kernel_frame(W)  # W's products through its sparse frame
    L = cholesky(frame.gram(active) + RIDGE * ca.SX.eye(W.shape[1]))
    return -active * frame.g(cholesky_solve(L, frame.g_t(grad)))


def search_laws(rd: RequestData) -> list[LawBounds] | None:
    """The laws' interval bounds when the search can use them: every law has them and their
    pieces on the force ranges are few enough for exact minima; else None."""
    model = rd.model
    laws = [law_bounds(s) for s in model.springs]
    if not all(isinstance(law, LawBounds) for law in laws):
        return None
    if piece_count(laws, model.f_min, model.f_max) > MAX_PIECES:  # type: ignore[arg-type]
        return None
    return laws  # type: ignore[return-value]


class BoxCertificate:
    """The generated functions of the search (module docstring) and its loop :meth:`run`:

    - ``relax(f, data) -> (terms, offset, splits, ats)``: terms = [rho; beta; target] at the
      forces f and offset, so that J* >= offset + min_F phi (:meth:`_relaxation`), and the
      first splits: up to ``PRESPLIT`` tendons (index, or -1) and their forces f_i;
    - ``box(terms, data, lo, hi, start) -> (bound, verdict, split, at, point)``: one box's
      bound on min phi over it, its verdict (:data:`CLOSED`, :data:`BELOW`, :data:`SPLIT`),
      the tendon and force to split at, and the iterate's forces (the children's start)."""

    def __init__(
        self,
        rd: RequestData,
        laws: list[LawBounds],
        affine: Affine,
        options: RealtimeOptions,
        prefix: str,
    ) -> None:
        model = rd.model
        self.model, self.laws, self.boxes = model, laws, options.boxes
        self.presplit = min(PRESPLIT, model.m)  #: the first splits' count (relax's outputs)
        self.spans = list(zip(model.f_min.tolist(), model.f_max.tolist(), strict=True))
        # the laws' jets for forces >= f_min (their continuations below decided away)
        self._u = ca.SX.sym("u", model.m)
        jet = ca.horzcat(*model.tendon_stiffness_jet(CASADI, self._u))
        self._jet_u = decide_above(jet, self._u, rd.lo)
        # k'' between these on each tendon's range: its term's curvature is rho_i k_i''
        curvature = [
            law.derivative_ranges(*span)[2] for law, span in zip(laws, self.spans, strict=True)
        ]
        self._k2 = tuple(ca.DM([c[e] for c in curvature]) for e in (0, 1))
        f = ca.SX.sym("f", model.m)
        # at a start's answer, in bounds: the laws' continuations below f_min decided away
        relaxation = [decide_above(x, f, rd.lo) for x in self._relaxation(rd, affine, f)]
        self.relax = function(
            f"{prefix}_relax",
            [f, rd.d],
            [ca.densify(x) for x in relaxation],  # C reads them dense
            ["f", "data"],
            ["terms", "offset", "splits", "ats"],
        )
        self.box = self._box_function(rd, options, prefix)
        self.corner = self._corner_function(rd, prefix)

    def _jet(self, x: ca.SX | ca.DM) -> ca.SX:
        """[k, k', k''] (m x 3) at forces x >= f_min."""
        return ca.substitute(self._jet_u, self._u, x)

    def _convex(self, rho: ca.SX) -> ca.SX:
        """1 where the term rho_i k_i is convex on the whole force range."""
        k2_lo, k2_hi = self._k2
        return ca.if_else(rho >= 0, rho * k2_lo >= 0, rho * k2_hi >= 0)

    def _minima(self, lo: ca.SX, hi: ca.SX, a: ca.SX, b: ca.SX) -> ca.SX:
        """Per tendon a lower bound of min over [lo_i, hi_i] of a_i k_i(x) + b_i x."""
        return ca.vertcat(
            *[
                box_minimum(law, span, lo[i], hi[i], a[i], b[i])
                for i, (law, span) in enumerate(zip(self.laws, self.spans, strict=True))
            ]
        )

    def _relaxation(self, rd: RequestData, affine: Affine, f: ca.SX) -> tuple[ca.SX, ...]:
        """(terms, offset, splits, ats) at the forces f: nu is the residual r0 = r(f) moved by
        the least change that makes f an exact KKT point of phi over F (with the
        least-squares multipliers of the tendons on their bounds, as
        :func:`.realtime.dual_bound` takes them): J >= nu^T r - 0.5 ||nu||^2 holds for every
        nu (weak duality), and an answer's residual stationarity (up to tol_dual) would
        otherwise leave a first-order decrease of phi along F, which over the force range
        exceeds the gap tolerance (measured: the active set's answers). At f the bound is
        J(f) - 0.5 ||nu - r0||^2. The first splits are at f itself, across the tendons inside
        their range whose terms are not convex, the largest gaps between term and chord at f
        first: a box with f as its corner on those tendons holds f as the minimum of its
        relaxation where f is one of phi's, and closes (measured)."""
        model, m = self.model, self.model.m
        A, B, r0, k, k1 = affine(f)
        W = rd.params.basis
        Jf = A @ ca.diag(k1) + B  # dy/df
        active = (f <= model.f_min + ACTIVE_TOL) + (f >= model.f_max - ACTIVE_TOL)
        grad = Jf.T @ r0
        lam = active_multipliers(W, active, grad)
        frame = kernel_frame(W)  # W's products through its sparse frame
        e = frame.g_t(grad + lam)  # the stationarity residual in F
        M = frame.g_t(Jf.T)
        MMt = M @ M.T
        ridge = RIDGE * ca.trace(MMt) / W.shape[1]
        nu = r0 - M.T @ cholesky_solve(cholesky(MMt + ridge * ca.SX.eye(W.shape[1])), e)
        rho, beta = A.T @ nu, B.T @ nu
        objective = 0.5 * ca.dot(r0, r0)
        phi = ca.dot(rho, k) + ca.dot(beta, f)
        offset = ca.dot(nu, r0) - 0.5 * ca.dot(nu, nu) - phi
        tol = maximum(REL_GAP * ca.fabs(objective), ABS_GAP)
        # the first splits
        lo, hi = rd.lo, rd.hi
        h_lo, h_hi = rho * self._jet(lo)[:, 0] + beta * lo, rho * self._jet(hi)[:, 0] + beta * hi
        chord = h_lo + (h_hi - h_lo) / (hi - lo) * (f - lo)
        inner = (f > lo + SPLIT_MARGIN * (hi - lo)) * (f < hi - SPLIT_MARGIN * (hi - lo))
        gap = ca.if_else(inner * (1 - self._convex(rho)), rho * k + beta * f - chord, 0.0)
        # a gap that cannot matter: below the tolerance's share (numerically zero rho_i)
        gap = ca.if_else(gap > tol / (4 * m), gap, 0.0)
        splits = []
        for _ in range(self.presplit):
            index = argmin(-gap, 0.0)[1]  # the largest positive gap, or -1
            splits.append(index)
            gap = ca.if_else(ca.DM(range(m)) == index, 0.0, gap)
        ats = ca.vertcat(
            *[ca.if_else(ca.DM(range(m)) == j, f, 0.0).T @ ca.DM.ones(m) for j in splits]
        )
        return ca.vertcat(rho, beta, objective - tol - offset), offset, ca.vertcat(*splits), ats

    def _lines(
        self, lo: ca.SX, hi: ca.SX, rho: ca.SX, beta: ca.SX
    ) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
        """(convex, slope, a, b) of a box's convex terms: q_i = a_i k_i(x) + b_i x (+ e_i on a
        line), a = rho and b = beta where the term is convex, else a = 0 and b = s_i, the slope
        of the line s_i x + e_i <= h_i(x) on the box (the chord's)."""
        jet = self._jet
        convex = self._convex(rho)
        width = hi - lo
        narrow = width <= NARROW
        h_lo, h_hi = rho * jet(lo)[:, 0] + beta * lo, rho * jet(hi)[:, 0] + beta * hi
        chord = (h_hi - h_lo) / ca.if_else(narrow, 1.0, width)
        slope = ca.if_else(narrow, rho * jet(lo)[:, 1] + beta, chord)
        return convex, slope, ca.if_else(convex, rho, 0.0), ca.if_else(convex, beta, slope)

    def _dual(
        self,
        G: ca.SX | ca.DM,
        f0: ca.SX,
        lo: ca.SX,
        hi: ca.SX,
        rho: ca.SX,
        beta: ca.SX,
        convex: ca.SX,
        slope: ca.SX,
        v: ca.SX,
    ) -> tuple[ca.SX, ca.SX]:
        """(the box's bound, the per-tendon minima) from v = q'(x) + the bounds' signed
        multipliers at any x: pi = G G^T v - v is orthogonal to the torque's plane, and the
        bound min over the box of sum_i q_i(f_i) + pi_i (f_i - f0_i), tendon by tendon, is
        valid for every v (weak duality); one minimum per tendon: of h_i + pi_i x where
        convex, else of h_i - s_i x (the line's e_i)."""
        pi = kernel_frame(G).project(v) - v
        least = self._minima(lo, hi, rho, ca.if_else(convex, beta + pi, beta - slope))
        c = slope + pi
        low = ca.if_else(convex, least, least + minimum(c * lo, c * hi))
        bound = ca.sum1(low) - ca.dot(pi, f0)
        return ca.if_else(finite(bound), bound, -ca.inf), least

    def _corner_function(self, rd: RequestData, prefix: str) -> ca.Function:
        """``corner(terms, data, lo, hi, f) -> (bound, closes)``: the box's bound with the
        multipliers that make f (on the box's faces where it was split) a KKT point of the
        box's convex problem as nearly as nonnegative multipliers can: the nonnegative least
        squares of W^T (q'(f) + sum_i sign_i nu_i e_i) over the rows active at f, by
        ``CORNER_ITER`` primal-dual active-set iterations (each an LS on the free rows, with
        a ridge: more than r free rows are dependent). Where f is the minimum of the box's
        relaxation, the bound is tight and the box closes without an interior point
        (measured: every first box of awiwi-index's random and stress suites)."""
        m = self.model.m
        terms = ca.SX.sym("terms", 2 * m + 1)
        lo, hi, f = (ca.SX.sym(name, m) for name in ("lo", "hi", "f"))
        rho, beta, target = terms[:m], terms[m : 2 * m], terms[2 * m]
        f0, G = rd.params.f0, rd.params.basis
        convex, slope, a, b = self._lines(lo, hi, rho, beta)
        g = a * self._jet(f)[:, 1] + b
        upper, lower = f >= hi - ACTIVE_TOL, f <= lo + ACTIVE_TOL
        sign = upper - lower * (1 - upper)
        mask = sign != 0
        # min ||C nu - t|| over nu >= 0 on the active rows: C = G^T diag(sign), t = -G^T g; each
        # LS on the free rows F as nu_F = C_F^T (C_F C_F^T + ridge)^-1 t, an r x r system
        # (C_F C_F^T = G^T diag(F) G: sign^2 = 1)
        # (C^T y = sign G y, C nu = G^T (sign nu): products with G through its sparse frame)
        r, frame = G.shape[1], kernel_frame(G)
        t = -frame.g_t(g)
        ridge = RIDGE * (1 + ca.sum1(mask))
        free, nu = mask, ca.SX.zeros(m)
        for _ in range(CORNER_ITER):
            L = cholesky(frame.gram(free) + ridge * ca.SX.eye(r))
            nu = free * sign * frame.g(cholesky_solve(L, t))
            lam = sign * frame.g(frame.g_t(sign * nu) - t)  # the gradient of 0.5 ||C nu - t||^2
            free = mask * ca.if_else(free, nu > 0, lam < 0)
        lam = sign * maximum(nu, 0.0) * mask
        bound = self._dual(G, f0, lo, hi, rho, beta, convex, slope, g + lam)[0]
        return function(
            f"{prefix}_corner",
            [terms, rd.d, lo, hi, f],
            [ca.densify(x) for x in (bound, bound >= target)],
            ["terms", "data", "lo", "hi", "f"],
            ["bound", "closes"],
        )

    def _box_function(self, rd: RequestData, options: RealtimeOptions, prefix: str) -> ca.Function:
        m = self.model.m
        terms = ca.SX.sym("terms", 2 * m + 1)
        lo, hi, start = (ca.SX.sym(name, m) for name in ("lo", "hi", "start"))
        rho, beta, target = terms[:m], terms[m : 2 * m], terms[2 * m]
        f0, G = rd.params.f0, rd.params.basis
        jet = self._jet
        convex, slope, a, b = self._lines(lo, hi, rho, beta)
        width = hi - lo
        scale = ca.fabs(target)  # of the objective: the floor of the centring target

        frame = kernel_frame(G)
        x = G.T @ (start - f0)
        g = f0 + G @ x
        s = maximum(ca.vertcat(g - lo, hi - g), COLD_MARGIN)
        z = COLD_MU / s
        for _ in range(BOX_ITER):
            g = f0 + frame.B @ frame.coords(x)
            k = jet(at_least(g, rd.lo))
            grad, curv = a * k[:, 1] + b, maximum(a * k[:, 2], 0.0)
            sys = BarrierSystem.separable(frame, g, s, z, lo, hi, scale, grad, curv)
            dy, _, ds, dz, _, _ = predictor_corrector(sys, options.tol)
            tp = ratio_step(ds * sys.s_inv, KERNEL_TAU_MIN)
            td = max_step(1 / z, dz, KERNEL_TAU_MIN)
            x, s, z = x + tp * frame.step(dy), s + tp * ds, z + td * dz
        g = f0 + frame.B @ frame.coords(x)
        point = clip(g, lo, hi)
        k = jet(point)
        v = a * k[:, 1] + b + z[m:] - z[:m]  # the gradient plus the bounds' signed multipliers
        bound, least = self._dual(G, f0, lo, hi, rho, beta, convex, slope, v)
        terms_at = rho * k[:, 0] + beta * point
        below = in_box(g, lo, hi, PRIMAL_TOL) * (ca.sum1(terms_at) < target)
        verdict = ca.if_else(bound >= target, CLOSED, ca.if_else(below, BELOW, SPLIT))
        # the split: the largest gap between a line and its term at the point
        gap = (1 - convex) * (terms_at - slope * point - least)
        inner = (point > lo + SPLIT_MARGIN * width) * (point < hi - SPLIT_MARGIN * width)
        at_i = ca.if_else(inner, point, 0.5 * (lo + hi))
        split = maximum(argmin(-gap, ca.inf)[1], 0.0)  # the largest gap (the first tendon: none)
        at = ca.if_else(ca.DM(range(m)) == split, at_i, 0.0).T @ ca.DM.ones(m)
        return function(
            f"{prefix}_box",
            [terms, rd.d, lo, hi, start],
            [ca.densify(x) for x in (bound, verdict, split, at, point)],
            ["terms", "data", "lo", "hi", "start"],
            ["bound", "verdict", "split", "at", "point"],
        )

    def functions(self) -> list[ca.Function]:
        return [self.relax, self.corner, self.box]

    @cached_property
    def evaluators(self) -> dict[str, Evaluator]:
        """The functions :meth:`run` calls, on NumPy values (:class:`.Evaluator`)."""
        return {name: Evaluator(getattr(self, name)) for name in ("relax", "corner", "box")}

    def run(self, f: np.ndarray, data: np.ndarray, full: bool = False) -> tuple[float, int]:
        """(a lower bound on the (7.6) optimum from the forces f, the boxes evaluated): the
        drivers' loop (the C driver's is the same; module docstring). ``full``: every box of
        the budget, each split (the worst case's count)."""
        ev, model = self.evaluators, self.model
        terms, offset, splits, ats = ev["relax"](f, data)
        # the open boxes: (parent's bound, lo, hi, start); the first splits at f
        queue = [(-math.inf, model.f_min.copy(), model.f_max.copy(), np.asarray(f, float))]
        for j, at in zip(
            np.atleast_1d(splits).astype(int).tolist(), np.atleast_1d(ats), strict=True
        ):
            if j >= 0:  # every box halved at f_j: the left halves, then the right ones
                lefts, rights = [], []
                for key, lo, hi, start in queue:
                    left_hi, right_lo = hi.copy(), lo.copy()
                    left_hi[j] = right_lo[j] = at
                    lefts.append((key, lo, left_hi, start))
                    rights.append((key, right_lo, hi, start))
                queue = lefts + rights
        # the first boxes' corner bounds at f: those that close need no interior point; once
        # WHOLE_AFTER have not, the whole range's box may end the search
        closed, count, first = math.inf, 0, []
        for _, lo, hi, start in queue:
            bound, closes = ev["corner"](terms, data, lo, hi, f)
            if closes and not full:
                closed = min(closed, float(bound))
                continue
            first.append((float(bound), lo, hi, start))
            if len(first) == WHOLE_AFTER:
                whole, verdict, *_ = ev["box"](terms, data, model.f_min, model.f_max, f)
                count = 1
                if verdict != SPLIT and not full:
                    return float(offset) + float(whole), count
        queue = first
        while queue and count < self.boxes:
            best = min(range(len(queue)), key=lambda i: queue[i][0])  # the first lowest
            key, lo, hi, start = queue[best]
            queue[best] = queue[-1]
            queue.pop()
            bound, verdict, split, at, point = ev["box"](terms, data, lo, hi, start)
            count += 1
            bound = max(float(bound), key)
            if verdict == CLOSED and not full:
                closed = min(closed, bound)
                continue
            if verdict == BELOW and not full:
                queue.append((bound, lo, hi, start))
                break
            j = int(split)
            left_hi, right_lo = hi.copy(), lo.copy()
            left_hi[j] = right_lo[j] = float(at)
            queue += [(bound, lo, left_hi, point), (bound, right_lo, hi, point)]
        low = min([closed, *(entry[0] for entry in queue)])
        return float(offset) + low, count


__all__ = [
    "BELOW",
    "BOX_ITER",
    "CLOSED",
    "CORNER_ITER",
    "NARROW",
    "PRESPLIT",
    "SPLIT",
    "SPLIT_MARGIN",
    "VERDICT_NAMES",
    "WHOLE_AFTER",
    "BoxCertificate",
    "active_multipliers",
    "search_laws",
]
