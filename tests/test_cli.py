"""``forcedist solve``, ``models`` and ``solvers`` end to end, as a user runs them."""

import json
import subprocess
import sys

import numpy as np
import pytest

from forcedist.sampling import random_requests

EYE = [[1.0 if i == j else 0.0 for j in range(4)] for i in range(4)]


def forcedist(*args, stdin=None):
    return subprocess.run(
        [sys.executable, "-m", "forcedist", *args],
        input=stdin,
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.fixture(scope="module")
def request_file(tmp_path_factory, index):
    good = [
        json.dumps({"id": r.id, "tau": r.tau_des.tolist(), "K_des": r.K_des.tolist()})
        for r in random_requests(index, 2, seed=3)
    ]
    bad = [
        f'{{"id": "short", "tau": [1, 2, 3], "K_des": {json.dumps(EYE)}}}',
        f'{{"id": "text", "tau": "1 2 3 4", "K_des": {json.dumps(EYE)}}}',
        f'{{"id": "nan", "tau": [0, 0, NaN, 0], "K_des": {json.dumps(EYE)}}}',
        '{"id": "asym", "tau": [0, 0, 0, 0], "K_des": '
        "[[1, 2, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}",
        '{"id": "rows", "tau": [0, 0, 0, 0], "K_des": [1, 2, 3]}',
        "{this is not json",
        f'{{"id": "huge", "tau": [9, 0, 0, 0], "K_des": {json.dumps(EYE)}}}',
    ]
    path = tmp_path_factory.mktemp("cli") / "requests.jsonl"
    path.write_text("\n".join([good[0], *bad, "", good[1]]) + "\n")
    return path


def test_solve_every_line_and_name_bad_fields(request_file, tmp_path):
    out = tmp_path / "results.jsonl"
    proc = forcedist(
        "solve",
        "--model",
        "awiwi-index",
        "--formulation",
        "7.6",
        "--solver",
        "ipopt",
        "--input",
        str(request_file),
        "--output",
        str(out),
    )
    assert proc.returncode == 0, proc.stderr
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    by_id = {r["id"]: r for r in rows}
    assert len(rows) == 9
    for rid in ("diag-3-0", "full-3-1"):
        r = by_id[rid]
        assert r["status"] == "solved"
        assert r["tau_error"] <= 1e-9 and r["bound_violation"] <= 1e-9
        assert len(r["f"]) == 8 and r["solve_time_us"] > 0
    expected = {
        "short": "tau:",
        "text": "tau:",
        "nan": "tau: must be finite",
        "asym": "K_des: must be symmetric",
        "rows": "K_des:",
        "7": "line: not valid JSON",
    }
    for rid, prefix in expected.items():
        assert by_id[rid]["status"] == "invalid_input"
        assert by_id[rid]["error"].startswith(prefix), by_id[rid]["error"]
        assert by_id[rid]["f"] == [None] * 8
    assert by_id["huge"]["status"] == "infeasible_torque"
    assert max(by_id["huge"]["f"]) <= 120.0 and min(by_id["huge"]["f"]) >= 5.0
    assert [r["line"] for r in rows] == [1, 2, 3, 4, 5, 6, 7, 8, 10]


def test_warm_started_trajectory_on_stdin(index):
    reqs = random_requests(index, 3, seed=8, kinds=("scaled",))
    text = "\n".join(
        json.dumps({"tau": r.tau_des.tolist(), "K_des": r.K_des.tolist()}) for r in reqs
    )
    proc = forcedist(
        "solve",
        "--solver",
        "gradient-jax",
        "-f",
        "7.7",
        "-o",
        "iterations=50",
        "--warm-start",
        "--input",
        "-",
        stdin=text,
    )
    assert proc.returncode == 0, proc.stderr
    rows = [json.loads(line) for line in proc.stdout.splitlines()]
    assert [r["id"] for r in rows] == ["1", "2", "3"]
    assert all(r["iterations"] == 50 and r["tau_error"] < 1e-12 for r in rows)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--solver", "nope"], "unknown solver 'nope'"),
        (["--model", "nope"], "unknown model 'nope'"),
        (["--formulation", "7.9"], "unknown formulation '7.9'"),
        (["--solver", "gradient"], r"does not solve (7.6)"),
        (["-o", "iterations"], "is not KEY=VALUE"),
        (["-o", "bogus=1"], "option 'bogus' is not known"),
        (["--input", "/nonexistent/requests.jsonl"], "cannot read --input"),
    ],
)
def test_usage_errors_exit_2_with_one_line(request_file, args, message):
    base = ["solve", "--input", str(request_file)]
    proc = forcedist(*base, *args)
    assert proc.returncode == 2
    assert message in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_models_and_solvers_listings():
    models = forcedist("models")
    assert models.returncode == 0
    assert "awiwi-index: 4 joints" in models.stdout and "awiwi-thumb" in models.stdout
    solvers = forcedist("solvers")
    assert solvers.returncode == 0
    line = next(s for s in solvers.stdout.splitlines() if s.startswith("ipopt "))
    assert "7.5,7.6,7.7" in line and "installed" in line
    assert forcedist("--help").returncode == 0
    assert "Exit status" in forcedist("solve", "--help").stdout


def test_result_rows_are_strict_json(request_file):
    proc = forcedist("solve", "--input", str(request_file))
    for line in proc.stdout.splitlines():
        json.loads(line, parse_constant=lambda c: pytest.fail(f"non-strict JSON {c}"))
    assert np.isfinite(
        [x for r in map(json.loads, proc.stdout.splitlines()) for x in r["f"] if x is not None]
    ).all()


def test_a_broken_install_is_one_line_not_a_traceback():
    # a stale editable install without the benchmark data package: the bench module's import
    # fails while the parser is built, before any subcommand runs
    hide = (
        "import importlib.util as u, sys; find = u.find_spec; "
        "u.find_spec = lambda n, *a: None if n == 'forcedist.benchmarks' else find(n, *a); "
        "from forcedist.cli import main; sys.exit(main(['solvers']))"
    )
    proc = subprocess.run([sys.executable, "-c", hide], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip() == (
        "forcedist: error: forcedist.benchmarks (benchmarks/suites.toml) is not installed: "
        "reinstall forcedist (in a checkout: pip install -e .)"
    )
