"""Hostile requests: the JSON Lines reader and the Python API never raise, and every bad
input is ``invalid_input`` with an error naming the field (issue 10, items 2 and 6)."""

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from forcedist import make_solver
from forcedist.batch import solve_batch
from forcedist.errors import FieldError
from forcedist.jsonl import LINE_LIMIT, parse_line, read_lines, result_line
from forcedist.problem import Request, Status
from forcedist.solvers import available, get_solver
from forcedist.validate import MAGNITUDE_LIMIT

EYE = np.eye(4).tolist()
STATUSES = set(Status)

json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers()
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=20),
    lambda children: (
        st.lists(children, max_size=6) | st.dictionaries(st.text(max_size=8), children, max_size=6)
    ),
    max_leaves=40,
)
extreme = st.sampled_from(
    [0.0, -0.0, 1e-320, 5e-324, 1e-300, MAGNITUDE_LIMIT, -MAGNITUDE_LIMIT, 1e12 * (1 - 1e-16)]
) | st.floats(-MAGNITUDE_LIMIT, MAGNITUDE_LIMIT)
# a request's fields: well-formed, extreme or arbitrary JSON
field = st.one_of(
    st.lists(extreme, min_size=4, max_size=4),
    st.lists(st.lists(extreme, min_size=4, max_size=4), min_size=4, max_size=4),
    json_values,
)


def _check_line(text: str | bytes, number: int = 1) -> None:
    raw = text.encode() if isinstance(text, str) else text
    line = parse_line(number, raw)
    if line is None:
        assert not raw.decode("utf-8", "replace").strip()
        return
    assert isinstance(line.id, str) and len(line.id) <= 256
    assert (line.request is None) == bool(line.error)
    if line.error:
        assert (
            line.error.split(":")[0] in {"line", "id", "tau", "K_des", "q"}
            or "unknown field" in line.error
        )


@settings(max_examples=400, deadline=None)
@given(json_values)
def test_reader_takes_any_json_value(value):
    _check_line(json.dumps(value))


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=200))
def test_reader_takes_any_bytes(data):
    _check_line(data)


@settings(max_examples=300, deadline=None)
@given(
    st.fixed_dictionaries(
        {}, optional={"id": json_values, "tau": field, "K_des": field, "q": field}
    )
)
def test_reader_then_validation_never_raise(data):
    line = parse_line(3, json.dumps(data).encode())
    if line is not None and line.request is not None:
        try:
            req = line.request.validated(4)
        except Exception as e:  # only the field error is allowed
            assert type(e).__name__ == "FieldError", e
            assert e.field in ("tau", "K_des", "q")
        else:
            assert np.all(np.abs(req.tau_des) <= MAGNITUDE_LIMIT)
            assert np.allclose(req.K_des, req.K_des.T)


@pytest.fixture(scope="module")
def fast_solvers(index):
    return [make_solver(name, index) for name in ("realtime", "torque-closed-form", "sqp-daqp")]


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(tau=field, K=field, q=st.none() | field)
def test_python_api_never_raises(fast_solvers, tau, K, q):
    """Arbitrary values through BoundSolver.run: a Result with a known status; forces finite
    unless the request produced none (invalid input, failure)."""
    for solver in fast_solvers:
        r = solver.run(Request(tau_des=tau, K_des=K, q=q))
        assert r.status in STATUSES
        if r.status == Status.INVALID_INPUT:
            assert r.error.split(":")[0] in ("tau", "K_des", "q"), r.error
        elif r.status != Status.NUMERICAL_FAILURE:
            assert np.all(np.isfinite(r.f))
        json.loads(result_line("x", 1, r))  # always strict JSON


# -- the cases of the issue, each a line of its own ----------------------------------------

BIG = "9" * 400
CASES = {
    "tau-1e20": (
        json.dumps({"tau": [1e20, 0, 0, 0], "K_des": EYE}),
        "tau: entries must have magnitude <= 1e+12",
    ),
    "tau-1e100": (
        json.dumps({"tau": [1e100, 0, 0, 0], "K_des": EYE}),
        "tau: entries must have magnitude",
    ),
    "K-1e154": (
        json.dumps({"tau": [0, 0, 0, 0], "K_des": (1e154 * np.eye(4)).tolist()}),
        "K_des: entries must",
    ),
    "deep": ('{"tau": ' + "[" * 100_000 + "]" * 100_000 + "}", "line: JSON nested too deeply"),
    "int-400": (
        f'{{"tau": [{BIG}, 0, 0, 0], "K_des": {json.dumps(EYE)}}}',
        "tau: entries must have magnitude",
    ),
    "int-5000": (f'{{"tau": [{"9" * 5000}, 0, 0, 0], "K_des": []}}', "line: not valid JSON"),
    "string-number": (
        json.dumps({"tau": ["1", 0, 0, 0], "K_des": EYE}),
        "tau: must be a list of 4 numbers, got a string",
    ),
    "bool-number": (
        json.dumps({"tau": [True, 0, 0, 0], "K_des": EYE}),
        "tau: must be a list of 4 numbers, got a boolean",
    ),
    "bool-id": (
        json.dumps({"id": True, "tau": [0, 0, 0, 0], "K_des": EYE}),
        "id: must be a string",
    ),
    "nan": ('{"tau": [NaN, 0, 0, 0], "K_des": ' + json.dumps(EYE) + "}", "tau: must be finite"),
    "inf-K": (
        '{"tau": [0, 0, 0, 0], "K_des": '
        "[[Infinity, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}",
        "K_des: must be finite",
    ),
    "ragged-K": (
        json.dumps({"tau": [0, 0, 0, 0], "K_des": [[1, 0, 0, 0], [0, 1]]}),
        "K_des: must be a 4 x 4",
    ),
    "q-object": (
        json.dumps({"tau": [0, 0, 0, 0], "K_des": EYE, "q": {"a": 1}}),
        "q: must be a list of 4 numbers, got an object",
    ),
    "array": ("[1, 2, 3]", "line: must be a JSON object"),
    "null": ("null", "line: must be a JSON object"),
    "unknown": (json.dumps({"tau": [0, 0, 0, 0], "K_des": EYE, "Tau": 1}), "Tau: unknown field"),
    "missing": (json.dumps({"tau": [0, 0, 0, 0]}), "K_des: missing"),
    "truncated": ('{"tau": [0, 0, 0', "line: not valid JSON"),
}


@pytest.mark.parametrize("name", CASES)
def test_issue_cases_fail_only_their_line(name):
    text, message = CASES[name]
    line = parse_line(1, text.encode())
    if line.request is not None:
        with pytest.raises(FieldError) as err:
            line.request.validated(4)
        error = str(err.value)
    else:
        error = line.error
    assert error.startswith(message), error


def test_long_lines_bom_and_bad_utf8_are_single_lines(tmp_path):
    good = json.dumps({"id": "good", "tau": [0.1, 0, 0, 0], "K_des": EYE}).encode()
    data = (
        b"\xef\xbb\xbf" + good + b"\n\xff\xfe\n" + b"[" * (LINE_LIMIT + 10) + b"\n" + good + b"\r\n"
    )
    path = tmp_path / "in.jsonl"
    path.write_bytes(data)
    with path.open("rb") as fh:
        lines = [parse_line(n, raw) for n, raw in read_lines(fh)]
    assert [ln.id for ln in lines] == ["good", "2", "3", "good"]
    assert lines[0].request is not None and lines[3].request is not None
    assert lines[1].error == "line: not UTF-8 (byte 1)"
    assert lines[2].error == f"line: longer than {LINE_LIMIT} bytes"


SOLVERS = [(name, f) for name in available() for f in get_solver(name).formulations]


def _at_the_limit():
    L = MAGNITUDE_LIMIT
    return [
        Request(np.array([L, 0, 0, 0]), np.eye(4)),
        Request(np.array([-L, L, -L, L]), np.eye(4)),
        Request(np.zeros(4), L * np.eye(4)),
        Request(np.array([0.1, 0, 0, 0]), -L * np.ones((4, 4))),
        Request(np.full(4, 1e-300), np.full((4, 4), 5e-324)),
    ]


@pytest.mark.parametrize(
    ("name", "formulation"),
    [
        (s, f)
        for s in (
            "ipopt",
            "gradient",
            "gradient-jax",
            "realtime",
            "c:realtime",
            "sqp-quadprog",
            "sqp-osqp",
            "sqp-highs",
            "sqp-proxsuite",
            "qp-affine",
            "torque-dykstra",
        )
        for f in ("7.5", "7.6", "7.7")
        if (s, f) in SOLVERS
    ],
)
def test_requests_at_the_limits_never_raise(index, name, formulation):
    """Entries of magnitude up to the limit (and subnormal ones) reach the solvers: each gives
    a labelled result; a (7.6) result labelled solved meets the contract."""
    opts = {"iterations": 50} if name.startswith("gradient") else {}
    solver = make_solver(name, index, formulation, opts)
    for req in _at_the_limit():
        r = solver.run(req)
        assert r.status in STATUSES and r.status != Status.INVALID_INPUT, r.error
        if r.status == Status.SOLVED:
            assert r.metrics.feasible()
        if r.status != Status.NUMERICAL_FAILURE:
            assert np.all(np.isfinite(r.f))


def test_solve_batch_fails_only_bad_rows(index):
    good = Request(np.array([0.1, 0, 0, 0]), np.eye(4))
    rows = [
        good,
        Request(["x"] * 4, np.eye(4)),
        Request(np.array([1e20, 0, 0, 0]), np.eye(4)),
        good,
    ]
    for name in ("realtime", "ipopt", "sqp-quadprog"):
        F, statuses = solve_batch(name, index, rows)
        assert statuses[1] == statuses[2] == Status.INVALID_INPUT
        assert statuses[0] == statuses[3] == Status.SOLVED
        assert np.all(np.isnan(F[1:3])) and np.all(np.isfinite(F[[0, 3]]))
        assert not any(math.isnan(x) for x in F[0])


@pytest.mark.parametrize("name", ["realtime", "c:realtime"])
def test_entries_beyond_the_limit_name_the_field(index, name):
    """Once relabelled infeasible_torque with an empty message (the solver's own input check
    refused what the Python side let through); now refused, named, before any solver runs."""
    r = make_solver(name, index).run(Request(np.array([1e13, 0, 0, 0]), np.eye(4)))
    assert r.status == Status.INVALID_INPUT
    assert r.error == "tau: entries must have magnitude <= 1e+12 (got 1e+13)"


def test_stdin_and_file_read_the_same_bytes(tmp_path):
    """Invalid UTF-8 and a byte order mark: the same per-line results from a file and stdin."""
    import subprocess
    import sys

    good = json.dumps({"id": "g", "tau": [0.1, 0, 0, 0], "K_des": EYE}).encode()
    data = b"\xef\xbb\xbf" + good + b"\n" + b'{"id": "\xff"}\n' + good + b"\n"
    path = tmp_path / "in.jsonl"
    path.write_bytes(data)
    outs = []
    for args, stdin in ((["-i", str(path)], None), (["-i", "-"], data)):
        proc = subprocess.run(
            [sys.executable, "-m", "forcedist", "solve", "-s", "realtime", *args],
            input=stdin,
            capture_output=True,
            timeout=120,
        )
        assert proc.returncode == 0, proc.stderr
        outs.append([json.loads(line) for line in proc.stdout.splitlines()])
    for rows in outs:
        assert [r["status"] for r in rows] == ["solved", "invalid_input", "solved"]
        assert rows[1]["error"] == "line: not UTF-8 (byte 9)"
    assert [r["f"] for r in outs[0]] == [r["f"] for r in outs[1]]


def test_paths_from_model_names_stay_inside(index, tmp_path):
    import dataclasses

    from forcedist.bench.reference import cache_path

    for name in ("/tmp/evil", "../../up", "a/b"):
        model = dataclasses.replace(index, name=name)
        path = cache_path(tmp_path, model, "random")
        assert path.parent == tmp_path and "/" not in path.name and ".." not in path.name


def test_driver_loop_ends_for_any_cap(index):
    """The loop tested ``k == max_iter``: a negative cap (``iterations=-5``) never ended. Now
    refused at make time (test_status_options) and, below that, the loop tests ``>=``."""
    solver = make_solver("realtime", index)
    fns = solver.impl.functions
    fns.max_iter = -5
    answer = fns.run(np.array([0.1, 0, 0, 0]), np.eye(4), index.q_nominal, None)
    assert answer.iterations == 0 and answer.code in (2, 0) and np.all(np.isfinite(answer.f))


@pytest.mark.parametrize("solver", ["sqp-quadprog", "sqp-osqp"])
def test_every_issue_case_through_the_cli(tmp_path, solver):
    """The issue's killers on one file: each case fails its own line (with the field), the
    good lines around them are solved, the exit status is 0 (before: the first line, a torque
    of 1e20, ended the run with a traceback and no output)."""
    import subprocess
    import sys

    good = json.dumps({"tau": [0.1, 0, 0, 0], "K_des": EYE})
    lines = [good]
    for text, _ in CASES.values():
        lines += [text, good]
    path = tmp_path / "in.jsonl"
    path.write_text("\n".join(lines) + "\n")
    proc = subprocess.run(
        [sys.executable, "-m", "forcedist", "solve", "-s", solver, "-i", str(path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    rows = [json.loads(line) for line in proc.stdout.splitlines()]
    assert len(rows) == len(lines) == 2 * len(CASES) + 1
    assert [r["status"] for r in rows[0::2]] == ["solved"] * (len(CASES) + 1)
    for r, (_, message) in zip(rows[1::2], CASES.values(), strict=True):
        assert r["status"] == "invalid_input" and r["error"].startswith(message), r["error"]
