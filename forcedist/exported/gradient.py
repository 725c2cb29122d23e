"""Algorithm 2 of the source, the projected gradient search on (7.7): its options, the loop body
written once (:func:`search_step`, against NumPy, JAX or CasADi expressions), and the exported
set of CasADi functions (:class:`GradientFunctions`). The NumPy and JAX solvers
(:mod:`forcedist.solvers.gradient`) and the code generator run the same :func:`search_step`.

Each iteration evaluates the cost C and gradient g of (7.7) at the trial point alpha - s g and
compares C with C_best. Three variants:

- ``printed``: the literal text of Algorithm 2. ``C, g <- cost(alpha - s g)`` runs before the
  test, so g is overwritten by the trial's gradient whether the trial is accepted or not, and on
  acceptance ``alpha <- alpha - s g`` uses that *new* g: alpha moves to alpha - s g_trial, a
  point whose cost was never evaluated (C_best holds the trial's cost). s only ever halves.
- ``errata``: the errata 7 fix only: on acceptance alpha becomes the trial point and g its
  gradient; on rejection g is kept and s halves. s never grows.
- ``corrected``: ``errata`` plus step growth: s grows by ``growth`` on acceptance, so the step
  adapts in both directions; s_0 = ``step`` (1e-3 by default) for every variant.

The bench's convergence table (``forcedist bench``, random suite) shows which change does what.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any, Literal, NamedTuple

import casadi as ca

from forcedist.backend import CASADI
from forcedist.exported.driver import Exported
from forcedist.exported.interior_point import PRIMAL_TOL
from forcedist.exported.options import RealtimeOptions, check_iterations
from forcedist.exported.request import RequestData
from forcedist.exported.sx import clip, finite, function, in_box
from forcedist.formulations.base import Formulation, StiffnessOptions, objective
from forcedist.model import HandModel


@dataclass(frozen=True)
class GradientOptions:
    variant: Literal["corrected", "errata", "printed"] = "corrected"
    iterations: int = 1000  #: N of Algorithm 2 (at most MAX_ITERATIONS)
    step: float = 1.0e-3  #: s_0
    #: alpha_0: ``midrange`` (the torque-exact forces nearest mid-range) or ``zero`` (f = pinv
    #: tau, as printed); a warm start given to ``run`` replaces either
    start: Literal["midrange", "zero"] = "midrange"
    growth: float = 2.0  #: ``corrected`` variant: step factor on acceptance
    #: solved when the final gradient norm is below this (relative to 1 + C)
    gtol: float = 1.0e-6
    record: bool = False  #: keep C_best per iteration in info["history"]

    def __post_init__(self) -> None:
        check_iterations(self, "iterations")
        if not (self.step > 0 and self.gtol > 0 and self.growth >= 1):
            raise ValueError("step and gtol must be > 0, growth >= 1")


class SearchState(NamedTuple):
    alpha: Any
    g: Any
    s: Any
    c_best: Any


def search_step(xp: Any, cost_grad: Any, opts: GradientOptions, st: SearchState) -> SearchState:
    """One iteration of Algorithm 2 (any variant), for xp = numpy, jax.numpy or CasADi."""
    trial = st.alpha - st.s * st.g
    c, g_trial = cost_grad(trial)
    accept = c < st.c_best
    c_best = xp.where(accept, c, st.c_best)
    if opts.variant == "printed":  # alpha <- alpha - s g with g already the trial's gradient
        alpha = xp.where(accept, st.alpha - st.s * g_trial, st.alpha)
        return SearchState(alpha, g_trial, xp.where(accept, st.s, 0.5 * st.s), c_best)
    alpha = xp.where(accept, trial, st.alpha)
    g = xp.where(accept, g_trial, st.g)
    grow = opts.growth if opts.variant == "corrected" else 1.0
    return SearchState(alpha, g, xp.where(accept, grow * st.s, 0.5 * st.s), c_best)


#: ``where`` for :func:`search_step` on CasADi expressions
_CASADI_XP = SimpleNamespace(where=ca.if_else)


class GradientFunctions(Exported):
    """Algorithm 2 on (7.7) as CasADi functions. State [alpha, g, s, C_best]; ``max_iter`` =
    ``iterations`` (N of Algorithm 2; no early exit, as in the Python solvers); the final test
    |grad C| <= gtol (1 + |C|) gives ``solved``. (7.7)'s bounds are soft: an answer outside
    [f_min, f_max] (by more than 1e-9 N) is replaced by the closest-torque forces with status
    iteration_limit, so the exported outputs are always in bounds (the Python ``gradient``
    returns such forces as they are). A warm start is used only when it is in bounds."""

    def __init__(
        self,
        model: HandModel,
        formulation: Formulation,
        fopts: StiffnessOptions,
        options: GradientOptions,
        prefix: str = "fd",
        fallback: RealtimeOptions | None = None,
    ) -> None:
        self.model, self.options, self.max_iter = model, options, options.iterations
        self.formulation_options = fopts
        rd = RequestData(model, prefix)
        r = model.kernel_dim
        self.state_size, self.data_size = 2 * r + 2, rd.size
        d, params = rd.d, rd.params
        self.setup = rd.setup
        alpha = ca.SX.sym("alpha", r)
        C = objective(CASADI, formulation.terms(CASADI, rd.hand, alpha, params, fopts), fopts.norm)
        cost_grad = function(f"{prefix}_cost", [alpha, d], [C, ca.gradient(C, alpha)])

        self.start = self._start_function(rd, prefix)
        state = ca.SX.sym("state", self.state_size)
        st = SearchState(state[:r], state[r : 2 * r], state[2 * r], state[2 * r + 1])
        new = search_step(_CASADI_XP, lambda a: cost_grad(a, d), options, st)
        nxt = ca.vertcat(new.alpha, new.g, new.s, new.c_best)
        self.step = function(
            f"{prefix}_step",
            [state, d],
            [nxt, ca.if_else(finite(nxt), 0, 2), ca.vertcat(new.c_best, new.s)],
            ["state", "data"],
            ["next", "flag", "measures"],
        )
        c, g = cost_grad(st.alpha, d)
        f_raw = rd.forces(st.alpha)
        solved = finite(ca.vertcat(c, g)) * (ca.norm_2(g) <= options.gtol * (1 + ca.fabs(c)))
        self.finish = function(
            f"{prefix}_finish",
            [state, d],
            [
                clip(f_raw, rd.lo, rd.hi),
                1 - in_box(f_raw, rd.lo, rd.hi, PRIMAL_TOL),
                solved,
                c,
                -ca.inf,  # no lower bound on the optimum: never certified
            ],
            ["state", "data"],
            ["f", "need_fallback", "solved", "objective", "lower_bound"],
        )
        self._driver_functions(prefix)
        self.fallback = rd.fallback(fallback or RealtimeOptions())

    def _start_function(self, rd: RequestData, prefix: str) -> ca.Function:
        """``<prefix>_start``: the state [alpha_0, 0, step, inf] from the mid-range forces
        (``start="midrange"``) or the warm start, else the torque-exact f0; one start, so
        the protocol's start index is unused."""
        options, params = self.options, rd.params
        f_start = (
            rd.f_start
            if options.start == "midrange"
            else ca.if_else(rd.prev_ok, rd.f_prev, params.f0)
        )
        a0 = params.basis.T @ (f_start - params.f0)
        return function(
            f"{prefix}_start",
            [rd.d, rd.f_prev, rd.have_prev, ca.SX.sym("index")],
            [ca.vertcat(a0, ca.DM.zeros(self.model.kernel_dim), options.step, ca.inf)],
            ["data", "f_prev", "have_prev", "index"],
            ["state"],
        )


__all__ = [
    "GradientFunctions",
    "GradientOptions",
    "SearchState",
    "search_step",
]
