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
Stopping at ``max_nodes`` or ``time_limit`` (checked before each local search too) returns the
incumbent with status ``iteration_limit`` and the bound and gap reached. The max-norm (7.10) is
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

    def __post_init__(self) -> None:
        if not (self.rel_gap >= 0 and self.abs_gap > 0):
            raise ValueError("rel_gap must be >= 0 and abs_gap > 0")
        if self.max_nodes < 1 or not self.time_limit > 0:
            raise ValueError("max_nodes must be >= 1 and time_limit > 0")

    def gap_tolerance(self, upper: float) -> float:
        """The largest gap certified at the objective ``upper``."""
        return max(self.rel_gap * abs(upper), self.abs_gap)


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
        box = tighten(prob, blo, bhi)
        if box is None:
            continue
        blo, bhi, f_lo, f_hi = box
        ranges = [
            law.derivative_ranges(a, b) for law, a, b in zip(prob.laws, f_lo, f_hi, strict=True)
        ]
        env = envelope_bound(prob, blo, bhi, f_lo, f_hi, ranges)
        if env is None and is_empty(prob, blo, bhi):
            continue
        lb, a_rel = (key, 0.5 * (blo + bhi)) if env is None else env
        lb = max(lb, key)
        if env is not None:
            value = prob.objective(a_rel)
            if value < inc.value - 0.5 * tol():
                out = local_sqp(prob, a_rel, lo, hi)
                if out is not None and out[1] < value:
                    inc.offer(prob, out[0], out[1], opts.minimum_tol)
                elif np.all(prob.C @ a_rel <= prob.h + 1e-12 * (1 + prob.scale)):
                    inc.offer(prob, a_rel, value, opts.minimum_tol, minimum=False)
        if lb < inc.value - 0.5 * tol():
            floor = hessian_floor(prob, blo, bhi, f_lo, f_hi, ranges)
            gamma = max(0.0, -floor)
            if gamma * float(((bhi - blo) ** 2).sum()) / 8 < inc.value - lb:
                out = local_sqp(prob, a_rel, blo, bhi, gamma)
                if out is not None:
                    a_hat, val, g, lam = out
                    lb = max(lb, val + linear_dual_bound(prob, g, a_hat, lam, blo, bhi))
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


__all__ = ["BranchAndBound", "GlobalOptions", "search"]
