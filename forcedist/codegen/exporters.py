"""The solvers the code generator exports, each as an :class:`~forcedist.solvers.realtime.Exported`
set of CasADi functions with the same driver protocol:

- ``realtime``: the exact interior-point solver of (7.6),
  :class:`~forcedist.solvers.realtime.RealtimeFunctions`;
- ``gradient``: Algorithm 2, the projected gradient search on (7.7) (``variant`` corrected by
  default, errata 7), :class:`GradientFunctions`: the loop body is
  :func:`forcedist.solvers.gradient.search_step`, the same function the NumPy and JAX solvers
  run, here traced with CasADi.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import casadi as ca

from forcedist.backend import CASADI
from forcedist.errors import UsageError
from forcedist.model import HandModel
from forcedist.solve import split_options
from forcedist.solvers import get_solver
from forcedist.solvers.gradient import GradientOptions, SearchState, search_step
from forcedist.solvers.realtime import (
    PRIMAL_TOL,
    Exported,
    RealtimeFunctions,
    RealtimeOptions,
    RequestData,
    _clip,
    _finite,
    _function,
    _in_box,
)
from formulations import get_formulation
from formulations.base import Formulation, StiffnessOptions, objective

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
        rd = RequestData(model, prefix)
        r = model.kernel_dim
        self.state_size, self.data_size = 2 * r + 2, rd.size
        d, params = rd.d, rd.params
        self.setup = rd.setup
        alpha = ca.SX.sym("alpha", r)
        C = objective(CASADI, formulation.terms(CASADI, model, alpha, params, fopts), fopts.norm)
        cost_grad = _function(f"{prefix}_cost", [alpha, d], [C, ca.gradient(C, alpha)])

        f_start = (
            rd.f_start
            if options.start == "midrange"
            else ca.if_else(rd.prev_ok, rd.f_prev, params.f0)
        )
        a0 = params.basis.T @ (f_start - params.f0)
        self.start = _function(
            f"{prefix}_start",
            [d, rd.f_prev, rd.have_prev],
            [ca.vertcat(a0, ca.DM.zeros(r), options.step, ca.inf)],
            ["data", "f_prev", "have_prev"],
            ["state"],
        )
        state = ca.SX.sym("state", self.state_size)
        st = SearchState(state[:r], state[r : 2 * r], state[2 * r], state[2 * r + 1])
        new = search_step(_CASADI_XP, lambda a: cost_grad(a, d), options, st)
        nxt = ca.vertcat(new.alpha, new.g, new.s, new.c_best)
        self.step = _function(
            f"{prefix}_step",
            [state, d],
            [nxt, ca.if_else(_finite(nxt), 0, 2), ca.vertcat(new.c_best, new.s)],
            ["state", "data"],
            ["next", "flag", "measures"],
        )
        c, g = cost_grad(st.alpha, d)
        f_raw = rd.forces(st.alpha)
        solved = _finite(ca.vertcat(c, g)) * (ca.norm_2(g) <= options.gtol * (1 + ca.fabs(c)))
        self.finish = _function(
            f"{prefix}_finish",
            [state, d],
            [_clip(f_raw, rd.lo, rd.hi), 1 - _in_box(f_raw, rd.lo, rd.hi, PRIMAL_TOL), solved],
            ["state", "data"],
            ["f", "need_fallback", "solved"],
        )
        self.fallback = rd.fallback(fallback or RealtimeOptions())


@dataclass(frozen=True)
class Export:
    formulation: str
    builder: Any
    title: str  #: for the generated files
    method: str  #: one paragraph for the package README


#: the exportable solvers, by the name ``forcedist codegen --solver`` takes
EXPORTS: dict[str, Export] = {
    "realtime": Export(
        "7.6",
        RealtimeFunctions,
        "the exact real-time solver of (7.6)",
        "The exact solver of (7.6): the stiffness error 0.5 ||K_q(f) - K_des||_F^2 minimised with "
        "the torque exact (f = f_0(tau) + W alpha, W a basis of ker P^T) and the force bounds "
        "hard, by a primal-dual interior point in the kernel coordinates alpha (one small "
        "Cholesky solve per iteration, a fixed iteration cap).",
    ),
    "gradient": Export(
        "7.7",
        GradientFunctions,
        "the projected gradient search of (7.7) (Algorithm 2)",
        "Algorithm 2 of the source: a gradient search on (7.7) in the kernel of P^T (exact "
        "torque) with boundary potentials for the force limits, a fixed number of iterations; "
        "an answer outside the limits is replaced by the closest-torque forces (status "
        "iteration limit).",
    ),
}


def export_key(solver: str) -> str:
    """``realtime`` or ``gradient`` for a solver name, alias or ``c:<name>``; else a
    :class:`UsageError` listing what can be exported."""
    name = solver.removeprefix("c:")
    if name in EXPORTS:
        return name
    try:
        canonical = get_solver(name).name
    except UsageError:
        canonical = None
    for key in EXPORTS:
        if get_solver(key).name == canonical:
            return key
    raise UsageError(f"solver {solver!r} cannot be exported to C; exportable: {', '.join(EXPORTS)}")


def build_export(
    model: HandModel,
    key: str,
    fopts: StiffnessOptions,
    options: Any,
    prefix: str = "fd",
) -> Exported:
    """The exported functions of ``EXPORTS[key]`` from option dataclasses."""
    spec = EXPORTS[key]
    return spec.builder(model, get_formulation(spec.formulation), fopts, options, prefix)


def exported(
    model: HandModel, solver: str, options: dict[str, Any] | None = None, prefix: str = "fd"
) -> Exported:
    """The exported functions of ``solver`` for ``model``; ``options`` mixes the solver's and
    the formulation's, as for :func:`forcedist.solve.make_solver`."""
    key = export_key(solver)
    form = get_formulation(EXPORTS[key].formulation)
    solver_opts, form_opts = split_options(get_solver(key), form, dict(options or {}))
    return build_export(model, key, form_opts, solver_opts, prefix)
