"""Bench resume survives a corrupted CSV and sidecar: bad rows are skipped and reported, never
duplicated, and measured again (issue 10, item 4)."""

import csv
import dataclasses

import pytest

from forcedist.bench.config import load_config
from forcedist.bench.runner import run_suite
from forcedist.bench.store import Store


@pytest.fixture(scope="module")
def cfg():
    return dataclasses.replace(load_config().quick_run(), limit_all=None)


def _run(cfg, index, out):
    return run_suite(
        "stress",
        index,
        cfg,
        out=out,
        command="test",
        solvers=["torque-closed-form"],
        formulations=["7.6"],
        n=6,
        progress=False,
        reference_dir=out / "reference",
    )


def _rows(path):
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_corrupted_cells_and_duplicates(cfg, index, tmp_path):
    _run(cfg, index, tmp_path)
    path = tmp_path / "stress" / "results.csv"
    lines = path.read_text().splitlines(keepends=True)
    assert len(lines) == 7
    header = lines[0].rstrip().split(",")
    col = header.index("solve_time_us")
    bad = lines[1].split(",")
    bad[col] = "fast"  # a float column with text
    corrupted = [
        lines[0],
        ",".join(bad),
        lines[2].replace("[", "{", 1),  # the force list not a list
        lines[3].replace(",", ",\0", 1),  # a NUL byte
        lines[4],
        lines[4],  # a duplicate
        lines[5],
        lines[6],
        lines[6],
    ]
    path.write_text("".join(corrupted))
    store = Store(path, machine=None)
    assert len(store.rows) == 3  # lines 4, 5 and 6, once each
    assert store.skipped.endswith(
        "3 incomplete or corrupted row(s) and 2 duplicate(s) dropped on resume (measured again)"
    )
    store.close()
    path.write_text("".join(corrupted))
    run = _run(cfg, index, tmp_path)
    assert sum("dropped on resume" in note for note in run.notes) == 1
    again = _rows(path)
    assert len(again) == 6
    assert len({(r["solver"], r["formulation"], r["index"]) for r in again}) == 6
    intact = {r["index"]: r["solve_time_us"] for r in csv.DictReader(lines[:1] + lines[4:7])}
    by_index = {r["index"]: r["solve_time_us"] for r in again}
    assert all(by_index[i] == t for i, t in intact.items())  # resumed, not measured again


def test_corrupted_sidecar_measures_again(cfg, index, tmp_path):
    _run(cfg, index, tmp_path)
    sidecar = tmp_path / "stress" / "results.machine.json"
    for text in ("{not json", "[1, 2]", "\xff", "[" * 100_000):
        sidecar.write_text(text)
        store = Store(tmp_path / "stress" / "results.csv", machine={"cpu": "x"})
        assert store.rows == [] and "another machine" in store.remeasured
        store.close()
