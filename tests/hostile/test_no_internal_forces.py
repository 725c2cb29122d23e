"""D5 (issue 19): a hand with m = rank P (no null space) is refused, once and in one line, by
the solvers in the kernel coordinates and by code generation, with the reason `models --check`
gives; solvers in the forces still answer."""

import json

import pytest

from forcedist.cli import main
from forcedist.model import NO_INTERNAL_FORCES

SQUARE = """name = "square"
joints = ["a", "b"]
tendons = ["t1", "t2"]
coupling = [[0.010, 0.006], [-0.010, 0.008]]
f_min = 5.0
f_max = 100.0
[springs.default]
law = "quadratic"
k0 = 1000.0
c = 4.0e6
"""


@pytest.fixture
def square(tmp_path):
    (tmp_path / "hand.toml").write_text(SQUARE)
    (tmp_path / "in.jsonl").write_text('{"tau": [0.1, 0.2], "K_des": [[1, 0], [0, 1]]}\n' * 2)
    return tmp_path


def _refused(capsys, command: str) -> None:
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"forcedist {command}: error: "), lines
    assert NO_INTERNAL_FORCES in lines[0]
    assert not captured.out


@pytest.mark.parametrize("solver", ["realtime", "active-set", "c:realtime", "global"])
def test_kernel_solvers_refuse_a_hand_without_internal_forces(square, capsys, solver):
    args = ["solve", "--model", str(square / "hand.toml"), "--solver", solver]
    assert main([*args, "--input", str(square / "in.jsonl")]) == 2
    _refused(capsys, "solve")


def test_codegen_refuses_and_writes_nothing(square, capsys):
    out = square / "generated"
    assert main(["codegen", "--model", str(square / "hand.toml"), "--out", str(out)]) == 2
    _refused(capsys, "codegen")
    assert not out.exists()


def test_models_check_gives_the_same_reason(square, capsys):
    assert main(["models", "--check", str(square / "hand.toml"), "--out", str(square / "k.png")])
    assert NO_INTERNAL_FORCES in capsys.readouterr().err


def test_a_solver_in_the_forces_still_answers(square, capfd):
    args = ["solve", "--model", str(square / "hand.toml"), "--solver", "ipopt"]
    assert main([*args, "--input", str(square / "in.jsonl")]) == 0
    lines = capfd.readouterr().out.splitlines()
    assert [json.loads(line)["status"] for line in lines] == ["solved", "solved"]
