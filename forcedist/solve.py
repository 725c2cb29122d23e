"""Run any registered solver the same way: validate, time, judge, detect infeasible torque."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from forcedist.errors import FieldError, UsageError
from forcedist.feasibility import TORQUE_TOL, closest_torque_forces
from forcedist.formulations import get_formulation
from forcedist.formulations.base import Formulation, StiffnessOptions
from forcedist.judge import judge
from forcedist.model import HandModel
from forcedist.options import split_options
from forcedist.problem import Optimality, Request, Result, Status
from forcedist.solvers import get_solver
from forcedist.solvers.branch_bound import KernelForm, stationarity
from forcedist.solvers.registry import SolverSpec


class BoundSolver:
    """A solver built for one model, formulation and set of options. ``build_time_us`` is the
    build cost, kept apart from the per-request ``solve_time_us``."""

    def __init__(
        self,
        spec: SolverSpec,
        model: HandModel,
        formulation: Formulation,
        formulation_options: StiffnessOptions,
        options: Any,
    ) -> None:
        self.spec = spec
        self.model = model
        self.formulation = formulation
        self.formulation_options = formulation_options
        self.options = options
        self._kernel: KernelForm | None = None
        t0 = time.perf_counter_ns()
        self.impl = spec.cls(model, formulation, formulation_options, options)
        self.build_time_us = (time.perf_counter_ns() - t0) / 1e3

    @property
    def name(self) -> str:
        return self.spec.name

    def run(self, request: Request, warm_start: np.ndarray | None = None) -> Result:
        """Solve one request; never raises for bad request data (status ``invalid_input``)."""
        try:
            req = request.validated(self.model.n)
        except FieldError as e:
            return Result(
                f=np.full(self.model.m, np.nan), status=Status.INVALID_INPUT, error=str(e)
            )
        if warm_start is not None:
            warm_start = np.asarray(warm_start, float)
            if warm_start.shape != (self.model.m,) or not np.all(np.isfinite(warm_start)):
                warm_start = None
        t0 = time.perf_counter_ns()
        try:
            out = self.impl.solve(req, warm_start)
        except (ArithmeticError, RuntimeError, np.linalg.LinAlgError) as e:
            # a backend failing on one request is data about that request, not a crash
            return Result(
                f=np.full(self.model.m, np.nan),
                status=Status.NUMERICAL_FAILURE,
                error=f"{type(e).__name__}: {e}",
            )
        solve_time_us = (time.perf_counter_ns() - t0) / 1e3
        result = Result(
            f=np.asarray(out.f, float),
            status=out.status,
            iterations=out.iterations,
            solve_time_us=solve_time_us,
            info=out.info,
        )
        weight = self.formulation_options.weight_matrix(self.model.n)
        result.metrics = judge(self.model, req, result.f, weight)
        if not result.metrics.feasible(TORQUE_TOL) and out.status != Status.INFEASIBLE_TORQUE:
            self._check_torque(req, result, weight)
        self._label(req, result)
        return result

    #: a (7.6) answer is a stationary point ("local") when its first-order residual
    #: (:func:`forcedist.solvers.branch_bound.stationarity`) is at most this
    STATIONARITY_TOL = 1e-5

    def _label(self, req: Request, result: Result) -> None:
        """The optimality label: "certified" only with the solver's certificate (and its lower
        bound and gap), "local" only for a judged-successful answer whose stationarity is
        checked here ((7.6), Frobenius norm) or by the solver's own KKT test (other
        formulations), else "none"."""
        claim, info = self.spec.optimality, result.info
        if claim == "none" or not result.success:
            return
        if info.get("lower_bound") is not None:
            result.lower_bound, result.gap = float(info["lower_bound"]), float(info["gap"])
        if claim == "certified" and info.get("certified"):
            result.optimality = Optimality.CERTIFIED
        elif self._stationary(req, result.f):
            result.optimality = Optimality.LOCAL

    def _stationary(self, req: Request, f: np.ndarray) -> bool:
        if self.formulation.key != "7.6":
            return True  # the solver's own KKT test on its formulation (status solved)
        if self.formulation_options.norm != "fro":
            return False
        if self._kernel is None:
            self._kernel = KernelForm(self.model, self.formulation_options)
        prob = self._kernel.problem(req)
        alpha = prob.W.T @ (f - prob.f0)
        return stationarity(prob, alpha) <= self.STATIONARITY_TOL

    def _check_torque(self, req: Request, result: Result, weight: np.ndarray) -> None:
        """If the torque is infeasible, return the closest-torque forces, flagged."""
        f, err = closest_torque_forces(self.model, self.model.P(req.q), req.tau_des)
        if err > TORQUE_TOL:
            result.info["solver_status"] = str(result.status)
            result.status = Status.INFEASIBLE_TORQUE
            result.f = f
            result.metrics = judge(self.model, req, f, weight)


def make_solver(
    solver: str,
    model: HandModel,
    formulation: str = "7.6",
    options: dict[str, Any] | None = None,
) -> BoundSolver:
    """Build a solver by name for ``model`` and ``formulation``. ``options`` mixes the solver's
    options and the formulation's (norm, weight, gammas...); an unknown key is a
    :class:`UsageError` naming it."""
    spec = get_solver(solver)
    form = get_formulation(formulation)
    if form.key not in spec.formulations:
        raise UsageError(
            f"solver {spec.name!r} does not solve ({form.key}); it solves "
            f"{', '.join(f'({k})' for k in spec.formulations)}"
        )
    if not spec.installed:
        raise UsageError(
            f"solver {spec.name!r} needs {', '.join(spec.requires)}, which is not "
            f"installed: {spec.install_hint}"
        )
    solver_opts, form_opts = split_options(spec, form, options or {})
    return BoundSolver(spec, model, form, form_opts, solver_opts)


__all__ = [
    "BoundSolver",
    "make_solver",
]
