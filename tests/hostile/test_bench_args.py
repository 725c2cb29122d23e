"""`forcedist bench` arguments that gave a traceback or silently ran the whole default benchmark
(issue 19, D13 and D14): one line, exit 2, nothing run."""

import pytest

from forcedist.bench.config import DEFAULT_CONFIG
from forcedist.cli import main

CONFIG = DEFAULT_CONFIG.read_bytes()
SMALL = ["--quick", "--solvers", "torque-closed-form", "--formulations", "7.6", "--n", "1"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--suite", ""], "--suite names nothing"),
        (["--suite", " , "], "--suite names nothing"),
        (["--suite", "random", "--solvers", ""], "--solvers names nothing"),
        (["--suite", "random", "--seed", "-1"], "--seed must be >= 0"),
    ],
    ids=["empty-suite", "blank-suites", "empty-solvers", "negative-seed"],
)
def test_bad_arguments_are_one_line(tmp_path, capsys, args, message):
    out = tmp_path / "results"
    assert main(["bench", *SMALL, "--no-progress", "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert not out.exists()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (CONFIG + "# caf\u00e9\n".encode("latin-1"), "not UTF-8 text (byte"),
        (CONFIG.replace(b"\nseed = 0\n", b"\nseed = -1\n"), "seed: must be >="),
    ],
    ids=["latin-1", "negative-seed"],
)
def test_bad_configurations_are_one_line(tmp_path, capsys, text, message):
    config = tmp_path / "suites.toml"
    config.write_bytes(text)
    out = tmp_path / "results"
    args = ["bench", *SMALL, "--suite", "random", "--no-progress", "--out", str(out)]
    assert main([*args, "--config", str(config)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert not out.exists()
