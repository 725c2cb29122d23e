"""Run any registered solver the same way: validate, time, judge, detect infeasible torque."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from forcedist import interrupt
from forcedist.errors import FieldError, UsageError
from forcedist.feasibility import TORQUE_TOL, closest_torque_forces
from forcedist.formulations import get_formulation
from forcedist.formulations.base import Formulation, StiffnessOptions
from forcedist.judging import judge
from forcedist.kernel import KernelForm, stationarity
from forcedist.model import HandModel
from forcedist.options import split_options
from forcedist.problem import ACCEPT_TOL, Optimality, Request, Result, Status
from forcedist.solvers import get_solver
from forcedist.solvers.registry import SolverSpec
from forcedist.validate import MAGNITUDE_LIMIT


class BoundSolver:
    """A solver built for one model, formulation and set of options. ``build_time_us`` is the
    build cost, kept apart from the per-request ``solve_time_us``.

    Examples:
        >>> import numpy as np
        >>> from forcedist import Request
        >>> request = Request(tau_des=[0.1, 0.3, 0.2, 0.1], K_des=np.diag([2.0, 3.0, 2.0, 1.0]))
        >>> from forcedist import get_model, make_solver
        >>> solver = make_solver("ipopt", get_model("awiwi-index"), formulation="7.6")
        >>> str(solver.run(request).status)
        'solved'
        >>> str(solver.run(Request(tau_des=[1.0, 2.0], K_des=np.eye(2))).status)
        'invalid_input'
    """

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
        """Solve one request. Never raises for anything about the request: bad data is
        ``invalid_input`` (validated here, once), and any exception of the solver, the torque
        check or the judge is ``numerical_failure`` with its message; only an interrupt
        (``KeyboardInterrupt``) propagates, and an interrupted solve is never a result."""
        interrupt.check()  # one swallowed elsewhere (a library's callback) stops here
        try:
            req = request.validated(self.model.n)
        except FieldError as e:
            return Result.failed(self.model.m, Status.INVALID_INPUT, str(e))
        try:
            return self._run(req, warm_start)
        except Exception as e:
            interrupt.check()  # a native solver that turned Ctrl-C into its own error
            return Result.failed(
                self.model.m, Status.NUMERICAL_FAILURE, f"{type(e).__name__}: {e}"[:1000]
            )

    def _run(self, req: Request, warm_start: np.ndarray | None) -> Result:
        if warm_start is not None:
            warm_start = np.asarray(warm_start, float)
            if warm_start.shape != (self.model.m,) or not np.all(
                np.abs(warm_start) <= MAGNITUDE_LIMIT
            ):
                warm_start = None
        t0 = time.perf_counter_ns()
        out = self.impl.solve(req, warm_start)
        solve_time_us = (time.perf_counter_ns() - t0) / 1e3
        interrupt.check()
        result = Result(
            f=np.asarray(out.f, float),
            status=out.status,
            iterations=max(0, int(out.iterations)),
            solve_time_us=solve_time_us,
            info=out.info,
        )
        if result.status == Status.INVALID_INPUT:  # the solver's own input check
            result.error = str(out.info.get("error", "refused by the solver's input check"))
            return result
        weight = self.formulation_options.weight_matrix(self.model.n)
        result.metrics = judge(self.model, req, result.f, weight)
        if not np.all(np.isfinite(result.f)) or result.f.shape != (self.model.m,):
            result.status, result.error = Status.NUMERICAL_FAILURE, "the solver returned no forces"
        elif result.status == Status.INFEASIBLE_TORQUE or not result.metrics.feasible(TORQUE_TOL):
            self._check_torque(req, result, weight)
        label(result)
        self._label(req, result)
        return result

    #: a (7.6) answer is a stationary point ("local") when its first-order residual
    #: (:func:`forcedist.kernel.stationarity`) is at most this
    STATIONARITY_TOL = 1e-5

    def _label(self, req: Request, result: Result) -> None:
        """The optimality label: "certified" only with the solver's certificate, "local" only
        for a judged-successful answer whose stationarity is checked here ((7.6), Frobenius
        norm) or by the solver's own KKT test (other formulations), else "none". A solver's
        lower bound and gap are reported when solved and at its node or time limit (the bound
        it reached)."""
        claim, info = self.spec.optimality, result.info
        reached = result.status in (Status.SOLVED, Status.ITERATION_LIMIT)
        if reached and info.get("lower_bound") is not None:
            result.lower_bound, result.gap = float(info["lower_bound"]), float(info["gap"])
        if claim == "none" or not result.success:
            return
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
        """If the torque is infeasible, return the closest-torque forces, flagged; a solver's
        claim of an infeasible torque is checked the same way."""
        f, err = closest_torque_forces(self.model, self.model.P(req.q), req.tau_des)
        if err > TORQUE_TOL:
            claimed = result.status == Status.INFEASIBLE_TORQUE
            if not claimed:
                result.info["solver_status"] = str(result.status)
            result.status = Status.INFEASIBLE_TORQUE
            assert result.metrics is not None
            if not claimed or result.metrics.bound_violation > TORQUE_TOL:
                # the solver's own in-bounds closest forces are kept (e.g. realtime's 2-norm)
                result.f = f
                result.metrics = judge(self.model, req, f, weight)
        elif result.status == Status.INFEASIBLE_TORQUE:
            result.status = Status.NUMERICAL_FAILURE
            result.error = "the solver reported an infeasible torque, but the torque is feasible"


def label(result: Result) -> Result:
    """Honest statuses: ``solved`` only when the judge's torque and bound checks pass
    (:data:`~forcedist.problem.ACCEPT_TOL`) on the returned forces; a converged answer that
    misses them, as soft-bound (7.7) and penalty (7.5) formulations can, is ``approximate``."""
    m = result.metrics
    if result.status == Status.SOLVED and m is not None and not m.feasible(ACCEPT_TOL):
        result.info["solver_status"] = str(result.status)
        result.status = Status.APPROXIMATE
        result.error = (
            f"converged, but the forces miss the contract: tau_error {m.tau_error:.3g} Nm, "
            f"bound_violation {m.bound_violation:.3g} N (accepted: {ACCEPT_TOL:g})"
        )
    return result


def make_solver(
    solver: str,
    model: HandModel,
    formulation: str = "7.6",
    options: dict[str, Any] | None = None,
) -> BoundSolver:
    """Build a solver by name for ``model`` and ``formulation``. ``options`` mixes the solver's
    options and the formulation's (norm, weight, gammas...); an unknown key is a
    :class:`UsageError` naming it.

    Examples:
        >>> import numpy as np
        >>> from forcedist import Request
        >>> request = Request(tau_des=[0.1, 0.3, 0.2, 0.1], K_des=np.diag([2.0, 3.0, 2.0, 1.0]))
        >>> from forcedist import get_model, make_solver
        >>> model = get_model("awiwi-index")
        >>> solver = make_solver("realtime", model, options={"multistart": False})
        >>> str(solver.run(request).status)
        'solved'
    """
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
    form_opts.weight_matrix(model.n)  # the weight's shape against the model, now
    return BoundSolver(spec, model, form, form_opts, solver_opts)


__all__ = [
    "BoundSolver",
    "make_solver",
]
