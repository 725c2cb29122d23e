"""SCIP (through pyscipopt) on (7.6) for models with quadratic springs: an independent global
solver, the cross-check of :mod:`forcedist.solvers.branch_bound`.

At the request's q, in the kernel coordinates of (7.7) (torque exact):

    min z  s.t.  z >= 0.5 ||w o (A t + B f - vec K_des)||^2,   f = f_0 + W alpha,
                 t_i^2 = k0_i^2 + 4 c_i f_i,  t_i >= 0,          f_min <= f <= f_max

(the same A, B, w as the branch and bound; t_i = k_t,i(f_i) = sqrt(k0^2 + 4 c f_i), exact for
f >= 0). SCIP's spatial branch and bound handles the nonconvex equalities; its dual bound is
the certificate, within its feasibility tolerance (``feastol``, relative) on those equalities:
the forces it returns are judged like every other solver's, and the lower bound it proves
holds for the problem with t_i^2 = k0^2 + 4 c f_i to that tolerance. Piecewise (polynomial,
table) laws are refused: SCIP has no piecewise-cubic expression (use ``global``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from forcedist.errors import UsageError
from forcedist.feasibility import closest_torque_forces
from forcedist.formulations.base import Formulation, StiffnessOptions
from forcedist.kernel import KernelForm, Problem, root_box
from forcedist.model import HandModel
from forcedist.problem import Request, Status
from forcedist.solvers.registry import Output, register
from forcedist.springs import QuadraticSpring


@dataclass(frozen=True)
class ScipOptions:
    rel_gap: float = 1e-6  #: SCIP's limits/gap
    abs_gap: float = 1e-9  #: SCIP's limits/absgap
    feastol: float = 1e-7  #: SCIP's numerics/feastol (relative)
    time_limit: float = 60.0  #: s per request


@register(
    "scip",
    formulations=("7.6",),
    options=ScipOptions,
    requires=("pyscipopt",),
    optimality="certified",
    summary="(7.6) globally by SCIP (quadratic springs only): the global solver's cross-check",
)
class Scip:
    def __init__(
        self,
        model: HandModel,
        formulation: Formulation,
        fopts: StiffnessOptions,
        options: ScipOptions,
    ) -> None:
        if not all(isinstance(s, QuadraticSpring) for s in model.springs):
            raise UsageError("solver 'scip' needs quadratic springs on every tendon; use 'global'")
        if np.any(model.f_min < 0):
            raise UsageError("solver 'scip' needs f_min >= 0 (the square-root law)")
        self.model, self.options = model, options
        self.springs = [s for s in model.springs if isinstance(s, QuadraticSpring)]
        # the same per-request data as the branch and bound
        self.data = KernelForm(model, fopts)

    def _infeasible(self, request: Request) -> Output:
        """An infeasible torque: the in-bounds forces closest to it, as `global` answers."""
        f, _ = closest_torque_forces(self.model, self.model.P(request.q), request.tau_des)
        return Output(f=f, status=Status.INFEASIBLE_TORQUE, info={"certified": False})

    def solve(self, request: Request, warm_start: np.ndarray | None) -> Output:
        prob = self.data.problem(request)
        root = root_box(prob)
        if root is None:
            return self._infeasible(request)
        scip, alpha = self._program(prob, root[0], root[1])
        scip.optimize()
        status = scip.getStatus()
        if scip.getNSols() == 0:
            if status == "infeasible":  # SCIP's proof that no in-bounds forces give the torque
                return self._infeasible(request)
            return Output(
                f=np.full(self.model.m, np.nan),
                status=Status.NUMERICAL_FAILURE,
                info={"scip_status": status},
            )
        sol = scip.getBestSol()
        a = np.array([scip.getSolVal(sol, v) for v in alpha])
        f = np.clip(prob.forces(a), prob.f_min, prob.f_max)
        upper = prob.objective(a)
        lower = float(scip.getDualbound())
        gap = upper - lower
        certified = status == "optimal" or status == "gaplimit"
        opts = self.options
        return Output(
            f=f,
            status=Status.SOLVED if certified else Status.ITERATION_LIMIT,
            iterations=int(scip.getNNodes()),
            info={
                "scip_status": status,
                "lower_bound": lower,
                "gap": gap,
                "rel_gap": gap / abs(upper) if upper else 0.0,
                "certified": certified and gap <= max(opts.rel_gap * abs(upper), opts.abs_gap),
            },
        )

    def _program(self, prob: Problem, lo: np.ndarray, hi: np.ndarray) -> tuple[Any, list[Any]]:
        """The SCIP model of the module docstring's program over the box [lo, hi] of alpha,
        with the options' limits, and its alpha variables."""
        import pyscipopt  # imported here: the registry lists the solver without loading SCIP

        opts = self.options
        scip = pyscipopt.Model()
        scip.hideOutput()
        scip.setParam("limits/gap", opts.rel_gap)
        scip.setParam("limits/absgap", opts.abs_gap)
        scip.setParam("numerics/feastol", opts.feastol)
        scip.setParam("limits/time", opts.time_limit)
        alpha = [scip.addVar(lb=lo[j], ub=hi[j]) for j in range(prob.r)]
        forces = []
        for i in range(prob.m):
            f = scip.addVar(lb=prob.f_min[i], ub=prob.f_max[i])
            scip.addCons(
                f == prob.f0[i] + pyscipopt.quicksum(prob.W[i, j] * alpha[j] for j in range(prob.r))
            )
            forces.append(f)
        ts = []  # t_i / k0_i (order 1..50: SCIP's tolerances are relative to order 1)
        for i, spring in enumerate(self.springs):
            g = 4 * spring.c / spring.k0**2
            t = scip.addVar(lb=np.sqrt(1 + g * prob.f_min[i]), ub=np.sqrt(1 + g * prob.f_max[i]))
            scip.addCons(t * t == 1 + g * forces[i])
            ts.append(spring.k0 * t)
        res = [
            pyscipopt.quicksum(
                prob.Aw[j, i] * ts[i] + prob.Bw[j, i] * forces[i] for i in range(prob.m)
            )
            - prob.w[j] * prob.kd[j]
            for j in range(len(prob.w))
        ]
        z = scip.addVar(lb=0.0)
        scip.addCons(z >= 0.5 * pyscipopt.quicksum(e * e for e in res))
        scip.setObjective(z, "minimize")
        return scip, alpha


__all__ = ["Scip", "ScipOptions"]
