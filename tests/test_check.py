"""``forcedist models --check``: a workable model passes with its numbers; a rank-deficient and a
pretension-free model exit 2 with the reason; warnings for a nearly rank-deficient P, a
non-monotone spring law and tight limits."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from forcedist.atlas.check import check_model, pretension
from forcedist.backend import Expr, Ops
from forcedist.cli import main
from forcedist.model import HandModel, LengthCoupling
from forcedist.models import get_model
from forcedist.models.table import model_from_dict
from forcedist.springs import PiecewiseSpring, QuadraticSpring

EXAMPLES = Path(__file__).parents[1] / "examples"

FINGER = """
name = "{name}"
joints = ["mcp", "pip"]
tendons = ["a", "b", "c"]
coupling = {coupling}
f_min = {f_min}
f_max = 100.0
[springs.default]
law = "quadratic"
k0 = 1000.0
c = 4.0e6
"""


def _write(tmp_path: Path, name: str, coupling: str, f_min: float = 5.0) -> Path:
    path = tmp_path / f"{name}.toml"
    path.write_text(FINGER.format(name=name, coupling=coupling, f_min=f_min))
    return path


def test_workable_model_reports_its_numbers(tmp_path, capsys):
    png = tmp_path / "k.png"
    path = str(EXAMPLES / "mjcf-finger" / "finger.toml")
    assert main(["models", "--check", path, "--out", str(png)]) == 0
    out = capsys.readouterr().out
    assert "kernel dimension 2" in out and "torque box mcp" in out and "cannot work" not in out
    assert png.stat().st_size > 10_000
    report = check_model(get_model(path))
    assert report.rank_min == 3 and report.fatal == []
    # the pretension is torque-free and inside the limits by its margin
    model = get_model(path)
    f = np.array(report.pretension)
    np.testing.assert_allclose(model.P().T @ f, 0.0, atol=1e-9)
    assert report.pretension_margin > 10.0
    assert np.all(f >= model.f_min + report.pretension_margin - 1e-9)
    # the torque box: the extreme torque of each joint alone is attained by in-bounds forces
    lo, hi = report.torque_box[0]
    assert lo < 0 < hi
    for lo_k, hi_k in report.stiffness_ranges:
        assert 0 < lo_k < hi_k


def test_pretension_free_model_exits_2_with_the_reason(tmp_path, capsys):
    # every tendon flexes both joints: no zero torque with forces >= 5 N
    path = _write(tmp_path, "flexors", "[[0.01, 0.0], [0.0, 0.01], [0.01, 0.01]]")
    assert main(["models", "--check", str(path), "--out", str(tmp_path / "k.png")]) == 2
    captured = capsys.readouterr()
    assert "no torque-free pretension" in captured.err
    assert "torque-free pretension: none" in captured.out
    # the same coupling works when the tendons may go slack (f_min = 0): margin exactly 0
    f, margin = pretension(
        get_model(str(_write(tmp_path, "slack", "[[0.01, 0.0], [0.0, 0.01], [0.01, 0.01]]", 0.0))),
        np.zeros(2),
    )
    assert f is not None and margin == pytest.approx(0.0, abs=1e-9)


def test_rank_deficient_model_exits_2_with_the_reason(tmp_path, capsys):
    path = _write(tmp_path, "flat", "[[0.01, 0.01], [-0.01, -0.01], [0.02, 0.02]]")
    assert main(["models", "--check", str(path)]) == 2
    assert "rank of P at q_nominal is 1 < 2" in capsys.readouterr().err


def _lengths(ops: Ops, q: Expr) -> Expr:
    # the pip arms -0.01 sin(q_pip) vanish at q_pip = 0; full rank elsewhere
    pip = 0.01 * ops.cos(q[1])
    return ops.stack([0.01 * q[0] + pip, -0.02 * q[0] - pip, 0.01 * q[0]])


def _hand(coupling, q_nominal, springs=None, f_max=100.0) -> HandModel:
    return HandModel(
        name="test",
        joints=("mcp", "pip"),
        tendons=("a", "b", "c"),
        f_min=np.full(3, 5.0),
        f_max=np.full(3, f_max),
        springs=springs or (QuadraticSpring(1000.0, 4e6),) * 3,
        coupling=coupling,
        q_nominal=np.asarray(q_nominal, float),
    )


def test_rank_loss_in_the_sampled_range_is_fatal_and_near_loss_a_warning():
    at_zero = check_model(_hand(LengthCoupling(_lengths), [0.0, 0.0]))
    assert any("rank 1 < 2" in f and "q_nominal" in f for f in at_zero.fatal)
    near = check_model(_hand(LengthCoupling(_lengths), [0.0, 5e-4]))
    assert near.rank_min == 2 and near.fatal == []
    assert any("nearly rank-deficient" in w for w in near.warnings)


def test_warnings_for_a_falling_stiffness_and_a_short_table():
    h = np.linspace(0.0, 0.004, 9)
    falling = PiecewiseSpring.from_table(h, 2000.0 * h - 1.5e5 * h**2)  # f up to 5.6 N
    model = model_from_dict(
        {
            "joints": ["j"],
            "tendons": ["a", "b"],
            "coupling": [[0.01], [-0.01]],
            "f_min": 1.0,
            "f_max": 20.0,
            "springs": {"default": {"law": "quadratic", "k0": 1000.0, "c": 4e6}},
        }
    )
    model = HandModel(**{**model.__dict__, "springs": (falling, model.springs[1])})
    report = check_model(model)
    assert any("law of a falls" in w for w in report.warnings)
    assert any("calibrated on" in w and " a " in f" {w} " for w in report.warnings)
    assert not any("law of b" in w for w in report.warnings)
