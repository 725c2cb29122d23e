"""One CLI: the version, one spelling of the output option, defaults stated, tables with
headers, nothing but results on solve's stdout."""

import importlib.metadata
import json
import subprocess
import sys
from pathlib import Path

import pytest

from forcedist.cli import build_parser
from forcedist.solvers import REGISTRY

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "requests.jsonl"


def forcedist(*args: str, stdin: str | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "forcedist", *args], input=stdin, capture_output=True, text=True
    )


def test_version_is_the_installed_distribution():
    proc = forcedist("--version")
    assert proc.returncode == 0
    assert proc.stdout.strip() == f"forcedist {importlib.metadata.version('forcedist')}"


@pytest.mark.parametrize("spelling", ["--out", "--output", "-O"])
def test_solve_writes_to_out_and_its_aliases(spelling, tmp_path):
    line = EXAMPLE.read_text().splitlines()[0]
    path = tmp_path / "out.jsonl"
    proc = forcedist(
        "solve", "--solver", "realtime", "--input", "-", spelling, str(path), stdin=line
    )
    assert proc.returncode == 0 and proc.stdout == ""
    assert json.loads(path.read_text())["status"] == "solved"


def test_solve_help_states_the_default_solver():
    sub = build_parser()._subparsers._group_actions[0].choices["solve"]
    default = sub.parse_args(["--input", "x"]).solver
    assert f"default {default}" in sub.format_help()


def test_solvers_table_has_a_header_and_every_solver_with_its_options():
    lines = forcedist("solvers").stdout.splitlines()
    assert lines[0].split() == ["solver", "formulations", "backend", "summary"]
    for name, spec in REGISTRY.items():
        i = next(k for k, line in enumerate(lines) if line.startswith(f"{name} "))
        options = lines[i + 1].split("options: ")[1]
        assert options.startswith(("(none)", *(f"{f}=" for f in spec.options.__dataclass_fields__)))
    rt = lines[next(k for k, x in enumerate(lines) if x.startswith("realtime ")) + 1]
    assert "max_iter=40" in rt and "multistart=True" in rt and "start_iter=4" in rt


def test_library_banners_stay_off_stdout():
    """HiGHS (1.16) prints a banner to stdout from C++ on its first use in a process; solve's
    stdout must still be result lines only."""
    lines = EXAMPLE.read_text().splitlines()[:2]
    proc = forcedist("solve", "--solver", "sqp-highs", "--input", "-", stdin="\n".join(lines))
    assert proc.returncode == 0
    assert [json.loads(x)["id"] for x in proc.stdout.splitlines()] == [
        json.loads(x)["id"] for x in lines
    ]
