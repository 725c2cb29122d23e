"""Hand models: the built-in ones by name, user models from a TOML file (see :mod:`.toml`)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from forcedist.errors import UnknownNameError
from forcedist.model import HandModel
from forcedist.models.awiwi import awiwi_index, awiwi_thumb
from forcedist.models.toml import load_toml

BUILTIN: dict[str, Callable[[], HandModel]] = {
    "awiwi-index": awiwi_index,
    "awiwi-thumb": awiwi_thumb,
}

_cache: dict[str, HandModel] = {}


def get_model(name_or_path: str | Path) -> HandModel:
    """A built-in model by name, or a user model from a ``.toml`` file (cached per name).

    Examples:
        >>> from forcedist import get_model
        >>> get_model("awiwi-thumb").joints
        ('cmc_abd', 'cmc_flex', 'mcp', 'ip')
        >>> get_model("examples/finger-3t/hand.toml").m
        3
    """
    key = str(name_or_path)
    if key not in _cache:
        if key in BUILTIN:
            _cache[key] = BUILTIN[key]()
        elif key.endswith(".toml") or Path(key).is_file():
            return load_toml(Path(key))
        else:
            raise UnknownNameError("model", key, [*BUILTIN, "<path>.toml"])
    return _cache[key]


__all__ = ["BUILTIN", "get_model", "load_toml"]
