"""The JSON Lines format of ``forcedist solve``.

A request line: ``{"id": "...", "tau": [n], "K_des": [[n x n]], "q": [n]}`` (``q`` optional).
A result line: ``{"id", "line", "status", "f", "tau_error", "bound_violation",
"stiffness_error", "stiffness_error_max", "objective", "solve_time_us", "iterations",
"optimality", "lower_bound", "gap", "error"}``: ``optimality`` is "certified" (global, with the
proven ``lower_bound`` on the objective and ``gap`` = objective - lower_bound), "local" (a
checked stationary point) or "none"; ``lower_bound`` and ``gap`` are ``null`` where unknown.
Non-finite numbers are written as ``null`` so that every line is strict JSON.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from forcedist.errors import FieldError
from forcedist.problem import Request, Result

_FIELDS = {"id", "tau", "K_des", "q"}


def parse_request(line: str, n: int, default_id: str) -> Request:
    """One request line, validated for n joints; a :class:`FieldError` names the bad field."""
    try:
        data = json.loads(line)  # NaN/Infinity parse; validation names their field
    except json.JSONDecodeError as e:
        raise FieldError("line", f"not valid JSON ({e.msg} at column {e.colno})") from e
    if not isinstance(data, dict):
        raise FieldError("line", "must be a JSON object")
    unknown = sorted(set(data) - _FIELDS)
    if unknown:
        raise FieldError(unknown[0], f"unknown field (known: {', '.join(sorted(_FIELDS))})")
    for key in ("tau", "K_des"):
        if key not in data:
            raise FieldError(key, "missing")
    rid = data.get("id", default_id)
    if not isinstance(rid, str | int):
        raise FieldError("id", "must be a string or an integer")
    if not isinstance(data["K_des"], list) or not all(isinstance(r, list) for r in data["K_des"]):
        raise FieldError("K_des", f"must be a {n} x {n} list of rows")
    # raw JSON values (K_des a list of rows): validated() below converts and checks them
    req = Request(tau_des=data["tau"], K_des=data["K_des"], q=data.get("q"), id=str(rid))  # pyright: ignore[reportArgumentType]
    return req.validated(n)


def request_id(line: str, default_id: str) -> str:
    """The id of a line that failed to parse, if it can be read at all."""
    try:
        data = json.loads(line)
        rid = data.get("id", default_id) if isinstance(data, dict) else default_id
        return str(rid) if isinstance(rid, str | int) else default_id
    except (json.JSONDecodeError, ValueError):
        return default_id


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def result_record(rid: str, line_no: int, result: Result) -> dict[str, Any]:
    """The result line for one request."""
    m = result.metrics
    return {
        "id": rid,
        "line": line_no,
        "status": str(result.status),
        "f": [_finite(x) for x in np.asarray(result.f, float)],
        "tau_error": _finite(m.tau_error) if m else None,
        "bound_violation": _finite(m.bound_violation) if m else None,
        "stiffness_error": _finite(m.stiffness_error) if m else None,
        "stiffness_error_max": _finite(m.stiffness_error_max) if m else None,
        "objective": _finite(m.objective) if m else None,
        "solve_time_us": _finite(result.solve_time_us),
        "iterations": result.iterations,
        "optimality": str(result.optimality),
        "lower_bound": None if result.lower_bound is None else _finite(result.lower_bound),
        "gap": None if result.gap is None else _finite(result.gap),
        "error": result.error,
    }


__all__ = [
    "parse_request",
    "request_id",
    "result_record",
]
