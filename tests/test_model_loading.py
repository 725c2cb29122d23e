"""One model loader (issue 20 item 2): a model is chosen by kind (built-in name, ``.toml``, an
MJCF ``.xml`` given directly with its sidecar TOML or the documented defaults), every kind is
cached until a file it was read from changes, and an unknown kind is one line, exit 2."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from forcedist.cli import main
from forcedist.errors import FieldError, UsageError
from forcedist.models import get_model
from forcedist.models.mjcf_file import DEFAULTS

EXAMPLES = Path(__file__).parent.parent / "examples"
FINGER = EXAMPLES / "mjcf-finger"


def _xml_alone(tmp_path: Path) -> Path:
    xml = tmp_path / "finger.xml"
    shutil.copy(FINGER / "finger.xml", xml)
    return xml


def _one_line_error(capsys) -> str:
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


def test_an_mjcf_file_given_directly_takes_its_sidecar():
    direct, toml = get_model(str(FINGER / "finger.xml")), get_model(str(FINGER / "finger.toml"))
    assert direct.name == toml.name == "mjcf-finger"
    assert direct.springs == toml.springs and direct.mjcf == toml.mjcf
    np.testing.assert_array_equal(direct.P(), toml.P())
    np.testing.assert_array_equal(direct.f_max, toml.f_max)
    assert "finger.toml" in direct.description


def test_an_mjcf_file_alone_gets_the_documented_defaults(tmp_path):
    model = get_model(str(_xml_alone(tmp_path)))
    assert model.name == "finger" and model.m == 5
    np.testing.assert_array_equal(model.f_min, np.full(5, DEFAULTS["f_min"]))
    np.testing.assert_array_equal(model.f_max, np.full(5, DEFAULTS["f_max"]))
    assert "default force limits" in model.description


def test_models_check_and_solve_take_an_mjcf_file(tmp_path, capsys):
    xml = _xml_alone(tmp_path)
    assert main(["models", "--check", str(xml)]) == 0
    assert "finger" in capsys.readouterr().out
    requests = tmp_path / "in.jsonl"
    requests.write_text(json.dumps({"tau": [0.1, 0.0, 0.0], "K_des": np.eye(3).tolist()}) + "\n")
    answers = tmp_path / "out.jsonl"
    assert main(["solve", "-m", str(xml), "--input", str(requests), "-O", str(answers)]) == 0
    answer = json.loads(answers.read_text())
    assert answer["status"] == "solved" and len(answer["f"]) == 5


@pytest.mark.parametrize(
    ("sidecar", "field", "message"),
    [
        ('mjcf = "other.xml"\nf_min = 5.0\nf_max = 100.0\n', "mjcf", "not the sidecar"),
        ("coupling = [[1.0]]\nf_min = 5.0\nf_max = 100.0\n", "coupling", "either 'coupling'"),
        ("[routing.fds]\nmcp = 0.01\n", "routing", "either 'routing'"),
        ("f_min = 5.0\nf_max = 100.0\n", "springs", "missing"),
    ],
)
def test_a_bad_sidecar_is_one_line_naming_its_field(sidecar, field, message, tmp_path, capsys):
    xml = _xml_alone(tmp_path)
    (tmp_path / "finger.toml").write_text(sidecar)
    with pytest.raises(FieldError, match=message) as err:
        get_model(str(xml))
    assert err.value.field == field and "finger.toml" in str(err.value)
    assert main(["models", "--model", str(xml)]) == 2
    assert message in _one_line_error(capsys)


def test_a_toml_naming_mjcf_and_routing_is_refused(tmp_path):
    _xml_alone(tmp_path)
    (tmp_path / "hand.toml").write_text(
        'mjcf = "finger.xml"\nf_min = 5.0\nf_max = 100.0\n[routing.fds]\nmcp = 0.01\n'
        '[springs.default]\nlaw = "quadratic"\nk0 = 1000.0\nc = 4.0e6\n'
    )
    with pytest.raises(FieldError, match="either 'routing' or 'mjcf'"):
        get_model(str(tmp_path / "hand.toml"))


@pytest.mark.parametrize("name", ["hand.cfg", "hand", "awiwi-indx"])
def test_an_unknown_kind_is_one_line_exit_2(name, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    shutil.copy(EXAMPLES / "finger-3t" / "hand.toml", tmp_path / name)  # a valid TOML model
    with pytest.raises(UsageError, match="unknown model"):
        get_model(name)
    assert main(["models", "--model", name]) == 2
    line = _one_line_error(capsys)
    assert name in line and ".toml" in line and ".xml" in line and "awiwi-index" in line


def test_a_model_file_is_cached_until_a_file_it_was_read_from_changes(tmp_path):
    shutil.copytree(EXAMPLES / "sheath-hand", tmp_path / "hand")
    path = str(tmp_path / "hand" / "hand.toml")
    first = get_model(path)
    assert get_model(path) is first
    table = tmp_path / "hand" / "sheath-spring.csv"  # a spring table the TOML names
    rows = table.read_text().splitlines()
    header = [r for r in rows if not r[:1].isdigit()]
    points = [r.split(",") for r in rows if r[:1].isdigit()]
    table.write_text("\n".join(header + [f"{h},{2 * float(f)}" for h, f in points]) + "\n")
    second = get_model(path)
    assert second is not first and get_model(path) is second
    assert second.springs != first.springs


def test_an_mjcf_file_is_cached_until_its_sidecar_changes(tmp_path):
    xml = _xml_alone(tmp_path)
    alone = get_model(str(xml))
    assert get_model(str(xml)) is alone
    (tmp_path / "finger.toml").write_text(
        (FINGER / "finger.toml").read_text().replace("f_min = 5.0", "f_min = 7.0")
    )
    sided = get_model(str(xml))
    assert sided.name == "mjcf-finger" and float(sided.f_min[0]) == 7.0
