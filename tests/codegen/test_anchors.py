"""The anchors of the compiled-C table (issue 22, item 4): each is generated and compiled,
solves a few feasible awiwi-index requests of the random suite in C, and its forces, judged,
reach the certified optimum of the ``global`` solver by the bench's own test; the table shows
them.
Measured: 13 s in the full suite (CI, 2026-12-18: 2 cores, two xdist workers, builds cached
by the files before it in its worker)."""

from __future__ import annotations

import dataclasses
import shutil

import pytest

from forcedist.bench.anchors import anchor_rows
from forcedist.bench.config import load_config
from forcedist.bench.reference import global_optimum
from forcedist.bench.report import compiled_table
from forcedist.bench.suites import make_suite
from forcedist.codegen.anchors import ANCHORS
from forcedist.models import get_model

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler (cc)")


@pytest.mark.parametrize("name", ANCHORS)
def test_anchor_reaches_the_certified_optimum_in_c(name):
    model, cfg = get_model("awiwi-index"), load_config()
    cfg = dataclasses.replace(cfg, compiled={**cfg.compiled, "anchors": [name], "repeats": 2})
    suite = make_suite("random", model, {**cfg.suites["random"], "n": 6}, seed=3)
    feasible = [c for c in suite.cases if c.feasible]
    best = {c.index: global_optimum("awiwi-index", c.request) for c in feasible}
    notes: list[str] = []
    row = anchor_rows(model, suite, cfg, best, notes)[name]
    assert notes == []
    assert row["requests"] == row["optima_known"] == len(feasible) >= 4
    assert row["failures"] == 0
    assert row["at_optimum"] == len(feasible), row
    assert row["objective_excess_max"] <= 1e-6 * max(o.objective for o in best.values())
    assert row["tau_error_max"] <= cfg.tau_tol and row["bound_violation_max"] <= cfg.bound_tol
    assert row["median_us"] > 0
    if shutil.which("valgrind"):
        assert 0 < row["instructions_median"] <= row["instructions_max"]
    line = compiled_table({name: row}, [], cfg, model.name).splitlines()[-1]
    assert line.split(" | ")[9] == f"{len(feasible)} / {len(feasible)}"


def test_an_unknown_anchor_is_noted_not_raised():
    model, cfg = get_model("awiwi-index"), load_config()
    cfg = dataclasses.replace(cfg, compiled={**cfg.compiled, "anchors": ["anchor:none"]})
    suite = make_suite("random", model, {**cfg.suites["random"], "n": 2}, seed=0)
    notes: list[str] = []
    assert anchor_rows(model, suite, cfg, {}, notes) == {}
    assert notes == [
        "compiled C latency: anchor `anchor:none`: unknown anchor 'anchor:none'; known: "
        + ", ".join(ANCHORS)
    ]
