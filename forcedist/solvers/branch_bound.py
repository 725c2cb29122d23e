"""The certified global solver of (7.6): spatial branch and bound in the kernel coordinates.

    f(alpha) = f_0 + W alpha  (torque exact, 7.7),   alpha in R^r,  r = m - rank P
    min_alpha  J(alpha) = 0.5 ||r(alpha)||^2,   r = w o (A k_t(f) + B f - vec K_des)      (7.6)
    s.t.       f_min <= f(alpha) <= f_max

The problem, its bounds and the local search are in :mod:`forcedist.kernel`; this module is the
search over them and the registered solver.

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
Before the tree, the linearised bound at the incumbent (:func:`.linearized.linearized_certify`:
J >= J(f^) + phi(f) - phi(f^) with phi separable, minimised over the polytope by a few LPs)
certifies it where it closes the gap: no tree then (``nodes`` 0, ``info["lps"]`` the LPs;
measured at the real-time answers, benchmarks/tools/root_gaps.py: 40 of 40 awiwi-index random
requests, 7 LPs median; 16 of 40 on awiwi-thumb). Stopping at
``max_nodes`` or ``time_limit`` (checked before each local search too) returns the incumbent
with status ``iteration_limit`` and the bound and gap reached, the larger of the tree's bound
and the linearised bound at the answer (sound for every feasible f, ``info["dual_bound"]``);
where that bound alone closes the gap, the answer is certified and ``solved`` though the tree
stopped (``info["stopped"]`` says so). The max-norm (7.10) is
not handled.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass, replace

import numpy as np

from forcedist.errors import UsageError
from forcedist.feasibility import TORQUE_TOL, closest_torque_forces, midrange_forces
from forcedist.formulations.base import Formulation, StiffnessOptions
from forcedist.judging import judge
from forcedist.kernel import (
    MINIMUM_TOL,
    Incumbent,
    KernelForm,
    Problem,
    envelope_bound,
    hessian_floor,
    is_empty,
    linear_dual_bound,
    local_searches,
    local_sqp,
    root_box,
    tighten,
)
from forcedist.kernel.certificate import ABS_GAP, REL_GAP
from forcedist.kernel.linearized import MAX_LPS, LinearizedCertificate, linearized_certify
from forcedist.model import HandModel
from forcedist.problem import Request, Status
from forcedist.solvers.registry import Output, register


@dataclass(frozen=True)
class GlobalOptions:
    #: certified when UB - LB <= max(rel_gap |UB|, abs_gap) (the real-time solver's rule too)
    rel_gap: float = REL_GAP
    abs_gap: float = ABS_GAP  #: (Nm/rad)^2, for optima at about zero
    max_nodes: int = 200000
    time_limit: float = 120.0  #: s per request
    #: local minima closer than this (N, max-abs in f) are one
    minimum_tol: float = MINIMUM_TOL
    #: certify the incumbent by the linearised bound before the tree and at a stopped tree
    #: (False: the tree alone, and the Lagrangian bound at a stopped tree)
    linearized: bool = True

    def certificate(self, prob: Problem, f: np.ndarray, objective: float) -> LinearizedCertificate:
        """The certificate of the in-bounds forces f of that objective, sound for every
        feasible f: the linearised bound's (without LPs where ``linearized`` is off: the
        Lagrangian bound's)."""
        lps = MAX_LPS if self.linearized else 0
        return linearized_certify(prob, f, objective, self.rel_gap, self.abs_gap, lps)

    def __post_init__(self) -> None:
        if not (self.rel_gap >= 0 and self.abs_gap > 0):
            raise ValueError("rel_gap must be >= 0 and abs_gap > 0")
        if self.max_nodes < 1 or not self.time_limit > 0:
            raise ValueError("max_nodes must be >= 1 and time_limit > 0")

    def gap_tolerance(self, upper: float) -> float:
        """The largest gap certified at the objective ``upper``."""
        return max(self.rel_gap * abs(upper), self.abs_gap)


#: a box of kernel coordinates: its lower and upper corners
Box = tuple[np.ndarray, np.ndarray]


def _cutoff(inc: Incumbent, opts: GlobalOptions) -> float:
    """A box bounded at or above this value cannot improve the incumbent by half the certified
    gap: it is closed."""
    return inc.value - 0.5 * opts.gap_tolerance(inc.value)


def _offer_relaxation(
    prob: Problem, opts: GlobalOptions, inc: Incumbent, a_rel: np.ndarray, root: Box
) -> None:
    """The upper bound (module docstring): J at the envelope relaxation's alpha, and a local
    SQP over the root box from there when that improves the incumbent; the relaxation's point
    itself is offered where the SQP does not improve on it and it lies in the polytope."""
    value = prob.objective(a_rel)
    if value < _cutoff(inc, opts):
        out = local_sqp(prob, a_rel, *root)
        if out is not None and out[1] < value:
            inc.offer(prob, out[0], out[1], opts.minimum_tol)
        elif np.all(prob.C @ a_rel <= prob.h + 1e-12 * (1 + prob.scale)):
            inc.offer(prob, a_rel, value, opts.minimum_tol, minimum=False)


def _convexity_bound(
    prob: Problem,
    opts: GlobalOptions,
    inc: Incumbent,
    lb: float,
    a_rel: np.ndarray,
    box: Box,
    gamma: float,
) -> float:
    """The convexity (alphaBB) bound of the box (module docstring), at least ``lb``: the
    minimum of J - gamma/2 sum (alpha_j - lo_j)(hi_j - alpha_j) (local SQP from ``a_rel``)
    less its linearisation's dual bound, tried only where its error gamma sum w_j^2 / 8 is
    below the incumbent's margin over ``lb``; the minimiser is offered to the incumbent."""
    blo, bhi = box
    if gamma * float(((bhi - blo) ** 2).sum()) / 8 < inc.value - lb:
        out = local_sqp(prob, a_rel, blo, bhi, gamma)
        if out is not None:
            a_hat, val, g, lam = out
            lb = max(lb, val + linear_dual_bound(prob, g, a_hat, lam, blo, bhi))
            true_val = prob.objective(a_hat)
            if true_val < inc.value:
                inc.offer(prob, a_hat, true_val, opts.minimum_tol)
    return lb


def _bound_box(
    prob: Problem, opts: GlobalOptions, inc: Incumbent, key: float, box: Box, root: Box
) -> tuple[float, Box] | None:
    """One box of the tree (module docstring): its lower bound, at least its parent's ``key``,
    from bound tightening, the envelope bound and the convexity bound, and its tightened
    sides; None where it holds no feasible point. The points found on the way are offered to
    the incumbent."""
    tight = tighten(prob, *box)
    if tight is None:
        return None
    blo, bhi, f_lo, f_hi = tight
    ranges = [law.derivative_ranges(a, b) for law, a, b in zip(prob.laws, f_lo, f_hi, strict=True)]
    env = envelope_bound(prob, blo, bhi, f_lo, f_hi, ranges)
    if env is None and is_empty(prob, blo, bhi):
        return None
    lb, a_rel = (key, 0.5 * (blo + bhi)) if env is None else env
    lb = max(lb, key)
    if env is not None:
        _offer_relaxation(prob, opts, inc, a_rel, root)
    if lb < _cutoff(inc, opts):
        gamma = max(0.0, -hessian_floor(prob, blo, bhi, f_lo, f_hi, ranges))
        lb = _convexity_bound(prob, opts, inc, lb, a_rel, (blo, bhi), gamma)
    return lb, (blo, bhi)


def _point_bound(prob: Problem, lb: float, box: Box) -> float:
    """The bound of a box that is numerically a point, at least ``lb``: J at its centre less
    its first order and ||H||_2 |radius|^2 over the half-widths."""
    blo, bhi = box
    centre, radius = 0.5 * (blo + bhi), 0.5 * (bhi - blo)
    J_c, g_c, H_c = prob.derivatives(centre)
    curv = float(np.linalg.norm(H_c, 2)) * float(radius @ radius)
    return max(lb, J_c - float(np.abs(g_c) @ radius) - curv)


def _halves(box: Box, j: int) -> tuple[Box, Box]:
    """The box bisected across its side ``j``."""
    blo, bhi = box
    mid = 0.5 * (blo[j] + bhi[j])
    left_hi, right_lo = bhi.copy(), blo.copy()
    left_hi[j], right_lo[j] = mid, mid
    return (blo, left_hi), (right_lo, bhi)


def _rel_gap(gap: float, value: float) -> float:
    """gap / |value|; at value 0: 0 for a zero gap, else inf."""
    return gap / abs(value) if value != 0 else (0.0 if gap == 0 else math.inf)


def _certificate(
    inc: Incumbent, opts: GlobalOptions, lower: float, nodes: int, stopped: bool, tiny: int
) -> dict:
    """The search's record: the lower bound (``lower``, at most the incumbent), the gap, the
    nodes explored, the point boxes, and whether it certifies the incumbent (module
    docstring)."""
    lower = min(lower, inc.value)
    gap = inc.value - lower
    return {
        "lower_bound": lower,
        "gap": gap,
        "rel_gap": _rel_gap(gap, inc.value),
        "nodes": nodes,
        "stopped": stopped,
        "point_boxes": tiny,
        "certified": (not stopped) and gap <= opts.gap_tolerance(inc.value),
    }


def search(
    prob: Problem, opts: GlobalOptions, starts: list[np.ndarray], deadline: float | None = None
) -> tuple[Incumbent, dict]:
    """Branch and bound (module docstring): the incumbent and the certificate. It stops at
    ``deadline`` (a ``time.perf_counter`` value; default: ``time_limit`` from now)."""
    t_end = time.perf_counter() + opts.time_limit if deadline is None else deadline
    root = root_box(prob)
    if root is None:
        return Incumbent(), {"infeasible": True}
    lo, hi, extremes = root
    inc = local_searches(prob, lo, hi, extremes, starts, opts.minimum_tol, t_end)
    # the linearised bound may close the gap (past the deadline the stopped tree's caller
    # computes it, as the bound at the answer)
    if opts.linearized and inc.alpha is not None and time.perf_counter() <= t_end:
        f = np.clip(prob.forces(inc.alpha), prob.f_min, prob.f_max)
        cert = opts.certificate(prob, f, prob.objective(prob.W.T @ (f - prob.f0)))
        if cert.certified:
            return inc, {**_certificate(inc, opts, cert.lower_bound, 0, False, 0), "lps": cert.lps}
    width = np.maximum(hi - lo, 1e-12)
    # best first: (the parent's bound, a tie-breaker in creation order, the box)
    heap: list[tuple[float, int, Box]] = [(-math.inf, 0, (lo, hi))]
    closed_min, nodes, counter, tiny = math.inf, 0, 1, 0
    stopped = False
    while heap:
        key, _, box = heapq.heappop(heap)
        if key >= _cutoff(inc, opts):  # every open box is bounded by key
            closed_min = min(closed_min, key)
            heap = []
            break
        if nodes >= opts.max_nodes or time.perf_counter() > t_end:
            heapq.heappush(heap, (key, 0, box))
            stopped = True
            break
        nodes += 1
        bounded = _bound_box(prob, opts, inc, key, box, (lo, hi))
        if bounded is None:
            continue
        lb, box = bounded
        if lb >= _cutoff(inc, opts):
            closed_min = min(closed_min, lb)
            continue
        scaled = (box[1] - box[0]) / width
        j = int(np.argmax(scaled))
        if scaled[j] < 1e-9:  # numerically a point: J at the centre, less its first order
            tiny += 1
            closed_min = min(closed_min, _point_bound(prob, lb, box))
            continue
        for half in _halves(box, j):
            heapq.heappush(heap, (lb, counter, half))
            counter += 1
    open_min = min((k for k, *_ in heap), default=math.inf)
    return inc, _certificate(inc, opts, min(closed_min, open_min), nodes, stopped, tiny)


@register(
    "global",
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
        tol = self.options.gap_tolerance(objective)
        lower = min(info["lower_bound"], objective)
        certified = not info["stopped"] and objective - lower <= tol
        if not certified:
            # a stopped tree: the linearised bound at the answer is sound too (it holds for
            # every feasible f, whatever the tree reached) and may close the gap
            dual = self.options.certificate(prob, f, objective).lower_bound
            info["dual_bound"] = dual
            lower = max(lower, dual)
            certified = objective - dual <= tol
        gap = objective - lower
        info.update(
            objective=objective,
            lower_bound=lower,
            gap=gap,
            rel_gap=_rel_gap(gap, objective),
            minima=sorted(v for v, _ in inc.minima),
            certified=certified,
        )
        status = Status.SOLVED if certified or not info["stopped"] else Status.ITERATION_LIMIT
        return Output(f=f, status=status, iterations=info["nodes"], info=info)


__all__ = ["BranchAndBound", "GlobalOptions", "search"]
