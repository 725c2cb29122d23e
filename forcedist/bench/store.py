"""The long-format CSV: rows written as they finish, read back to resume.

Resume: a row already in the CSV (same model, suite, request index, solver and formulation,
and the same request hash) is not run again. A row cut short by an interruption (its last
column, the JSON force list, does not parse) or corrupted (a cell that does not parse as its
column's type) is dropped and rerun, and so is every duplicate of a row after the first; the
run's notes say how many (:attr:`Store.skipped`). An unreadable sidecar counts as another
machine. A row whose request hash
differs from the current suite's request is a :class:`UsageError`: the CSV was made with other
suite parameters, and mixing them would compare different requests (use ``--fresh`` or another
``--out``). Rows are resumed only on the machine and software that measured them: the CSV's
sidecar ``results.machine.json`` records the CPU, Python and backend versions, and a CSV from
another machine (a fresh clone's committed results, an upgraded backend) is measured again, so
that a report's header always names where its numbers came from.
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from forcedist.bench.metrics import COLUMNS
from forcedist.bench.suites import Case
from forcedist.errors import UsageError

_INT = {"index", "iterations"}
_TEXT = {
    "suite",
    "model",
    "request",
    "kind",
    "expected",
    "solver",
    "formulation",
    "status",
    "request_hash",
}


def format_row(row: dict[str, Any]) -> dict[str, str]:
    """CSV text of a row: floats to 6 significant digits, forces to 9 (for resumed warm
    starts and force steps), booleans as true/false, unknown as empty."""
    out = {}
    for key in COLUMNS:
        v = row[key]
        if key == "f":
            out[key] = json.dumps([float(f"{x:.9g}") if math.isfinite(x) else None for x in v])
        elif v is None:
            out[key] = ""
        elif isinstance(v, bool):
            out[key] = "true" if v else "false"
        elif isinstance(v, float):
            out[key] = f"{v:.6g}"
        else:
            out[key] = str(v)
    return out


def parse_row(text: Mapping[str, str | None]) -> dict[str, Any] | None:
    """A row read back, or None when it is incomplete (cut by an interruption) or corrupted
    (a cell that does not parse as its column's type)."""
    if any(text.get(k) is None for k in COLUMNS) or None in text:
        return None
    try:
        return {key: _cell(key, str(text[key])) for key in COLUMNS}
    except (ValueError, TypeError, RecursionError):
        return None


def _cell(key: str, v: str) -> Any:
    """The cell ``v`` of column ``key`` as the column's type; ValueError or TypeError when it
    does not parse as that."""
    if key == "f":
        f = json.loads(v)
        if not isinstance(f, list):
            raise TypeError("the forces are not a list")
        return [math.nan if x is None else _number(x) for x in f]
    if key in _TEXT:
        if any(c < " " for c in v):  # control characters: a corrupted cell
            raise ValueError("a control character")
        return v
    if key in ("success", "achievable"):
        if v not in ("", "true", "false"):
            raise ValueError("not a boolean")
        return None if v == "" else v == "true"
    if key in _INT:
        return int(v)
    return float(v) if v != "" else math.nan


def _number(x: Any) -> float:
    if isinstance(x, bool) or not isinstance(x, int | float):
        raise TypeError("not a number")
    return float(x)


class Store:
    """The CSV of one suite folder."""

    def __init__(
        self, path: Path, fresh: bool = False, machine: dict[str, Any] | None = None
    ) -> None:
        self.path = path
        self.rows: list[dict[str, Any]] = []
        #: why the rows found were not resumed ("" when they were, or there were none)
        self.remeasured = ""
        #: what resuming skipped: corrupted rows and duplicates ("" when nothing)
        self.skipped = ""
        sidecar = path.with_suffix(".machine.json")
        if path.is_file() and not fresh:
            recorded = _read_sidecar(sidecar)
            if machine is not None and recorded != machine:
                self.remeasured = (
                    f"{path} was measured on another machine or software "
                    f"({_difference(recorded, machine)}): measured again here"
                )
            else:
                self.rows = self._read()
        path.parent.mkdir(parents=True, exist_ok=True)
        if machine is not None:
            sidecar.write_text(json.dumps(machine, indent=1, sort_keys=True) + "\n")
        self._rewrite(self.rows)  # drops cut rows; a fresh header when new
        self._file = path.open("a", newline="")
        self._writer = csv.DictWriter(self._file, fieldnames=COLUMNS)

    def _read(self) -> list[dict[str, Any]]:
        """The complete rows, each configuration and request once (the first kept); rows that
        do not parse (cut, corrupted) and duplicates are dropped, counted in :attr:`skipped`
        and measured again."""
        rows, bad = [], 0
        with self.path.open(newline="", errors="replace") as fh:
            reader = csv.DictReader(fh)
            try:
                fields = tuple(reader.fieldnames or ())
            except csv.Error:
                fields = ()
            if fields != COLUMNS:
                raise UsageError(
                    f"{self.path} has other columns than this version writes; "
                    "rerun with --fresh (it replaces that file) or choose another --out"
                )
            while True:
                try:
                    text = next(reader)
                except StopIteration:
                    break
                except csv.Error:  # a NUL byte, an oversized field
                    bad += 1
                    continue
                row = parse_row(text)
                if row is None:
                    bad += 1
                else:
                    rows.append(row)
        seen: set[tuple] = set()
        unique = []
        for r in rows:
            key = (r["model"], r["suite"], r["solver"], r["formulation"], r["index"])
            if key not in seen:
                seen.add(key)
                unique.append(r)
        duplicates = len(rows) - len(unique)
        if bad or duplicates:
            self.skipped = (
                f"{self.path}: {bad} incomplete or corrupted row(s) and {duplicates} duplicate(s) "
                "dropped on resume (measured again)"
            )
        return unique

    def _rewrite(self, rows: Iterable[dict[str, Any]]) -> None:
        tmp = self.path.with_suffix(".csv.tmp")
        with tmp.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=COLUMNS)
            writer.writeheader()
            writer.writerows(format_row(r) for r in rows)
        os.replace(tmp, self.path)

    def check(self, model: str, suite: str, cases: list[Case]) -> None:
        """Refuse to mix rows made from other requests with the current suite."""
        hashes = {c.index: c.fingerprint for c in cases}
        for r in self.rows:
            mine = r["model"] == model and r["suite"] == suite and r["index"] in hashes
            if mine and r["request_hash"] != hashes[r["index"]]:
                raise UsageError(
                    f"{self.path} holds results for other {suite} requests (request "
                    f"{r['request']} differs: other seed or suite parameters); rerun with "
                    "--fresh (it replaces that file) or choose another --out"
                )

    def done(self, model: str, suite: str, solver: str, formulation: str) -> dict[int, dict]:
        """The finished rows of one configuration, by request index."""
        return {
            r["index"]: r
            for r in self.rows
            if (r["model"], r["suite"], r["solver"], r["formulation"])
            == (model, suite, solver, formulation)
        }

    def append(self, row: dict[str, Any]) -> None:
        """Write a finished row now (so an interruption loses at most the current solve);
        the row is kept as read back from its CSV text, like a resumed one."""
        text = format_row(row)
        self._writer.writerow(text)
        self._file.flush()
        parsed = parse_row(text)
        if parsed is None:  # format_row writes every column
            raise RuntimeError(f"a row written to {self.path} does not read back")
        self.rows.append(parsed)

    def close(self) -> None:
        """Close, and rewrite the CSV sorted (model, solver, formulation, request) so that
        reruns diff cleanly."""
        self._file.close()
        self.rows.sort(key=lambda r: (r["model"], r["solver"], r["formulation"], r["index"]))
        self._rewrite(self.rows)


def _read_sidecar(path: Path) -> dict[str, Any] | None:
    """The machine record, or None when it is missing or unreadable (then the rows are
    measured again)."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError, RecursionError):
        return None
    return data if isinstance(data, dict) else None


def _difference(recorded: dict[str, Any] | None, machine: dict[str, Any]) -> str:
    if recorded is None:
        return "no machine record"
    keys = sorted(k for k in machine if recorded.get(k) != machine[k])
    return "differs in " + ", ".join(keys) if keys else "other record"


__all__ = [
    "Store",
    "format_row",
    "parse_row",
]
