"""Run any registered solver the same way: validate, time, judge, detect infeasible torque."""

from __future__ import annotations

import contextlib
import dataclasses
import json
import time
import typing
from typing import Any

import numpy as np

from forcedist.errors import FieldError, UsageError
from forcedist.feasibility import TORQUE_TOL, closest_torque_forces
from forcedist.judge import judge
from forcedist.model import HandModel
from forcedist.problem import Request, Result, Status
from forcedist.solvers import get_solver
from forcedist.solvers.registry import SolverSpec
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
        return result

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
    except (ValueError, TypeError) as e:
        raise UsageError(f"invalid option: {e}") from e


def _coerce(key: str, value: Any, owner: type) -> Any:
    """Turn a CLI string into the option's type (int, float, bool, literal string, matrix)."""
    kind = typing.get_type_hints(owner)[key]
    if isinstance(value, str):
        with contextlib.suppress(json.JSONDecodeError):
            value = json.loads(value)
    choices = typing.get_args(kind) if typing.get_origin(kind) is typing.Literal else ()
    if choices:
        if value not in choices:
            raise UsageError(f"option {key!r} must be one of {', '.join(map(str, choices))}")
        return value
    try:
        if kind is bool:
            if not isinstance(value, bool):
                raise TypeError
            return value
        if kind is int:
            if isinstance(value, bool) or not float(value).is_integer():
                raise TypeError
            return int(value)
        if kind is float:
            if isinstance(value, bool):
                raise TypeError
            return float(value)
    except (TypeError, ValueError) as e:
        raise UsageError(f"option {key!r} must be a {kind.__name__}, got {value!r}") from e
    if isinstance(value, list):  # a matrix option such as the weight W
        return tuple(tuple(float(x) for x in row) for row in value)
    return value
