"""The package's description of itself, :data:`MANIFEST` (JSON, as acados writes its problem
beside the C): what it was generated from (the model's name and the hash of its definition,
the solver, every option of the solver and the formulation, the prefix), by what (the
versions of forcedist, its source, CasADi, NumPy and Python), the flags its builds use, and
the SHA-256 of each file written before it.

:func:`describe` is everything but the file hashes, computed without generating C: the
compiled cache (:func:`.build.compiled_package`) is keyed on it, so that a cached build is
reloaded without running CasADi's code generation.
"""

from __future__ import annotations

import functools
import hashlib
import json
import platform
from importlib.metadata import version
from pathlib import Path
from typing import Any

import casadi as ca

from forcedist.backend import CASADI
from forcedist.codegen.firmware import CORTEX_M7, SECTIONS, STRICT_CFLAGS, WARNINGS
from forcedist.exported import EXPORTS
from forcedist.formulations.base import StiffnessOptions
from forcedist.model import HandModel, LengthCoupling
from forcedist.serialize import to_json
from forcedist.version import __version__

MANIFEST = "forcedist-package.json"
#: the first field of every manifest, and its layout's version
FORMAT = "forcedist package 1"
_PACKAGE = Path(__file__).resolve().parent.parent
#: the flags of the package's builds, by the Makefile's variable (``CFLAGS`` its default) and
#: the CMake build's ``target_compile_options`` (C99 by ``CMAKE_C_STANDARD``)
BUILD_FLAGS: dict[str, tuple[str, ...]] = {
    "CFLAGS": STRICT_CFLAGS,
    "M7_FLAGS": (*CORTEX_M7, *SECTIONS),
    "target_compile_options": WARNINGS,
}


def model_hash(model: HandModel) -> str:
    """The SHA-256 of the model's definition: its names, limits, nominal position and joint
    ranges, and the CasADi serialisation of its symbolic P(q), spring-law jets and K_q(f, q)
    (every constant of the coupling and the spring laws is in that graph). The description and
    the source file are not part of it."""
    f, q = ca.SX.sym("f", model.m), ca.SX.sym("q", model.n)
    outputs = [
        model.coupling_matrix(CASADI, q),
        *model.tendon_stiffness_jet(CASADI, f),
        model.joint_stiffness(CASADI, f, q),
    ]
    blocks = model.coupling.block_structure if isinstance(model.coupling, LengthCoupling) else ()
    fields = {
        "name": model.name,
        "joints": model.joints,
        "tendons": model.tendons,
        "f_min": model.f_min,
        "f_max": model.f_max,
        "q_nominal": model.q_nominal,
        "q_range": model.q_range,
        "blocks": blocks,
    }
    digest = hashlib.sha256(json.dumps(to_json(fields), sort_keys=True).encode() + b"\0")
    digest.update(ca.Function("model", [f, q], outputs).serialize().encode())
    return digest.hexdigest()


@functools.cache
def source_hash() -> str:
    """The SHA-256 of forcedist's own files (its modules, C templates, vendored C and data, by
    relative path and content), so that a changed checkout with an unchanged version number is
    not taken for the one that wrote a package (or measured a bench row)."""
    digest = hashlib.sha256()
    files = sorted(p for p in _PACKAGE.rglob("*") if p.is_file() and "__pycache__" not in p.parts)
    for path in files:
        digest.update(path.relative_to(_PACKAGE).as_posix().encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def describe(
    model: HandModel, key: str, fopts: StiffnessOptions, options: Any, prefix: str
) -> dict[str, Any]:
    """The manifest without its file hashes: plain JSON values, computed without generating C."""
    spec = EXPORTS[key]
    return {
        "format": FORMAT,
        "prefix": prefix,
        "model": {"name": model.name, "sha256": model_hash(model)},
        "solver": {"export": key, "registered": spec.name, "options": to_json(options)},
        "formulation": {"name": spec.formulation, "options": to_json(fopts)},
        "versions": {
            "forcedist": __version__,
            "forcedist_source_sha256": source_hash(),
            "casadi": version("casadi"),
            "numpy": version("numpy"),
            "python": platform.python_version(),
        },
        "flags": to_json(BUILD_FLAGS),
    }


def render(description: dict[str, Any], model_arg: str, files: dict[str, str]) -> str:
    """The manifest's text: ``description``, the model argument the package's README shows and
    the SHA-256 of each file by name."""
    manifest = {**description, "model": {**description["model"], "argument": model_arg}}
    return json.dumps({**manifest, "files": files}, indent=2) + "\n"


def cache_key(description: dict[str, Any], *extra: str) -> str:
    """The SHA-256 of a description and ``extra`` strings (the compiler's identity)."""
    digest = hashlib.sha256(json.dumps(description, sort_keys=True).encode())
    for text in extra:
        digest.update(b"\0" + text.encode())
    return digest.hexdigest()


def file_hashes(out: Path, names: list[str]) -> dict[str, str]:
    return {name: hashlib.sha256((out / name).read_bytes()).hexdigest() for name in names}


__all__ = [
    "BUILD_FLAGS",
    "FORMAT",
    "MANIFEST",
    "cache_key",
    "describe",
    "file_hashes",
    "model_hash",
    "render",
    "source_hash",
]
