"""No text from a file or the command line reaches generated code, a Makefile, a shell or a
path unchecked (issue 10, item 1): hostile model names and ``--model`` arguments against
every template of the C package."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest

from forcedist.codegen.package import FILES, generate
from forcedist.errors import FieldError
from forcedist.validate import echo_arg, slug

HOSTILE = [
    "x\n$(shell touch PWNED)",
    "x */ #include </etc/passwd> /*",
    "x\n#define fd_solve system",
    "/tmp/forcedist-evil",
    "../../outside",
    "`touch PWNED`",
    "$(touch PWNED)",
    'a"b',
    "a b",
    "x\r\nall:\n\ttouch PWNED",
    "",
    "a" * 65,
    "n\u00e4me",
]


@pytest.mark.parametrize("name", HOSTILE, ids=range(len(HOSTILE)))
def test_hostile_model_names_reach_no_template(index, tmp_path, name):
    """A model built in Python with any name: generating its package is refused before any
    file is written."""
    model = dataclasses.replace(index, name=name)
    out = tmp_path / "pkg"
    with pytest.raises(FieldError, match="model name"):
        generate(model, "realtime", out, vectors=2)
    assert not out.exists()


ARGS = [h for h in HOSTILE if h and echo_arg(h) != h][:7]


def test_hostile_model_arguments_are_not_echoed(index, tmp_path):
    """The --model argument is echoed into the header, Makefile, CMakeLists and README only
    when it is plain; else a placeholder. Checked in every generated file."""
    assert len(ARGS) == 7
    for k, arg in enumerate(ARGS):
        out = tmp_path / str(k)
        generate(index, "realtime", out, model_arg=arg, vectors=2)
        files = [out / n.format(prefix="fd") for n in FILES.values()]
        assert len(files) == len(FILES) == 8
        for path in files:
            text = path.read_text()
            assert arg not in text, path.name
            assert "PWNED" not in text and "/etc/passwd" not in text and "system" not in text
        assert "--model <model.toml>" in (out / "fd.h").read_text()


def test_plain_arguments_are_echoed_and_slugs_are_names():
    assert echo_arg("models/my-hand_v2.toml") == "models/my-hand_v2.toml"
    assert echo_arg("../x.toml") == "<model.toml>"
    assert [slug(n) for n in ("/etc/passwd", "../..", "a b*/", "")] == [
        "etc_passwd",
        "model",
        "a_b",
        "model",
    ]


def test_codegen_check_with_a_hostile_path_runs_nothing(tmp_path, index):
    """End to end: a model file whose *path* carries Makefile and C comment breakers; the
    package is built and checked by make, and nothing the path says is run."""
    folder = tmp_path / "m\n$(shell touch PWNED) */"
    folder.mkdir()
    model = folder / "hand.toml"
    model.write_text(
        'name = "two"\njoints = ["a", "b"]\ntendons = ["t1", "t2", "t3"]\n'
        "coupling = [[0.01, 0.0], [-0.01, 0.005], [0.0, -0.005]]\nf_min = 5.0\nf_max = 80.0\n"
        '[springs.default]\nlaw = "quadratic"\nk0 = 1000.0\nc = 4.0e6\n'
    )
    out = tmp_path / "pkg"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "forcedist",
            "codegen",
            "--model",
            str(model),
            "--out",
            str(out),
            "--check",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert not list(Path(tmp_path).rglob("PWNED"))
    assert "--model <model.toml>" in (out / "fd.h").read_text()
