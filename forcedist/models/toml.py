"""A TOML model file: its text read under the file rules of :mod:`forcedist.validate` and parsed;
the table it holds is built into a model by :mod:`.table` (its fields are documented there)."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from forcedist.errors import FieldError
from forcedist.model import HandModel
from forcedist.models.table import model_from_dict
from forcedist.validate import read_text


def read_toml(path: Path, src: str | None = None) -> dict[str, Any]:
    """The table of the TOML file ``path``; a problem is a :class:`FieldError` on ``file``."""
    src = str(path) if src is None else src
    text = read_text(path, "file", src)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise FieldError("file", f"not valid TOML ({e})", src) from e
    except RecursionError as e:
        raise FieldError("file", "not valid TOML (nested too deeply)", src) from e


def load_toml(path: Path) -> HandModel:
    """Load and validate a user model file."""
    return model_from_dict(read_toml(path), str(path), path.parent)


__all__ = [
    "load_toml",
    "read_toml",
]
