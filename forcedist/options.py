"""Option values (from the CLI, a TOML file or a call) sorted into a solver's and a
formulation's option dataclasses, each value coerced to the field's type."""

from __future__ import annotations

import contextlib
import dataclasses
import json
import typing
from typing import Any, Protocol

from forcedist.errors import UsageError
from forcedist.formulations.base import Formulation, StiffnessOptions


class OptionsOwner(Protocol):
    """What owns an options dataclass: a registered solver
    (:class:`~forcedist.solvers.registry.SolverSpec`) or an exported one
    (:class:`~forcedist.exported.Export`)."""

    @property
    def name(self) -> str: ...

    @property
    def options(self) -> type: ...


def split_options(
    spec: OptionsOwner, form: Formulation, values: dict[str, Any]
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


__all__ = [
    "OptionsOwner",
    "split_options",
]
