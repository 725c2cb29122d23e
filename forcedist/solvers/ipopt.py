"""IPOPT through CasADi, for (7.5), (7.6) and (7.7).

The formulation's symbolic definition is built once per model as a CasADi SX graph with the
request as parameters; IPOPT gets exact first and second derivatives. The max-norm (7.10) is
solved in epigraph form (min t s.t. -t <= E_ij <= t). Bounds are honoured exactly:
``bound_relax_factor = 0`` and ``honor_original_bounds = yes`` (with IPOPT's default relaxation
the forces leave [f_min, f_max] by up to ~1e-6 N).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Literal

import casadi as ca
import numpy as np

from forcedist import interrupt
from forcedist.backend import CASADI
from forcedist.errors import UsageError
from forcedist.exported.request import RequestCoupling, request_geometry
from forcedist.feasibility import midrange_forces
from forcedist.formulations.base import Formulation, StiffnessOptions, numeric_params, objective
from forcedist.model import ConstantCoupling, HandModel
from forcedist.problem import Request, Status
from forcedist.solvers.registry import Output, register
from forcedist.symbolic import casadi_params, pack_params

_STATUS = {
    "Solve_Succeeded": Status.SOLVED,
    "Solved_To_Acceptable_Level": Status.SOLVED,
    "Maximum_Iterations_Exceeded": Status.ITERATION_LIMIT,
    "Infeasible_Problem_Detected": Status.INFEASIBLE_TORQUE,
}


@dataclass(frozen=True)
class IpoptOptions:
    max_iter: int = 500
    tol: float = 1e-10
    #: start from the mid-range torque-exact forces (clipped to the bounds), or from the warm
    #: start given to ``run`` when there is one
    start: Literal["midrange", "warm"] = "warm"
    #: IPOPT's linear solver; one other than MUMPS (the one CasADi ships) is checked when the
    #: solver is made
    linear_solver: str = "mumps"

    def __post_init__(self) -> None:
        if self.max_iter < 0 or not self.tol > 0:
            raise ValueError("max_iter must be >= 0 and tol > 0")


@register(
    "ipopt",
    formulations=("7.5", "7.6", "7.7"),
    options=IpoptOptions,
    summary="IPOPT interior point through CasADi (exact Hessian)",
    requires=("casadi",),
    optimality="local",
)
class Ipopt:
    def __init__(
        self,
        model: HandModel,
        formulation: Formulation,
        fopts: StiffnessOptions,
        options: IpoptOptions,
    ) -> None:
        self.model, self.form, self.options = model, formulation, options
        if options.linear_solver != "mumps":
            _check_linear_solver(options.linear_solver)
        params, p = casadi_params(model)
        hand, self.geometry = model, None
        geometry = _request_geometry(model)
        if geometry is not None:
            coupling_of, self.geometry = geometry
            values = ca.SX.sym("geometry", self.geometry.numel_out(0))
            p = ca.vertcat(p, values)
            hand = replace(model, coupling=coupling_of(values))
        x = ca.SX.sym("x", formulation.variable_size(model))
        terms = formulation.terms(CASADI, hand, x, params, fopts)
        g, lbg, ubg = [], [], []
        if terms.torque_equality:
            g.append(hand.joint_torque(CASADI, terms.forces, params.q) - params.tau_des)
            lbg += [0.0] * model.n
            ubg += [0.0] * model.n
        if fopts.norm == "max":
            t = ca.SX.sym("t")
            E = ca.vec(terms.stiffness)
            g += [E - t, E + t]
            lbg += [-np.inf] * E.numel() + [0.0] * E.numel()
            ubg += [0.0] * E.numel() + [np.inf] * E.numel()
            J = terms.stiffness_weight * t + terms.penalty
            x_all = ca.vertcat(x, t)
        else:
            J = objective(CASADI, terms, "fro")
            x_all = x
        self.n_extra = x_all.numel() - x.numel()
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        self.lbx = np.full(x_all.numel(), -np.inf)
        self.ubx = np.full(x_all.numel(), np.inf)
        if terms.hard_bounds:
            self.lbx[: model.m], self.ubx[: model.m] = model.f_min, model.f_max
        nlp = {"x": x_all, "p": p, "f": J, "g": ca.vertcat(*g) if g else ca.SX(0, 1)}
        self.solver = ca.nlpsol("ipopt", "ipopt", nlp, _nlpsol_options(options))

    def solve(self, request: Request, warm_start: np.ndarray | None) -> Output:
        model = self.model
        params = numeric_params(model, request.tau_des, request.K_des, request.q)
        if warm_start is None or self.options.start == "midrange":
            f_start = midrange_forces(model, request.tau_des, request.q)
        else:
            f_start = warm_start
        f_start = np.clip(f_start, model.f_min, model.f_max)
        x0 = f_start if self.form.variable == "f" else params.basis.T @ (f_start - params.f0)
        x0 = np.concatenate([x0, np.ones(self.n_extra)])
        p = pack_params(params)
        if self.geometry is not None:  # the tendon geometry at q, once per request
            p = np.concatenate([p, np.asarray(self.geometry(params.q)).ravel()])
        sol = self.solver(x0=x0, p=p, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        stats = self.solver.stats()
        interrupt.check()  # CasADi turns Ctrl-C into a stopped solve
        x = np.asarray(sol["x"]).ravel()[: x0.size - self.n_extra]
        f = x if self.form.variable == "f" else params.f0 + params.basis @ x
        status = _STATUS.get(stats["return_status"], Status.NUMERICAL_FAILURE)
        return Output(
            f=f,
            status=status,
            iterations=max(0, int(stats.get("iter_count", 0))),
            info={"return_status": stats["return_status"], "objective": float(sol["f"])},
        )


def _nlpsol_options(options: IpoptOptions) -> dict:
    """CasADi's ``nlpsol`` options: silent, the bounds held exactly (no relaxation)."""
    return {
        "print_time": False,
        "ipopt": {
            "print_level": 0,
            "sb": "yes",
            "max_iter": options.max_iter,
            "tol": options.tol,
            "constr_viol_tol": 1e-12,
            "bound_relax_factor": 0.0,
            "honor_original_bounds": "yes",
            "linear_solver": options.linear_solver,
        },
    }


def _request_geometry(
    model: HandModel,
) -> tuple[Callable[[ca.SX], RequestCoupling], ca.Function] | None:
    """For a position-dependent coupling: (the coupling read from a column of geometry
    parameters, the function q -> that column), as the exported solvers' ``setup`` holds it
    (:func:`forcedist.exported.request.request_geometry`). None for a constant coupling."""
    if isinstance(model.coupling, ConstantCoupling):
        return None
    q = ca.SX.sym("q", model.n)
    _, values, read = request_geometry(model, q)
    return read, ca.Function("geometry", [q], [values])


def _check_linear_solver(name: str) -> None:
    """A :class:`UsageError` unless IPOPT can use linear solver ``name`` (one tiny solve: an
    unavailable one fails every solve, with garbage iteration counts)."""
    x = ca.SX.sym("x")
    probe = ca.nlpsol(
        "probe",
        "ipopt",
        {"x": x, "f": (x - 1) ** 2},
        {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes", "linear_solver": name}},
    )
    try:
        probe(x0=0.0)
        ok = probe.stats()["return_status"] == "Solve_Succeeded"
    except RuntimeError:
        ok = False
    if not ok:
        raise UsageError(
            f"option 'linear_solver': IPOPT cannot use {name!r} here (not installed or not a "
            "linear solver); 'mumps' is always available"
        )


__all__ = [
    "Ipopt",
    "IpoptOptions",
]
