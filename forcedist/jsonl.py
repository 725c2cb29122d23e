"""The JSON Lines format of ``forcedist solve``.

A request line: ``{"id": "...", "tau": [n], "K_des": [[n x n]], "q": [n]}`` (``q`` optional).
A result line: ``{"id", "line", "status", "f", "tau_error", "bound_violation",
"stiffness_error", "stiffness_error_max", "objective", "solve_time_us", "iterations",
"optimality", "lower_bound", "gap", "error"}``: ``optimality`` is "certified" (global, with the
proven ``lower_bound`` on the objective and ``gap`` = objective - lower_bound), "local" (a
checked stationary point) or "none"; ``lower_bound`` and ``gap`` are ``null`` where unknown.
Non-finite numbers are written as ``null`` so that every line is strict JSON.

Reading is per line and total: any bytes give one parsed line each, never an exception.
A line longer than :data:`LINE_LIMIT` bytes, not UTF-8, not JSON (any nesting depth, any
number of digits), not an object, or with unknown or missing fields is ``invalid_input`` with
an error naming the field; the numbers themselves are checked once, by
:meth:`Request.validated <forcedist.problem.Request.validated>`, when the line is solved. A
UTF-8 byte order mark at the start of the input is skipped.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import IO, Any

import numpy as np

from forcedist.errors import FieldError
from forcedist.problem import Request, Result

_FIELDS = {"id", "tau", "K_des", "q"}
#: the longest request line read (bytes); a request of a 20-joint hand takes ~10 kB
LINE_LIMIT = 1 << 20
_CHUNK = 1 << 16
_BOM = b"\xef\xbb\xbf"


@dataclass(frozen=True)
class Line:
    """One input line: its number (from 1), the request id, and either the request (not yet
    validated) or the error that makes it ``invalid_input``."""

    number: int
    id: str
    request: Request | None
    error: str = ""


def read_lines(stream: IO[bytes]) -> Iterator[tuple[int, bytes | None]]:
    """(line number, bytes without the line end) of a binary stream, read one line at a time;
    ``None`` for a line longer than :data:`LINE_LIMIT` (skipped to its end, never held)."""
    number = 0
    while True:
        raw = stream.readline(LINE_LIMIT + 1)
        if not raw:
            return
        number += 1
        if number == 1 and raw.startswith(_BOM):
            raw = raw[len(_BOM) :]
        if len(raw) > LINE_LIMIT and not raw.endswith(b"\n"):
            while raw and not raw.endswith(b"\n"):
                raw = stream.readline(_CHUNK)
            yield number, None
            continue
        yield number, raw.rstrip(b"\r\n")


def parse_line(number: int, raw: bytes | None) -> Line | None:
    """The request of one line (None for a blank line); never raises."""
    default_id = str(number)
    if raw is None:
        return Line(number, default_id, None, f"line: longer than {LINE_LIMIT} bytes")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        return Line(number, default_id, None, f"line: not UTF-8 (byte {e.start + 1})")
    if not text.strip():
        return None
    try:
        data = json.loads(text)  # NaN/Infinity parse; validation names their field
    except json.JSONDecodeError as e:
        return Line(number, default_id, None, f"line: not valid JSON ({e.msg} at column {e.colno})")
    except RecursionError:
        return Line(number, default_id, None, "line: JSON nested too deeply")
    except ValueError as e:  # e.g. an integer of more digits than Python converts
        return Line(number, default_id, None, f"line: not valid JSON ({e})")
    try:
        rid = _request_id(data, default_id)
        return Line(number, rid, _request(data, rid))
    except FieldError as e:
        rid = default_id if e.field == "id" else _request_id(data, default_id, strict=False)
        return Line(number, rid, None, str(e))


def _request_id(data: Any, default_id: str, strict: bool = True) -> str:
    rid = data.get("id", default_id) if isinstance(data, dict) else default_id
    if isinstance(rid, str) or (isinstance(rid, int) and not isinstance(rid, bool)):
        text = str(rid) if isinstance(rid, str) or abs(rid) < 10**64 else None
        if text is not None and len(text) <= 256:
            return text
    if strict:
        raise FieldError("id", "must be a string (at most 256 characters) or an integer")
    return default_id


def _request(data: Any, rid: str) -> Request:
    if not isinstance(data, dict):
        raise FieldError("line", "must be a JSON object")
    unknown = sorted(set(data) - _FIELDS)
    if unknown:
        raise FieldError(unknown[0][:64], f"unknown field (known: {', '.join(sorted(_FIELDS))})")
    for key in ("tau", "K_des"):
        if key not in data:
            raise FieldError(key, "missing")
    return Request(tau_des=data["tau"], K_des=data["K_des"], q=data.get("q"), id=rid)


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
        "iterations": int(result.iterations),
        "optimality": str(result.optimality),
        "lower_bound": None if result.lower_bound is None else _finite(result.lower_bound),
        "gap": None if result.gap is None else _finite(result.gap),
        "error": result.error,
    }


def result_line(rid: str, line_no: int, result: Result) -> str:
    """The result line as strict JSON text (with its newline)."""
    return json.dumps(result_record(rid, line_no, result), allow_nan=False) + "\n"


__all__ = [
    "LINE_LIMIT",
    "Line",
    "parse_line",
    "read_lines",
    "result_line",
    "result_record",
]
