"""D13 and two smaller items of issue 19: bad `atlas` and `models --check` arguments are one
line naming the argument (exit 2); `models --check` writes no file unless --out names one."""

from pathlib import Path

import pytest

from forcedist.cli import main

FINGER = str(Path(__file__).resolve().parents[2] / "examples" / "finger-3t" / "hand.toml")


@pytest.mark.parametrize(
    ("args", "start"),
    [
        (["atlas", "--model", FINGER, "--tau", "1e308,0"], "forcedist atlas: error: tau: "),
        (["atlas", "--model", FINGER, "--q", "nan,0"], "forcedist atlas: error: q: "),
        (["models", "--check", FINGER, "--out", "k.txt"], "forcedist models: error: --out: "),
    ],
    ids=["tau-1e308", "q-nan", "out-txt"],
)
def test_bad_argument_is_one_line(args, start, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([*args, "--out", str(tmp_path / "out")] if args[0] == "atlas" else args) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(start), lines
    assert not list(tmp_path.iterdir())


def test_check_writes_nothing_without_out(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["models", "--check", FINGER]) == 0
    assert "k_t(f) curves" not in capsys.readouterr().out
    assert not list(tmp_path.iterdir())


def test_check_draws_the_curves_where_out_says(tmp_path, capsys):
    png = tmp_path / "curves" / "k.png"
    assert main(["models", "--check", FINGER, "--out", str(png)]) == 0
    assert f"k_t(f) curves: {png}" in capsys.readouterr().out
    assert png.read_bytes().startswith(b"\x89PNG")
