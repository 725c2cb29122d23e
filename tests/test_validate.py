"""The input boundary (:mod:`forcedist.validate`) rule by rule: what passes, and the exact
one-line message of what does not (the field, the rule, the offending value). The limits are
pinned by value: they are promises (the README's 1e12, the generated C's input check)."""

from __future__ import annotations

import os

import numpy as np
import pytest

from forcedist.errors import FieldError
from forcedist.validate import (
    MAGNITUDE_LIMIT,
    TEXT_FILE_LIMIT,
    check_name,
    echo_arg,
    inside,
    is_real,
    read_text,
    real,
    real_array,
    slug,
)

NAME_RULE = "must be 1-64 letters, digits, '_', '.' or '-', starting with a letter or digit"


def message(call, *args, **kw) -> str:
    """The one-line error of ``call``; given a source, the same line prefixed by it."""
    with pytest.raises(FieldError) as err:
        call(*args, **kw)
    with pytest.raises(FieldError) as sourced:
        call(*args, **kw, source="in.json")
    assert str(sourced.value) == f"in.json: {err.value}"
    return str(err.value)


def test_the_limits_are_the_documented_values():
    assert MAGNITUDE_LIMIT == 1.0e12
    assert TEXT_FILE_LIMIT == 1 << 20


@pytest.mark.parametrize("name", ["a", "Z9", "awiwi-index", "v1.2_b", "a" * 64, "0.x-_"])
def test_valid_names_pass_unchanged(name):
    assert check_name(name) == name


@pytest.mark.parametrize(
    "name", ["", "a" * 65, "_a", ".a", "-a", "a b", "a/b", "a..b", "a\n", "a*", 5, None]
)
def test_invalid_names_are_refused(name):
    assert message(check_name, name) == f"name: {NAME_RULE}"
    assert message(check_name, name, "model") == f"model: {NAME_RULE}"


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("my hand (v2).toml", "my_hand__v2_.toml"),
        ("_.-hand-._", "hand"),
        ("a..b", "a_b"),
        ("x" * 70, "x" * 64),
        ("...", "model"),
        ("", "model"),
        ("ok-name_1.2", "ok-name_1.2"),
        ("My Hand", "My_Hand"),
        ("X-ray_X", "X-ray_X"),
    ],
)
def test_slug(text, expected):
    assert slug(text) == expected
    assert check_name(slug(text)) == slug(text)


@pytest.mark.parametrize(
    ("text", "echoed"),
    [
        ("examples/finger-3t/hand.toml", True),
        ("a+b", True),
        ("x" * 200, True),
        ("x" * 201, False),
        ("", False),
        ("a b", False),
        ("../hand.toml", False),
        ("$(rm)", False),
        ("a\nb", False),
    ],
)
def test_echo_arg(text, echoed):
    assert echo_arg(text) == (text if echoed else "<model.toml>")
    assert echo_arg(text, "<m>") == (text if echoed else "<m>")


def test_inside_resolves_files_in_the_folder(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "t.csv").write_text("1")
    assert inside(tmp_path, "sub/t.csv", "table") == (tmp_path / "sub" / "t.csv").resolve()
    assert inside(tmp_path, "sub/../sub/t.csv", "table") == (tmp_path / "sub" / "t.csv").resolve()


@pytest.mark.parametrize("name", ["", "/etc/passwd", "a\0b", 3, None])
def test_inside_refuses_what_is_not_a_relative_path(tmp_path, name):
    rule = "table: must be a relative path inside the model file's folder"
    assert message(inside, tmp_path, name, "table") == rule


def test_inside_refuses_a_way_out(tmp_path):
    (tmp_path / "in").mkdir()
    os.symlink(tmp_path, tmp_path / "in" / "up")
    for name in ("../x.csv", "up/x.csv"):
        assert message(inside, tmp_path / "in", name, "table") == (
            f"table: {name} is outside the model file's folder"
        )


def test_read_text_of_a_regular_file(tmp_path):
    path = tmp_path / "a.toml"
    path.write_bytes(b"\xef\xbb\xbfname = 'x'\n")
    assert read_text(path, "model") == "name = 'x'\n"
    path.write_bytes(b"x" * 10)
    assert read_text(path, "model", limit=10) == "x" * 10
    path.write_bytes(b"")
    assert read_text(path, "model") == ""


def test_read_text_limit_and_encoding(tmp_path):
    path = tmp_path / "a.toml"
    for size in (11, 10_000):
        path.write_bytes(b"x" * size)
        assert message(read_text, path, "model", limit=10) == (
            f"model: {path} is larger than 10 bytes"
        )
    path.write_bytes(b"x" * (TEXT_FILE_LIMIT + 1))
    assert message(read_text, path, "model") == (
        f"model: {path} is larger than {TEXT_FILE_LIMIT} bytes"
    )
    path.write_bytes(b"ab\xffcd")
    assert message(read_text, path, "model") == f"model: {path} is not UTF-8 text (byte 3)"


def test_read_text_reads_at_most_one_byte_beyond_the_limit(tmp_path, monkeypatch):
    """Reads may return fewer bytes than asked (POSIX allows it; here at most 3 a call): the
    text is still whole, a file one byte over the limit is still refused, and no more than
    limit + 1 bytes are read from a file of any size. A limit of 0 admits empty files only."""
    read, total = os.read, []

    def short_read(fd, n):
        chunk = read(fd, min(n, 3))
        total.append(len(chunk))
        return chunk

    monkeypatch.setattr(os, "read", short_read)
    path = tmp_path / "a.toml"
    path.write_bytes(b"0123456789")
    assert read_text(path, "model", limit=10) == "0123456789"
    for size in (11, 12, 1000):
        total.clear()
        path.write_bytes(b"x" * size)
        assert message(read_text, path, "model", limit=10) == (
            f"model: {path} is larger than 10 bytes"
        )
        assert sum(total) <= 2 * 11  # the message helper reads twice
    monkeypatch.setattr(os, "read", read)
    assert message(read_text, path, "model", limit=0) == f"model: {path} is larger than 0 bytes"
    path.write_bytes(b"")
    assert read_text(path, "model", limit=0) == ""


def test_read_text_refuses_what_is_not_a_regular_file(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for path in (tmp_path, fifo, "/dev/zero"):
        assert message(read_text, path, "model") == f"model: {path} is not a regular file"
    missing = tmp_path / "missing.toml"
    assert message(read_text, missing, "model") == (
        f"model: cannot read {missing} (No such file or directory)"
    )


@pytest.mark.parametrize(
    ("value", "real_"),
    [
        (1, True),
        (-2.5, True),
        (np.int32(3), True),
        (np.float32(0.5), True),
        (True, False),
        (np.bool_(False), False),
        ("1", False),
        (None, False),
        (1j, False),
    ],
)
def test_is_real(value, real_):
    assert is_real(value) is real_


def test_real_accepts_up_to_the_limit():
    """The documented 1e12 (and -1e12) passes; the next float beyond it does not."""
    assert real(1e12, "x") == 1e12 and real(-1e12, "x") == -1e12
    assert real(10**12, "x") == 1e12
    above = float(np.nextafter(1e12, np.inf))
    assert message(real, above, "x") == f"x: must have magnitude <= 1e+12 (got {above:g})"
    assert message(real, -above, "x") == (f"x: must have magnitude <= 1e+12 (got {-above:g})")
    assert real(5.0, "x", limit=5.0) == 5.0
    assert message(real, 6.0, "x", limit=5.0) == "x: must have magnitude <= 5 (got 6)"


def test_real_refusals_name_the_rule():
    assert message(real, "1", "x") == "x: must be a number, got a string"
    assert message(real, True, "x") == "x: must be a number, got a boolean"
    assert message(real, None, "x") == "x: must be a number, got null"
    assert message(real, {}, "x") == "x: must be a number, got an object"
    assert message(real, [1], "x") == "x: must be a number, got a list"
    assert message(real, (1,), "x") == "x: must be a number, got a list"
    assert message(real, 1j, "x") == "x: must be a number, got complex"
    assert message(real, 10**400, "x") == "x: must have magnitude <= 1e+12 (got a huge integer)"
    assert message(real, float("nan"), "x") == "x: must be finite (got nan)"
    assert message(real, -np.inf, "x") == "x: must be finite (got -inf)"


def test_real_positive_and_minimum():
    assert real(1e-300, "x", positive=True) == 1e-300
    assert message(real, 0.0, "x", positive=True) == "x: must be > 0 (got 0)"
    assert message(real, -1.0, "x", positive=True) == "x: must be > 0 (got -1)"
    assert real(2.0, "x", minimum=2.0) == 2.0
    assert real(-1.0, "x", minimum=-1.0) == -1.0
    assert message(real, 1.5, "x", minimum=2.0) == "x: must be >= 2 (got 1.5)"
    assert real(0.0, "x", minimum=0.0) == 0.0
    assert message(real, -0.5, "x", minimum=0.0) == "x: must be >= 0 (got -0.5)"


def test_real_array_accepts_lists_tuples_and_numeric_arrays():
    for value in ([1, 2.5, -3], (1, 2.5, -3), np.array([1.0, 2.5, -3.0])):
        out = real_array(value, (3,), "tau")
        assert out.dtype == float and out.tolist() == [1.0, 2.5, -3.0]
    assert real_array(np.array([1, 2], np.int8), (2,), "tau").dtype == float
    assert real_array(np.array([1, 2], np.uint16), (2,), "tau").tolist() == [1.0, 2.0]
    K = real_array([[1, 0], [0, 1e12]], (2, 2), "K_des")
    assert K.tolist() == [[1.0, 0.0], [0.0, 1e12]]
    assert real_array(4, (), "x").tolist() == 4.0


def test_real_array_refusals_name_the_field_and_the_shape():
    three = "must be a list of 3 numbers"
    matrix = "must be a 2 x 2 matrix of numbers (a list of rows)"
    assert message(real_array, [1, 2], (3,), "tau") == f"tau: {three}, got 2 entries"
    assert message(real_array, "abc", (3,), "tau") == f"tau: {three}, got a string"
    assert message(real_array, [1, True, 2], (3,), "tau") == f"tau: {three}, got a boolean in it"
    assert message(real_array, [1, None, 2], (3,), "tau") == f"tau: {three}, got null in it"
    assert message(real_array, [[1, 2], [3]], (2, 2), "K") == f"K: {matrix}, got 1 entries"
    assert message(real_array, [1, 2], (2, 2), "K") == f"K: {matrix}, got int"
    assert message(real_array, [[1, 2]], (2, 3), "K") == (
        "K: must be a 2 x 3 matrix of numbers (a list of rows), got 1 entries"
    )
    assert message(real_array, {}, (), "x") == "x: must be a number, got an object in it"
    assert message(real_array, [1, "a"], (2,), "q", what="two angles") == (
        "q: must be two angles, got a string in it"
    )


def test_real_array_refuses_numpy_arrays_of_other_kinds_and_shapes():
    three = "tau: must be a list of 3 numbers"
    for bad in (np.array(["1", "2", "3"]), np.array([True, False, True]), np.zeros(3, complex)):
        assert message(real_array, bad, (3,), "tau") == three
    assert message(real_array, np.zeros(2), (3,), "tau") == f"{three}, got shape [2]"
    assert message(real_array, np.zeros((3, 1)), (3,), "tau") == three
    assert message(real_array, np.zeros((3, 2)), (2, 2), "K") == (
        "K: must be a 2 x 2 matrix of numbers (a list of rows), got shape [3, 2]"
    )


def test_real_array_values():
    assert message(real_array, [1, float("nan"), 2], (3,), "tau") == (
        "tau: must be finite (no NaN or Inf)"
    )
    assert message(real_array, np.array([np.inf, 0.0]), (2,), "tau") == (
        "tau: must be finite (no NaN or Inf)"
    )
    assert real_array([1e12, -1e12], (2,), "tau").tolist() == [1e12, -1e12]
    above = float(np.nextafter(1e12, np.inf))
    assert message(real_array, [0.0, above], (2,), "tau") == (
        f"tau: entries must have magnitude <= 1e+12 (got {above:g})"
    )
    assert message(real_array, [3.0, -7.0], (2,), "tau", limit=5.0) == (
        "tau: entries must have magnitude <= 5 (got -7)"
    )
    assert message(real_array, [1, 10**400], (2,), "tau") == (
        "tau: entries must have magnitude <= 1e+12 (got an integer of 401 digits)"
    )
    assert message(real_array, [1, -(10**400)], (2,), "tau") == (
        "tau: entries must have magnitude <= 1e+12 (got an integer of 401 digits)"
    )
