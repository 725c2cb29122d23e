"""Run any registered solver the same way: validate, time, judge, detect infeasible torque."""

from __future__ import annotations

import contextlib
import dataclasses
import json
import re
import time
import typing
from typing import Any

import numpy as np

from forcedist import interrupt
from forcedist.errors import FieldError, UsageError
from forcedist.feasibility import TORQUE_TOL, closest_torque_forces
from forcedist.judge import judge
from forcedist.model import HandModel
from forcedist.problem import ACCEPT_TOL, Request, Result, Status
from forcedist.solvers import get_solver
from forcedist.solvers.registry import SolverSpec
from forcedist.validate import MAGNITUDE_LIMIT, is_real, real, real_array
from formulations import get_formulation
from formulations.base import Formulation, StiffnessOptions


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
        return label(result)

    def _check_torque(self, req: Request, result: Result, weight: np.ndarray) -> None:
        """If the torque is infeasible, return the closest-torque forces, flagged; a solver's
        claim of an infeasible torque is checked the same way."""
        f, err = closest_torque_forces(self.model, self.model.P(req.q), req.tau_des)
        if err > TORQUE_TOL:
            if result.status != Status.INFEASIBLE_TORQUE:
                result.info["solver_status"] = str(result.status)
            result.status = Status.INFEASIBLE_TORQUE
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
    form_opts.weight_matrix(model.n)  # the weight's shape against the model, now
    return BoundSolver(spec, model, form, form_opts, solver_opts)


def split_options(
    spec: SolverSpec, form: Formulation, values: dict[str, Any]
) -> tuple[Any, StiffnessOptions]:
    """Sort option values into the solver's and the formulation's option dataclasses."""
    solver_fields = {f.name for f in dataclasses.fields(spec.options)}
    form_fields = {f.name for f in dataclasses.fields(form.options)}
    ours: dict[str, Any] = {}
    theirs: dict[str, Any] = {}
    for key, value in values.items():
        if key in solver_fields:
            ours[key] = _coerce(key, value, spec.options)
        elif key in form_fields:
            theirs[key] = _coerce(key, value, form.options)
        else:
            known = ", ".join(sorted(solver_fields | form_fields))
            raise UsageError(
                f"option {key!r} is not known to solver {spec.name!r} with "
                f"({form.key}); known: {known}"
            )
    try:
        return spec.options(**ours), form.options(**theirs)
    except UsageError:
        raise
    except (ValueError, TypeError) as e:
        raise UsageError(f"invalid option: {e}") from e


def _coerce(key: str, value: Any, owner: type) -> Any:
    """Turn a CLI string (or a Python value) into the option's type, strictly: a bool is
    ``true``/``false``; an int or a float is a finite real number of magnitude at most
    :data:`~forcedist.validate.MAGNITUDE_LIMIT` (never a string or a boolean); a literal is one
    of its choices; a matrix is a rectangular list of rows of such numbers."""
    kind = typing.get_type_hints(owner)[key]
    field = f"option {key!r}"
    if isinstance(value, str):
        with contextlib.suppress(ValueError, RecursionError):  # JSON text, else the string
            value = json.loads(value)
    choices = typing.get_args(kind) if typing.get_origin(kind) is typing.Literal else ()
    if choices:
        if not isinstance(value, str) or value not in choices:
            raise UsageError(f"{field} must be one of {', '.join(map(str, choices))}")
        return value
    if kind is bool:
        if not isinstance(value, bool):
            raise UsageError(f"{field} must be true or false, got {_show(value)}")
        return value
    if kind in (int, float):
        if not is_real(value):
            raise UsageError(f"{field} must be a {kind.__name__}, got {_show(value)}")
        x = real(value, field)
        if kind is int:
            if not x.is_integer():
                raise UsageError(f"{field} must be a int, got {_show(value)}")
            return int(x)
        return x
    if kind is str:
        if not isinstance(value, str) or not re.fullmatch(r"[A-Za-z0-9_.-]{1,64}", value):
            raise UsageError(f"{field} must be a name (letters, digits, _ . -)")
        return value
    if value is None:
        return None
    # a matrix option such as the weight W: its shape is checked against the model by
    # make_solver (StiffnessOptions.weight_matrix)
    if not isinstance(value, list) or not value or not all(isinstance(r, list) for r in value):
        raise UsageError(f"{field} must be a matrix (a JSON list of rows)")
    rows = real_array(value, (len(value), len(value[0])), field)
    return tuple(tuple(float(x) for x in row) for row in rows)


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."
