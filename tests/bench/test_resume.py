"""Resume after interruption: finished rows are kept, cut rows rerun, other requests refused."""

import csv
import dataclasses

import pytest

from forcedist.bench.config import load_config
from forcedist.bench.metrics import COLUMNS
from forcedist.bench.runner import run_suite
from forcedist.errors import UsageError

SOLVERS = ["torque-closed-form", "ipopt"]


@pytest.fixture(scope="module")
def cfg():
    # the quick run's small settings, without its per-solver cap: 6 rows per configuration
    return dataclasses.replace(load_config().quick_run(), limit_all=None)


def _run(cfg, index, out, **kw):
    return run_suite(
        "stress",
        index,
        cfg,
        out=out,
        command="test",
        solvers=SOLVERS,
        formulations=["7.6"],
        n=6,
        progress=False,
        reference_dir=out / "reference",
        **kw,
    )


def _rows(path):
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("cut", ["half", "inside_forces"])
def test_resume_after_interruption(cfg, index, tmp_path, cut):
    _run(cfg, index, tmp_path)
    csv_path = tmp_path / "stress" / "results.csv"
    full = _rows(csv_path)
    configs = {(r["solver"], r["formulation"]) for r in full}
    # --solvers ipopt includes the ipopt profiles of the configuration
    assert configs == {("torque-closed-form", "7.6"), ("ipopt", "7.6"), ("ipopt[norm=max]", "7.6")}
    assert len(full) == 18
    # interrupt: keep the header and 7 rows, and part of the 8th row (up to half of it, or
    # into its last column, the quoted force list)
    lines = csv_path.read_text().splitlines(keepends=True)
    end = len(lines[8]) // 2 if cut == "half" else len(lines[8]) - 6
    csv_path.write_text("".join(lines[:8]) + lines[8][:end])
    kept = {(r["solver"], r["index"]): r for r in _rows(csv_path)[:7]}
    _run(cfg, index, tmp_path)
    again = _rows(csv_path)
    assert len(again) == 18
    assert len({(r["solver"], r["formulation"], r["index"]) for r in again}) == 18
    for r in again:
        old = kept.get((r["solver"], r["index"]))
        if old is not None:  # not rerun: the very same measurement
            assert r["solve_time_us"] == old["solve_time_us"]
            assert r["f"] == old["f"]
    assert list(again[0]) == list(COLUMNS)
    assert (tmp_path / "stress" / "report.md").is_file()


def test_other_requests_are_refused_and_fresh_starts_over(cfg, index, tmp_path):
    _run(cfg, index, tmp_path)
    first = _rows(tmp_path / "stress" / "results.csv")
    with pytest.raises(UsageError, match="--fresh"):
        _run(cfg, index, tmp_path, seed=1)
    _run(cfg, index, tmp_path, seed=1, fresh=True)
    fresh = _rows(tmp_path / "stress" / "results.csv")
    assert len(fresh) == len(first) == 18
    assert {r["request_hash"] for r in fresh}.isdisjoint({r["request_hash"] for r in first})


def test_rows_from_another_machine_are_measured_again(cfg, index, tmp_path):
    _run(cfg, index, tmp_path)
    csv_path = tmp_path / "stress" / "results.csv"
    sidecar = tmp_path / "stress" / "results.machine.json"
    before = _rows(csv_path)
    assert sidecar.is_file()
    # a resumed run on the same machine keeps every row as it was
    again = _run(cfg, index, tmp_path)
    assert _rows(csv_path) == before
    assert not any("another machine" in n for n in again.notes)
    # the same CSV on another CPU is not resumed: its rows are measured here again
    sidecar.write_text(sidecar.read_text().replace('"cpu": "', '"cpu": "Other CPU '))
    moved = _run(cfg, index, tmp_path)
    assert any("another machine or software (differs in cpu)" in n for n in moved.notes)
    after = _rows(csv_path)
    assert len(after) == len(before)
    assert [r["solve_time_us"] for r in after] != [r["solve_time_us"] for r in before]
    assert "Other CPU" not in sidecar.read_text()
