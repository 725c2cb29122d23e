"""`forcedist bench --quick` end to end: the files, their columns and plausible numbers."""

import csv
import json
import re

import pytest

from forcedist.bench.metrics import COLUMNS
from forcedist.cli import main

ARGS = [
    "bench",
    "--quick",
    "--suite",
    "random,trajectory",
    "--solvers",
    "torque-closed-form,ipopt,gradient",
    "--formulations",
    "7.6,7.7",
    "--no-progress",
    "--recommend",
]


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    folder = tmp_path_factory.mktemp("bench")
    assert main([*ARGS, "--out", str(folder)]) == 0
    return folder


def _rows(path):
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        assert tuple(reader.fieldnames) == COLUMNS
        return list(reader)


def test_files(out):
    for suite in ("random", "trajectory"):
        folder = out / suite
        for name in ("results.csv", "report.md", "summary.json", "latency_awiwi-index.png"):
            assert (folder / name).is_file(), f"{suite}/{name}"
        assert (folder / "tradeoff_awiwi-index.png").is_file()
    assert (out / "random" / "convergence_awiwi-index.png").is_file()
    assert (out / "trajectory" / "forces_awiwi-index.png").is_file()


def test_rows_and_numbers(out):
    rows = _rows(out / "random" / "results.csv")
    configs = {(r["solver"], r["formulation"]) for r in rows}
    assert configs == {
        ("torque-closed-form", "7.6"),
        ("ipopt", "7.6"),
        ("ipopt", "7.7"),
        ("ipopt[norm=max]", "7.6"),
        ("gradient", "7.7"),
        ("gradient[printed]", "7.7"),
    }
    for key in configs:  # --quick: 3 requests per configuration
        assert sum((r["solver"], r["formulation"]) == key for r in rows) == 3
    for r in rows:
        if (r["solver"], r["formulation"]) == ("ipopt", "7.6") and r["expected"] == "solved":
            # awiwi-index is unimodal: IPOPT on (7.6) reaches the certified optimum
            assert r["success"] == "true"
            assert abs(float(r["suboptimality"])) < 1e-6
            assert float(r["solve_time_us"]) > 0
        assert len(json.loads(r["f"])) == 8
    ticks = _rows(out / "trajectory" / "results.csv")
    assert {int(r["index"]) for r in ticks if r["solver"] == "ipopt"} == {0, 1, 2}


def test_report_and_summary(out):
    text = (out / "random" / "report.md").read_text()
    for title in (
        "### Summary (awiwi-index)",
        "### Success rate (awiwi-index)",
        "### Solve latency, Python call (awiwi-index)",
        "### Real-time budget (awiwi-index)",
        "### Shifted geometric mean of solve time (awiwi-index)",
        "### Suboptimality against the certified global (7.6) optimum (awiwi-index)",
        "### Multimodality (awiwi-index)",
        "### Recommendation (awiwi-index)",
        "### Algorithm 2 convergence: printed, errata, corrected (awiwi-index)",
    ):
        assert title in text
    assert "- CPU: " in text and "ipopt (via casadi)" in text and "interpreter overhead" in text
    load = r"load average when written \(1, 5, 15 min\): [0-9.]+, [0-9.]+, [0-9.]+\n"
    assert re.search(load, text)
    assert "Trajectory: every tick" in (out / "trajectory" / "report.md").read_text()
    # the sections other modules provide
    assert "### Compiled C latency (awiwi-index)" in text
    assert "### Batched throughput (awiwi-index)" in text
    summary = json.loads((out / "random" / "summary.json").read_text())
    configs = summary["models"]["awiwi-index"]["configs"]
    assert min(c["sgm_norm"] for c in configs) == 1.0
    assert summary["timing"]["shift_us"] == 10.0
    conv = summary["models"]["awiwi-index"]["convergence"]
    assert set(conv["gaps"]) == set(conv["success"]) == {"printed", "errata", "corrected"}
    assert conv["checkpoints"][-1] == conv["iterations"]
    assert all(len(g) == len(conv["checkpoints"]) for g in conv["gaps"]["errata"])
    rec = json.loads((out / "recommendation.json").read_text())["awiwi-index"]
    assert rec["budget"] == "1kHz" and len(rec["ranking"]) == len(configs)


def test_resumed_run_adds_nothing(out, capsys):
    before = (out / "random" / "results.csv").read_text()
    assert main([*ARGS, "--out", str(out), "--suite", "random"]) == 0
    assert (out / "random" / "results.csv").read_text() == before
    assert "ranking on awiwi-index (1kHz budget" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--suite", "nope"], "unknown suite 'nope'"),
        (["--solvers", "no-such-solver"], "no solver configuration left"),
    ],
)
def test_usage_errors(extra, message, tmp_path, capsys):
    assert main(["bench", "--quick", "--out", str(tmp_path), *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
