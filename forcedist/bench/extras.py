"""Sections that other parts of the toolkit provide, imported lazily: a section whose module is
not in this build is left out of the report with a note, never an error.

- ``forcedist.codegen.c_timing(model, solver, requests, repeats) -> dict`` (median_us, p99_us,
  max_us, instructions_max, instructions_worst_case, cpu): compiled C latency.
- ``forcedist.batch.throughput(model, requests) -> list[dict]`` (path, requests_per_s,
  max_abs_diff_vs_single): batched throughput.
- ``forcedist.atlas.label_achievable(model, requests) -> list[bool]``: whether each K_des is
  achievable at its torque.
"""

from __future__ import annotations

import importlib
import subprocess
from collections.abc import Callable
from typing import Any

from forcedist.errors import UsageError
from forcedist.model import HandModel
from forcedist.problem import Request


def provided(module: str, name: str) -> tuple[Callable[..., Any] | None, str]:
    """``forcedist.<module>.<name>``, or (None, why not)."""
    full = f"forcedist.{module}"
    try:
        mod = importlib.import_module(full)
    except ModuleNotFoundError as e:
        # the module, or a part of it, is not in this build (a missing third-party package
        # is an error)
        if e.name is None or not (e.name == full or e.name.startswith(f"{full}.")):
            raise
        return None, f"`{full}` is not in this build ({e})"
    fn = getattr(mod, name, None)
    if fn is None:
        return None, f"`{full}` has no `{name}` yet"
    return fn, ""


def achievable(model: HandModel, requests: list[Request]) -> tuple[list[bool | None], str]:
    """The atlas's labels (None each, with a note, when the atlas is absent)."""
    fn, why = provided("atlas", "label_achievable")
    if fn is None:
        return [None] * len(requests), why
    return [bool(x) for x in fn(model, requests)], ""


def compiled_timing(
    model: HandModel, solvers: list[str], requests: list[Request], repeats: int
) -> tuple[dict[str, dict[str, Any]], list[str]]:
    """C timings per solver name, and notes for those that could not be measured."""
    fn, why = provided("codegen", "c_timing")
    if fn is None:
        return {}, [why]
    out, notes = {}, []
    for name in solvers:
        try:
            out[name] = fn(model, name, requests, repeats)
        # a solver the code generator does not export, no C compiler, a failed build: noted,
        # so that the rest of the report is still written
        except (UsageError, OSError, subprocess.CalledProcessError) as e:
            notes.append(f"compiled `{name}`: {e}")
    return out, notes


def batch_throughput(model: HandModel, requests: list[Request]) -> tuple[list[dict[str, Any]], str]:
    fn, why = provided("batch", "throughput")
    if fn is None:
        return [], why
    return list(fn(model, requests)), ""
