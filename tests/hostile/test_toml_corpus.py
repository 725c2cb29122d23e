"""The hostile TOML corpus (``tests/hostile/toml``, first line ``# expect: <field>``): every
file is refused with a :class:`FieldError` naming that field and the file, and through the CLI
with one line and exit status 2 (issue 10, items 1 and 6)."""

import os
from pathlib import Path

import numpy as np
import pytest

from forcedist.cli import main
from forcedist.errors import FieldError
from forcedist.models import load_toml
from forcedist.validate import TEXT_FILE_LIMIT

CORPUS = sorted((Path(__file__).parent / "toml").glob("*.toml"))
GOOD = (Path(__file__).parent / "toml" / "name-empty.toml").read_text().split("\n", 1)[1]
GOOD = GOOD.replace('name = ""', 'name = "good"')


def _expected(path: Path) -> str:
    first = path.read_bytes().split(b"\n", 1)[0].decode()
    assert first.startswith("# expect: ")
    return first.removeprefix("# expect: ")


def test_corpus_size():
    assert len(CORPUS) >= 60


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_hostile_file_is_refused_naming_the_field(path, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # where a $(shell touch PWNED) would write
    with pytest.raises(FieldError) as err:
        load_toml(path)
    assert err.value.field == _expected(path), str(err.value)
    assert str(path) in str(err.value)
    assert main(["solve", "--model", str(path), "--input", os.devnull]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("forcedist solve: error: "), lines
    assert not list(tmp_path.iterdir())


def _table_model(tmp_path: Path, file: str) -> Path:
    path = tmp_path / "hand.toml"
    path.write_text(GOOD + f'\n[springs.pip_flexor]\nlaw = "table"\nfile = "{file}"\n')
    return path


def test_table_files_must_stay_inside_and_be_small(tmp_path):
    outside = tmp_path / "outside.csv"
    outside.write_text("0,0\n0.001,1\n0.002,3\n")
    inner = tmp_path / "model"
    inner.mkdir()
    (inner / "link.csv").symlink_to(outside)
    (inner / "big.csv").write_text("0,0\n" * (TEXT_FILE_LIMIT // 4 + 1))
    (inner / "inf.csv").write_text("0,0\n0.001,inf\n0.002,3\n")
    (inner / "binary.csv").write_bytes(b"\x00\xff" * 100)
    os.mkfifo(inner / "fifo.csv")
    expected = {
        "link.csv": "is outside the model file's folder",
        "big.csv": f"is larger than {TEXT_FILE_LIMIT} bytes",
        "inf.csv": "must be finite",
        "binary.csv": "is not UTF-8 text",
        "fifo.csv": "is not a regular file",  # opened without blocking
    }
    for name, message in expected.items():
        with pytest.raises(FieldError, match=message) as err:
            load_toml(_table_model(inner, name))
        assert err.value.field.startswith("springs.pip_flexor")


def test_byte_order_mark_and_defaults(tmp_path):
    path = tmp_path / "my hand (v2).toml"
    path.write_bytes(b"\xef\xbb\xbf" + GOOD.replace('name = "good"\n', "").encode())
    model = load_toml(path)
    assert model.name == "my_hand__v2"  # the default name, made a valid one
    np.testing.assert_array_equal(model.f_min, [5.0, 5.0, 5.0])
