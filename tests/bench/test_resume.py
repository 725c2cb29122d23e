"""Resume after interruption: finished rows are kept, cut rows rerun, other requests refused."""

import pytest

from forcedist.bench.metrics import COLUMNS
from forcedist.errors import UsageError

SOLVERS = ["torque-closed-form", "ipopt"]


@pytest.mark.parametrize("cut", ["half", "inside_forces"])
def test_resume_after_interruption(run_stress, csv_rows, tmp_path, cut):
    run_stress(tmp_path, SOLVERS)
    csv_path = tmp_path / "stress" / "results.csv"
    full = csv_rows(csv_path)
    configs = {(r["solver"], r["formulation"]) for r in full}
    # --solvers ipopt includes the ipopt profiles of the configuration
    assert configs == {("torque-closed-form", "7.6"), ("ipopt", "7.6"), ("ipopt[norm=max]", "7.6")}
    assert len(full) == 18
    # interrupt: keep the header and 7 rows, and part of the 8th row (up to half of it, or
    # into its last column, the quoted force list)
    lines = csv_path.read_text().splitlines(keepends=True)
    end = len(lines[8]) // 2 if cut == "half" else len(lines[8]) - 6
    csv_path.write_text("".join(lines[:8]) + lines[8][:end])
    kept = {(r["solver"], r["index"]): r for r in csv_rows(csv_path)[:7]}
    run_stress(tmp_path, SOLVERS)
    again = csv_rows(csv_path)
    assert len(again) == 18
    assert len({(r["solver"], r["formulation"], r["index"]) for r in again}) == 18
    for r in again:
        old = kept.get((r["solver"], r["index"]))
        if old is not None:  # not rerun: the very same measurement
            assert r["solve_time_us"] == old["solve_time_us"]
            assert r["f"] == old["f"]
    assert list(again[0]) == list(COLUMNS)
    assert (tmp_path / "stress" / "report.md").is_file()


def test_other_requests_are_refused_and_fresh_starts_over(run_stress, csv_rows, tmp_path):
    run_stress(tmp_path, SOLVERS)
    first = csv_rows(tmp_path / "stress" / "results.csv")
    with pytest.raises(UsageError, match="--fresh"):
        run_stress(tmp_path, SOLVERS, seed=1)
    run_stress(tmp_path, SOLVERS, seed=1, fresh=True)
    fresh = csv_rows(tmp_path / "stress" / "results.csv")
    assert len(fresh) == len(first) == 18
    assert {r["request_hash"] for r in fresh}.isdisjoint({r["request_hash"] for r in first})


def test_rows_from_another_machine_are_measured_again(run_stress, csv_rows, tmp_path):
    run_stress(tmp_path, SOLVERS)
    csv_path = tmp_path / "stress" / "results.csv"
    sidecar = tmp_path / "stress" / "results.machine.json"
    before = csv_rows(csv_path)
    assert sidecar.is_file()
    # a resumed run on the same machine keeps every row as it was
    again = run_stress(tmp_path, SOLVERS)
    assert csv_rows(csv_path) == before
    assert not any("another machine" in n for n in again.notes)
    # the same CSV on another CPU is not resumed: its rows are measured here again
    sidecar.write_text(sidecar.read_text().replace('"cpu": "', '"cpu": "Other CPU '))
    moved = run_stress(tmp_path, SOLVERS)
    assert any("another machine or software (differs in cpu)" in n for n in moved.notes)
    after = csv_rows(csv_path)
    assert len(after) == len(before)
    assert [r["solve_time_us"] for r in after] != [r["solve_time_us"] for r in before]
    assert "Other CPU" not in sidecar.read_text()
    # nor rows measured by other forcedist code (its source digest)
    sidecar.write_text(sidecar.read_text().replace("(source ", "(source 0"))
    changed = run_stress(tmp_path, SOLVERS)
    assert any("(differs in forcedist)" in n for n in changed.notes)
    assert [r["solve_time_us"] for r in csv_rows(csv_path)] != [r["solve_time_us"] for r in after]
