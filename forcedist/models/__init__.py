"""Hand models, loaded by kind: a built-in model by name (:data:`BUILTIN`), or a model file by
its suffix (:data:`FORMATS`: a TOML model file, :mod:`.toml`; an MJCF file given directly,
:mod:`.mjcf_file`). Every kind is cached (:func:`get_model`)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from forcedist.errors import FieldError, UnknownNameError
from forcedist.model import HandModel
from forcedist.models.awiwi import awiwi_index, awiwi_thumb
from forcedist.models.mjcf_file import load_mjcf_file
from forcedist.models.toml import load_toml
from forcedist.validate import file_digest, recording_reads

BUILTIN: dict[str, Callable[[], HandModel]] = {
    "awiwi-index": awiwi_index,
    "awiwi-thumb": awiwi_thumb,
}

#: model files by suffix (lower case): the one place a file's format is chosen
FORMATS: dict[str, Callable[[Path], HandModel]] = {
    ".toml": load_toml,
    ".xml": load_mjcf_file,
}

#: built-in models by name, files by (the name given, its resolved path), with the text digest
#: of every file the model was read from
_cache: dict[str | tuple[str, Path], tuple[HandModel, tuple[tuple[Path, str], ...]]] = {}


def get_model(name_or_path: str | Path) -> HandModel:
    """A built-in model by name, or a user model from a ``.toml`` or MJCF ``.xml`` file.

    Cached per name, and per file as long as none of the files it was read from (its TOML,
    tables, MJCF and includes) has changed since.

    Examples:
        >>> from forcedist import get_model
        >>> get_model("awiwi-thumb").joints
        ('cmc_abd', 'cmc_flex', 'mcp', 'ip')
        >>> get_model("examples/finger-3t/hand.toml").m
        3
        >>> get_model("examples/mjcf-finger/finger.xml").name   # limits from finger.toml
        'mjcf-finger'
    """
    name = str(name_or_path)
    if name in BUILTIN:
        if name not in _cache:
            _cache[name] = BUILTIN[name](), ()
        return _cache[name][0]
    path = Path(name)
    load = FORMATS.get(path.suffix.lower())
    if load is None:  # neither a built-in name nor a file of a known format
        raise UnknownNameError("model", name, [*BUILTIN, *(f"<path>{s}" for s in FORMATS)])
    key = (name, path.resolve())
    cached = _cache.get(key)
    if cached is not None and _unchanged(cached[1]):
        return cached[0]
    with recording_reads() as reads:
        model = load(path)
    _cache[key] = model, tuple(reads)
    return model


def _unchanged(reads: tuple[tuple[Path, str], ...]) -> bool:
    """Whether every file still holds the text it held when the model was read (and every
    file that was not there still is not)."""
    try:
        return all(file_digest(path) == digest for path, digest in reads)
    except FieldError:  # gone or unreadable now: read the model again, which says why
        return False


__all__ = ["BUILTIN", "FORMATS", "get_model", "load_mjcf_file", "load_toml"]
