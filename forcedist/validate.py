"""The one boundary for untrusted input: names, paths and numbers from files, requests and the
command line are checked here, once, before anything else sees them.

- Names (a model's ``name``) become file names (atlas folders, caches) and are written into
  generated C, Makefiles and READMEs: they must match :data:`NAME_PATTERN` (letters, digits,
  ``_ . -``; no spaces, quotes, ``$``, ``*/``, slashes or newlines), so no name can leave a comment,
  a string, a path component or a Makefile line.
- Text echoed into generated files (the ``--model`` argument in a "regenerate with" line) is
  written only when it matches :data:`ARG_PATTERN`, else replaced by a placeholder.
- Files named by a model file (spring tables) must be regular files inside the model file's
  folder; model and table files are read only when they are regular files of at most
  :data:`TEXT_FILE_LIMIT` bytes of UTF-8 (so ``/dev/zero`` or ``/dev/stdin`` cannot be read).
- Numbers are real (a JSON/TOML integer or float, a numpy number; never a string or a boolean),
  finite and of magnitude at most :data:`MAGNITUDE_LIMIT`, so that products of a few of them stay
  far from overflow in every solver and in the generated C (whose own input check uses the same
  limit).
"""

from __future__ import annotations

import hashlib
import numbers
import os
import re
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path
from typing import Any

import numpy as np

from forcedist.errors import FieldError

#: a model name: also a file-name slug, safe inside C comments, Makefiles and Markdown
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")
#: a command-line argument that may be echoed into a generated file
ARG_PATTERN = re.compile(r"[A-Za-z0-9_./+-]{1,200}")
#: the largest magnitude of any number in a request, a model file or an option
MAGNITUDE_LIMIT = 1.0e12
#: the largest model file or spring-table file read (bytes)
TEXT_FILE_LIMIT = 1 << 20
#: the most joints or tendons a model may name (a TOML list, an MJCF file)
NAME_LIST_LIMIT = 256


def is_name(value: Any) -> bool:
    """Whether ``value`` is a valid name (see :data:`NAME_PATTERN`; no ``..``)."""
    return isinstance(value, str) and bool(NAME_PATTERN.fullmatch(value)) and ".." not in value


def check_name(value: Any, field: str = "name", source: str = "") -> str:
    """``value`` if it is a valid name (see :data:`NAME_PATTERN`), else a :class:`FieldError`."""
    if not is_name(value):
        raise FieldError(
            field,
            "must be 1-64 letters, digits, '_', '.' or '-', starting with a letter or digit",
            source,
        )
    return value


def slug(text: str) -> str:
    """A valid name made from arbitrary text (a file stem): other characters become ``_``."""
    out = re.sub(r"[^A-Za-z0-9_.-]", "_", text).strip("._-")[:64].replace("..", "_")
    return out if out else "model"


def echo_arg(text: str, placeholder: str = "<model.toml>") -> str:
    """``text`` when it can be written into a generated file verbatim, else ``placeholder``."""
    return text if ARG_PATTERN.fullmatch(text) and ".." not in text else placeholder


def inside(base: Path, name: Any, field: str, source: str = "") -> Path:
    """The file ``name`` (a relative path, as written in a model file) inside folder ``base``,
    symbolic links resolved; anything else is a :class:`FieldError`."""
    if not isinstance(name, str) or not name or "\0" in name or Path(name).is_absolute():
        raise FieldError(field, "must be a relative path inside the model file's folder", source)
    root = base.resolve()
    path = (root / name).resolve()
    if not path.is_relative_to(root):
        raise FieldError(field, f"{name} is outside the model file's folder", source)
    return path


def read_text(path: Path, field: str, source: str = "", limit: int = TEXT_FILE_LIMIT) -> str:
    """The UTF-8 text (a byte order mark skipped) of a regular file of at most ``limit``
    bytes; devices, FIFOs and folders are refused without blocking."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as e:
        raise FieldError(field, f"cannot read {path} ({e.strerror})", source) from e
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise FieldError(field, f"{path} is not a regular file", source)
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, limit + 1 - size)
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        data = b"".join(chunks)
    finally:
        os.close(fd)
    if len(data) > limit:
        raise FieldError(field, f"{path} is larger than {limit} bytes", source)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise FieldError(field, f"{path} is not UTF-8 text (byte {e.start + 1})", source) from e
    reads = _reads.get()
    if reads is not None:
        reads.append((path, text_digest(text)))
    return text


#: the files :func:`read_text` read inside :func:`recording_reads` (None outside it)
_reads: ContextVar[list[tuple[Path, str]] | None] = ContextVar("forcedist_reads", default=None)


def text_digest(text: str) -> str:
    """The SHA-256 of a file's text: what a cached model remembers of each file it was read
    from."""
    return hashlib.sha256(text.encode()).hexdigest()


#: the digest of a file that is not there (a sidecar looked for and not found)
ABSENT = "absent"


def file_digest(path: Path) -> str:
    """The :func:`text_digest` of the file ``path`` read as :func:`read_text` reads it, or
    :data:`ABSENT`."""
    return text_digest(read_text(path, "file")) if os.path.lexists(path) else ABSENT


def record_absent(path: Path) -> None:
    """Inside :func:`recording_reads`: ``path`` was looked for and is not there, so that a
    file appearing there later changes what was read."""
    reads = _reads.get()
    if reads is not None:
        reads.append((path, ABSENT))


@contextmanager
def recording_reads() -> Iterator[list[tuple[Path, str]]]:
    """Every file :func:`read_text` reads inside the block, with its :func:`text_digest`: the
    files a model was built from (its TOML, tables, MJCF and includes), so a cache can tell
    when one has changed."""
    reads: list[tuple[Path, str]] = []
    token = _reads.set(reads)
    try:
        yield reads
    finally:
        _reads.reset(token)


def is_real(value: Any) -> bool:
    """A real number that is not a boolean (int, float, numpy integer or floating)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def real(
    value: Any,
    field: str,
    source: str = "",
    limit: float = MAGNITUDE_LIMIT,
    minimum: float | None = None,
    positive: bool = False,
) -> float:
    """One number: real, finite, |x| <= ``limit`` (and >= ``minimum``, or > 0 when
    ``positive``), else a :class:`FieldError` naming the field and the rule."""
    if not is_real(value):
        raise FieldError(field, f"must be a number, got {_kind(value)}", source)
    try:
        x = float(value)
    except OverflowError as e:
        raise FieldError(
            field, f"must have magnitude <= {limit:g} (got a huge integer)", source
        ) from e
    if not np.isfinite(x):
        raise FieldError(field, f"must be finite (got {x})", source)
    if abs(x) > limit:
        raise FieldError(field, f"must have magnitude <= {limit:g} (got {x:g})", source)
    if positive and not x > 0:
        raise FieldError(field, f"must be > 0 (got {x:g})", source)
    if minimum is not None and x < minimum:
        raise FieldError(field, f"must be >= {minimum:g} (got {x:g})", source)
    return x


def real_array(
    value: Any,
    shape: tuple[int, ...],
    field: str,
    source: str = "",
    limit: float = MAGNITUDE_LIMIT,
    what: str = "",
) -> np.ndarray:
    """An array of ``shape`` (nested lists or a numeric numpy array) of real, finite numbers
    of magnitude <= ``limit``; a :class:`FieldError` names the field and the problem."""
    describe = what or _describe(shape)
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "iuf":
            raise FieldError(field, f"must be {describe}", source)
        # every entry is checked, a masked array's hidden ones too
        arr = np.array(np.ma.getdata(value), dtype=float)
    else:
        arr = np.asarray(_flatten(value, shape, field, source, describe), float)
    if arr.shape != shape:
        if arr.ndim != len(shape):
            raise FieldError(field, f"must be {describe}", source)
        raise FieldError(field, f"must be {describe}, got shape {list(arr.shape)}", source)
    if not np.all(np.isfinite(arr)):
        raise FieldError(field, "must be finite (no NaN or Inf)", source)
    big = np.abs(arr) > limit
    if np.any(big):
        raise FieldError(
            field, f"entries must have magnitude <= {limit:g} (got {arr[big].flat[0]:g})", source
        )
    return arr


def _flatten(value: Any, shape: tuple[int, ...], field: str, source: str, describe: str) -> Any:
    """Nested lists of real numbers with the nesting of ``shape``, as floats (an integer too
    large for a float becomes Inf, refused by the caller)."""
    if not shape:
        if not is_real(value):
            raise FieldError(field, f"must be {describe}, got {_kind(value)} in it", source)
        try:
            return float(value)
        except OverflowError as e:
            raise FieldError(
                field,
                f"entries must have magnitude <= {MAGNITUDE_LIMIT:g} (got an integer "
                f"of {len(str(abs(value)))} digits)",
                source,
            ) from e
    if not isinstance(value, list | tuple):
        raise FieldError(field, f"must be {describe}, got {_kind(value)}", source)
    if len(value) != shape[0]:
        raise FieldError(field, f"must be {describe}, got {len(value)} entries", source)
    return [_flatten(v, shape[1:], field, source, describe) for v in value]


def _describe(shape: tuple[int, ...]) -> str:
    if len(shape) == 1:
        return f"a list of {shape[0]} numbers"
    if len(shape) == 2:
        return f"a {shape[0]} x {shape[1]} matrix of numbers (a list of rows)"
    return "a number"


def _kind(value: Any) -> str:
    if isinstance(value, bool | np.bool_):
        return "a boolean"
    if isinstance(value, str):
        return "a string"
    if value is None:
        return "null"
    if isinstance(value, dict):
        return "an object"
    if isinstance(value, list | tuple):
        return "a list"
    return type(value).__name__


__all__ = [
    "ABSENT",
    "ARG_PATTERN",
    "MAGNITUDE_LIMIT",
    "NAME_LIST_LIMIT",
    "NAME_PATTERN",
    "TEXT_FILE_LIMIT",
    "check_name",
    "echo_arg",
    "file_digest",
    "inside",
    "is_name",
    "is_real",
    "read_text",
    "real",
    "real_array",
    "record_absent",
    "recording_reads",
    "slug",
    "text_digest",
]
