"""Faults of the environment: unwritable or full outputs give one line and exit status 2;
Ctrl-C stops a command with exit status 130 and complete output lines only, whatever the
solver (issue 10, item 4)."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from forcedist.cli import main
from forcedist.sampling import random_requests


def forcedist(*args, env=None, timeout=300):
    return subprocess.run(
        [sys.executable, "-m", "forcedist", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, **(env or {})},
    )


@pytest.fixture(scope="module")
def one_request(tmp_path_factory):
    path = tmp_path_factory.mktemp("faults") / "one.jsonl"
    path.write_text(json.dumps({"tau": [0.1, 0, 0, 0], "K_des": np.eye(4).tolist()}) + "\n")
    return str(path)


def _one_line_exit_2(proc, command):
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"forcedist {command}: error: "), proc.stderr
    return lines[0]


@pytest.mark.parametrize(
    ("output", "message"),
    [
        ("/dev/full", "No space left on device"),
        ("/nonexistent/results.jsonl", "No such file or directory"),
        ("/dev/full/results.jsonl", "Not a directory"),
    ],
)
def test_solve_unwritable_output(one_request, output, message):
    line = _one_line_exit_2(
        forcedist("solve", "-s", "realtime", "-i", one_request, "-O", output), "solve"
    )
    assert output in line and message in line


def test_unwritable_outputs_of_the_other_commands(one_request, tmp_path):
    _one_line_exit_2(forcedist("codegen", "--out", "/dev/full/pkg"), "codegen")
    _one_line_exit_2(forcedist("atlas", "--points", "2", "--out", "/dev/full/atlas"), "atlas")
    bench = ("bench", "--quick", "--suite", "random", "--solvers", "realtime", "--n", "2")
    _one_line_exit_2(forcedist(*bench, "--no-progress", "--out", "/dev/full/b"), "bench")
    cache = {"FORCEDIST_CACHE": "/dev/full/cache"}
    _one_line_exit_2(forcedist("solve", "-s", "c:realtime", "-i", one_request, env=cache), "solve")


def test_full_stdout_is_one_line(one_request):
    with open("/dev/full", "w") as full:
        proc = subprocess.run(
            [sys.executable, "-m", "forcedist", "solve", "-s", "realtime", "-i", one_request],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
        )
    assert proc.returncode == 2
    assert (
        proc.stderr.strip()
        == "forcedist solve: error: cannot write stdout: No space left on device"
    )


# A solver whose C library writes to file descriptor 1 during the solve (printf, flushed, and a
# raw write): the contract is that stdout still carries only the JSON lines, whatever a library
# prints, so the test plants the noise rather than relying on one upstream's banner.
_NOISY_SOLVE = """
import ctypes, os, sys
from forcedist.solvers import get_solver
cls = get_solver("realtime").cls
solve = cls.solve
libc = ctypes.CDLL(None)
def noisy(self, *args, **kwargs):
    libc.printf(b"banner from C\\n")
    libc.fflush(None)
    os.write(1, b"raw write to fd 1\\n")
    print("print from Python")
    return solve(self, *args, **kwargs)
cls.solve = noisy
from forcedist.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_stdout_carries_only_json_lines(one_request):
    """Whatever a library prints during a solve goes to stderr: stdout stays JSON, for a
    planted C-level writer and for real solvers that print (HiGHS, OSQP, IPOPT)."""
    proc = subprocess.run(
        [sys.executable, "-c", _NOISY_SOLVE, "solve", "-s", "realtime", "-i", one_request],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    rows = [json.loads(line) for line in proc.stdout.splitlines()]
    assert len(rows) == 1 and rows[0]["status"] == "solved"
    for noise in ("banner from C", "raw write to fd 1", "print from Python"):
        assert noise in proc.stderr
    for solver in ("sqp-highs", "sqp-osqp", "ipopt"):
        proc = forcedist("solve", "-s", solver, "-i", one_request)
        assert proc.returncode == 0, proc.stderr
        rows = [json.loads(line) for line in proc.stdout.splitlines()]
        assert len(rows) == 1 and rows[0]["status"] == "solved"


@pytest.fixture(scope="module")
def many_requests(tmp_path_factory, index):
    path = tmp_path_factory.mktemp("sigint") / "many.jsonl"
    reqs = random_requests(index, 50, seed=4)
    path.write_text(
        "".join(
            json.dumps({"id": k, "tau": r.tau_des.tolist(), "K_des": r.K_des.tolist()}) + "\n"
            for k in range(40)
            for r in reqs
        )
    )
    return str(path)


def _interrupt_after(args, first_lines: int, out_path=None):
    """Start forcedist, wait for ``first_lines`` result lines, send SIGINT: (exit status,
    seconds from the signal to the exit, stdout lines, stderr)."""
    # unbuffered: a buffered readline reads ahead, and communicate() reads the pipe past that
    # buffer, so the bytes read ahead were lost (a fast solver's lines came out cut)
    proc = subprocess.Popen(
        [sys.executable, "-m", "forcedist", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        bufsize=0,
    )
    lines = [proc.stdout.readline() for _ in range(first_lines)]
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    rest, err = proc.communicate(timeout=60)
    return proc.returncode, time.monotonic() - t0, b"".join(lines) + rest, err.decode()


@pytest.mark.parametrize(
    "solver",
    [("ipopt", "7.6"), ("gradient", "7.7"), ("sqp-daqp", "7.6"), ("c:realtime", "7.6")],
    ids=lambda s: s[0],
)
def test_sigint_stops_solve_with_complete_lines(many_requests, solver):
    rc, _, out, err = _interrupt_after(
        ["solve", "-s", solver[0], "-f", solver[1], "-i", many_requests], 3
    )
    assert rc == 130, err
    assert err.strip().splitlines()[-1].endswith(": interrupted"), err
    assert out.endswith(b"\n")
    rows = [json.loads(line) for line in out.decode().splitlines()]
    assert 3 <= len(rows) < 2000  # stopped, not run to the end
    assert all(r["status"] != "numerical_failure" for r in rows)  # nothing blamed on Ctrl-C


def _popen(args):
    return subprocess.Popen(
        [sys.executable, "-m", "forcedist", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )


def test_sigint_stops_bench_with_complete_rows(tmp_path):
    out = tmp_path / "bench"
    csv = out / "random" / "results.csv"
    proc = _popen(
        [
            "bench",
            "--suite",
            "random",
            "--solvers",
            "ipopt",
            "--n",
            "400",
            "--no-progress",
            "--out",
            str(out),
            "--fresh",
        ]
    )
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None:
        if csv.is_file() and len(csv.read_text().splitlines()) >= 3:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    lines = csv.read_text().splitlines()
    assert 3 <= len(lines) < 401
    assert all(line.endswith(']"') for line in lines[1:])  # every row complete
    assert "numerical_failure" not in csv.read_text()


@pytest.mark.parametrize(
    ("args", "started"),
    [
        (["atlas", "--points", "81", "--out", "OUT"], None),
        # codegen writes its files, then builds them for ~3 s: interrupt the build
        (["codegen", "--out", "OUT", "--check"], "Makefile"),
    ],
    ids=["atlas", "codegen"],
)
def test_sigint_stops_atlas_and_codegen(tmp_path, args, started):
    out = tmp_path / "out"
    proc = _popen([str(out) if a == "OUT" else a for a in args])
    if started is None:
        time.sleep(5)  # inside the work (the imports take ~2 s, the 81 x 81 atlas ~70 s here)
    else:
        deadline = time.monotonic() + 120
        while not (out / started).is_file() and proc.poll() is None:
            assert time.monotonic() < deadline
            time.sleep(0.01)
        time.sleep(0.2)
    assert proc.poll() is None, "the command ended before the interrupt"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err


def test_an_error_a_library_makes_of_the_interrupt_is_the_interrupt(monkeypatch, capsys):
    """A Ctrl-C that arrives inside a CasADi call comes back as CasADi's own error (a TypeError
    from its DM-to-numpy conversion, seen once in CI during the atlas): with the interrupt
    recorded, exit 130 and one line, no traceback; the same error without an interrupt is not
    swallowed."""
    import argparse

    from forcedist import cli, interrupt

    def run(args):
        if args.interrupted:
            interrupt._requested.set()  # what the SIGINT handler records
        raise TypeError("Implicit conversion of symbolic CasADi type to numeric matrix")

    def parser(interrupted: bool):
        ns = argparse.Namespace(command="atlas", run=run, interrupted=interrupted)
        return type("P", (), {"parse_args": lambda self, argv: ns})()

    try:
        monkeypatch.setattr(cli, "build_parser", lambda: parser(True))
        assert main([]) == 130
        assert capsys.readouterr().err == "forcedist atlas: interrupted\n"
    finally:
        interrupt._requested.clear()
    monkeypatch.setattr(cli, "build_parser", lambda: parser(False))
    with pytest.raises(TypeError):
        main([])


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["-s", "ipopt", "-o", "weight=[[1,2]]"], "option 'weight': must be 4 x 4"),
        (["-s", "ipopt", "-o", 'weight=[["a"]]'], "option 'weight': must be a 1 x 1 matrix"),
        (["-s", "ipopt", "-o", "weight=[[NaN]]"], "option 'weight': must be finite"),
        (["-s", "ipopt", "-o", "linear_solver=ma27"], "option 'linear_solver': IPOPT cannot"),
        (["-s", "c:gradient", "-f", "7.7", "-o", "iterations=-5"], "invalid option: iterations"),
        (["-s", "ipopt", "-f", "7.5", "-o", "beta2=-1000"], "option 'beta2': must be >= 0"),
    ],
)
def test_bad_options_one_line_exit_2(one_request, args, message, capsys):
    assert main(["solve", *args, "-i", one_request]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"forcedist solve: error: {message}"), lines
