"""The anchors' rows of the compiled-C table (:mod:`forcedist.codegen.anchors`): each anchor
timed and counted on the suite's feasible requests, the same ones as the compiled solvers, its
forces judged and compared with the certified optimum by the bench's own test."""

from __future__ import annotations

import math
import subprocess
from collections.abc import Callable
from typing import Any

from forcedist.bench.config import BenchConfig
from forcedist.bench.metrics import is_success, suboptimality
from forcedist.bench.reference import Optimum
from forcedist.bench.suites import Suite
from forcedist.codegen.anchors import anchor_timing
from forcedist.errors import UsageError
from forcedist.model import HandModel
from forcedist.problem import Metrics


def reaches_optimum(cfg: BenchConfig) -> Callable[[Metrics, float], bool]:
    """The bench's test of an answer at the optimum J*: success (torque and bounds within
    their tolerances) and suboptimality at most ``subopt_tol``."""

    def reached(m: Metrics, optimum: float) -> bool:
        sub = suboptimality(m.objective, optimum, cfg.subopt_floor)
        return is_success("solved", m.tau_error, m.bound_violation, cfg) and sub <= cfg.subopt_tol

    return reached


def anchor_rows(
    model: HandModel, suite: Suite, cfg: BenchConfig, best: dict[int, Optimum], notes: list[str]
) -> dict[str, dict[str, Any]]:
    """The timing of every anchor of ``cfg.compiled["anchors"]`` by name; one that cannot be
    built or run is noted instead, so that the rest of the report is still written."""
    cases = [c for c in suite.cases if c.feasible]
    optima = [best[c.index].objective if c.index in best else math.nan for c in cases]
    rows = {}
    for name in cfg.compiled.get("anchors", ()):
        try:
            rows[name] = anchor_timing(
                model,
                name,
                [c.request for c in cases],
                int(cfg.compiled["repeats"]),
                optima=optima,
                reached=reaches_optimum(cfg),
            )
        except (UsageError, OSError, subprocess.CalledProcessError) as e:
            notes.append(f"compiled C latency: anchor `{name}`: {e}")
    return rows


__all__ = ["anchor_rows", "reaches_optimum"]
