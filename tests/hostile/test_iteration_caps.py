"""Iteration counts of the exported solvers are capped where the solver is made (issue 19,
D10): ``max_iter=1e12`` overflowed the C driver's int (every request iteration_limit after 0
iterations; `codegen --check` matched 3 of 28 vectors) and a gradient package of 1e12
iterations ran its test vectors for ever."""

import json
import subprocess
import sys

import pytest

from forcedist.errors import UsageError
from forcedist.exported import realtime
from forcedist.exported.gradient import GradientOptions
from forcedist.exported.options import MAX_ITERATIONS, RealtimeOptions
from forcedist.solve import make_solver


def test_the_cap_is_the_documented_one():
    assert MAX_ITERATIONS == 100_000
    RealtimeOptions(max_iter=MAX_ITERATIONS, start_iter=MAX_ITERATIONS)
    GradientOptions(iterations=MAX_ITERATIONS)
    with pytest.raises(ValueError, match="fallback_iter must be from 1 to 100000, got 100001"):
        RealtimeOptions(fallback_iter=MAX_ITERATIONS + 1)


@pytest.mark.parametrize(
    ("solver", "formulation", "options", "message"),
    [
        ("c:realtime", "7.6", {"max_iter": "1000000000000"}, "max_iter must be from 1 to 100000"),
        ("realtime", "7.6", {"max_iter": "1e12"}, "max_iter must be from 1 to 100000"),
        ("c:active-set", "7.6", {"start_iter": "3e9"}, "start_iter must be from 1 to 100000"),
        ("active-set", "7.6", {"fallback_iter": "2147483648"}, "fallback_iter must be from 1"),
        ("c:gradient", "7.7", {"iterations": "1e12"}, "iterations must be from 1 to 100000"),
        ("gradient", "7.7", {"iterations": "100001"}, "iterations must be from 1 to 100000"),
    ],
)
def test_counts_beyond_the_cap_are_refused_when_the_solver_is_made(
    index, solver, formulation, options, message
):
    with pytest.raises(UsageError) as err:
        make_solver(solver, index, formulation, options)
    assert str(err.value).startswith(f"invalid option: {message}"), str(err.value)


def test_the_total_budget_is_checked_against_the_c_int(index, monkeypatch):
    """max_iter + 2r start_iter is the C driver's counter: beyond its int it is refused, naming
    start_iter (here with the int's limit lowered, as a hand of more than 20000 kernel
    dimensions would need for the real one)."""
    monkeypatch.setattr(realtime, "C_INT_MAX", 100)
    make_solver("realtime", index, "7.6", {"start_iter": "7"})  # 40 + 8 * 7 = 96
    budget = r"option 'start_iter': the total budget max_iter \+ 8 start_iter = 104 iterations"
    with pytest.raises(UsageError, match=budget):
        make_solver("realtime", index, "7.6", {"start_iter": "8"})


def test_cli_refuses_an_overflowing_count_in_one_line(tmp_path):
    requests = tmp_path / "requests.jsonl"
    requests.write_text(json.dumps({"tau": [0.1, 0, 0, 0], "K_des": 0.0}) + "\n")
    args = ["solve", "-s", "realtime", "-i", str(requests), "-o", "max_iter=1000000000000"]
    done = subprocess.run(
        [sys.executable, "-m", "forcedist", *args],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.count("\n") == 1 and "max_iter must be from 1 to 100000" in done.stderr
