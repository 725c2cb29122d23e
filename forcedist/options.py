"""Option values (from the CLI, a TOML file or a call) sorted into a solver's and a
formulation's option dataclasses, each value coerced to the field's type and checked (finite,
within :data:`~forcedist.validate.MAGNITUDE_LIMIT`; signs and ranges by the dataclasses'
``__post_init__``), so that a bad option is a :class:`UsageError` when the solver is made."""

from __future__ import annotations

import contextlib
import dataclasses
import json
import re
import typing
from typing import Any, Protocol

from forcedist.errors import UsageError
from forcedist.formulations.base import Formulation, StiffnessOptions
from forcedist.validate import is_real, real, real_array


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
        return _number(value, kind, field)
    if kind is str:
        if not isinstance(value, str) or not re.fullmatch(r"[A-Za-z0-9_.-]{1,64}", value):
            raise UsageError(f"{field} must be a name (letters, digits, _ . -)")
        return value
    if value is None:
        return None
    return _matrix(value, field)


def _number(value: Any, kind: type, field: str) -> int | float:
    """An int or float option: a real number within the magnitude limit (an int: integral)."""
    if not is_real(value):
        raise UsageError(f"{field} must be a {kind.__name__}, got {_show(value)}")
    x = real(value, field)
    if kind is int:
        if not x.is_integer():
            raise UsageError(f"{field} must be a int, got {_show(value)}")
        return int(x)
    return x


def _matrix(value: Any, field: str) -> tuple[tuple[float, ...], ...]:
    """A matrix option such as the weight W: a rectangular list of rows of real numbers (its
    shape is checked against the model by make_solver, StiffnessOptions.weight_matrix)."""
    if not isinstance(value, list) or not value or not all(isinstance(r, list) for r in value):
        raise UsageError(f"{field} must be a matrix (a JSON list of rows)")
    rows = real_array(value, (len(value), len(value[0])), field)
    return tuple(tuple(float(x) for x in row) for row in rows)


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


__all__ = [
    "OptionsOwner",
    "split_options",
]
