"""Bench resume survives a corrupted CSV and sidecar: bad rows are skipped and reported, never
duplicated, and measured again (issue 10, item 4)."""

import csv

from forcedist.bench.store import Store


def test_corrupted_cells_and_duplicates(run_stress, csv_rows, tmp_path):
    run_stress(tmp_path, ["torque-closed-form"])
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
    run = run_stress(tmp_path, ["torque-closed-form"])
    assert sum("dropped on resume" in note for note in run.notes) == 1
    again = csv_rows(path)
    assert len(again) == 6
    assert len({(r["solver"], r["formulation"], r["index"]) for r in again}) == 6
    intact = {r["index"]: r["solve_time_us"] for r in csv.DictReader(lines[:1] + lines[4:7])}
    by_index = {r["index"]: r["solve_time_us"] for r in again}
    assert all(by_index[i] == t for i, t in intact.items())  # resumed, not measured again


def test_corrupted_sidecar_measures_again(run_stress, csv_rows, tmp_path):
    run_stress(tmp_path, ["torque-closed-form"])
    sidecar = tmp_path / "stress" / "results.machine.json"
    for text in ("{not json", "[1, 2]", "\xff", "[" * 100_000):
        sidecar.write_text(text)
        store = Store(tmp_path / "stress" / "results.csv", machine={"cpu": "x"})
        assert store.rows == [] and "another machine" in store.remeasured
        store.close()
