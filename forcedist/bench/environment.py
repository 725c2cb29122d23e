"""Where a measurement was made: the CPU, Python, platform, the version of every backend and
of forcedist's own source (the report headers and the store's machine record)."""

from __future__ import annotations

import datetime
import functools
import hashlib
import importlib.metadata
import os
import platform
from pathlib import Path
from typing import Any

import forcedist
from forcedist.machine import cpu_name
from forcedist.solvers import REGISTRY
from forcedist.version import __version__

#: distributions named in the header besides each solver's own backends
_PACKAGES = (
    "numpy",
    "scipy",
    "casadi",
    "jax",
    "jaxlib",
    "cvxpy",
    "clarabel",
    "proxsuite",
    "qpsolvers",
    "daqp",
    "quadprog",
    "osqp",
    "piqp",
    "highspy",
    "scs",
    "matplotlib",
)


def ipopt_version() -> str:
    """IPOPT's version, from the library CasADi bundles (``libipopt.so.X.Y.Z``)."""
    import casadi

    libs = sorted(Path(casadi.__file__).parent.glob("libipopt.so.*.*.*"))
    return libs[-1].name.removeprefix("libipopt.so.") if libs else "unknown"


def backend_versions() -> dict[str, str]:
    """Versions of the numeric backends and of every registered solver's required modules."""
    modules = {m for spec in REGISTRY.values() for m in spec.requires}
    dists = importlib.metadata.packages_distributions()
    names = set(_PACKAGES) | {d for m in modules for d in dists.get(m, [m])}
    out = {}
    for name in sorted(names, key=str.lower):
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            continue
    if "casadi" in out:
        out["ipopt (via casadi)"] = ipopt_version()
    return out


@functools.cache
def source_digest() -> str:
    """The first 16 hex digits of the SHA-256 of every file of the forcedist package (code,
    templates, vendored C, data; by relative path and content): rows measured by other code
    are not resumed, whatever the version number says."""
    root = Path(forcedist.__file__).parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts:
            digest.update(path.relative_to(root).as_posix().encode() + b"\0")
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def machine() -> dict[str, Any]:
    """Where a measurement was made: CPU, Python, platform, every backend's version and
    forcedist's (its source digest, :func:`source_digest`)."""
    return {
        "cpu": f"{cpu_name()} ({os.cpu_count()} logical cores)",
        "python": platform.python_version(),
        "platform": f"{platform.system()} {platform.machine()}",
        "forcedist": f"{__version__} (source {source_digest()})",
        "versions": backend_versions(),
    }


def environment() -> dict[str, Any]:
    """:func:`machine`, today's date and the load average now (1, 5, 15 min; None where the
    platform has none), for report headers: Python latencies rise with the load."""
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    date = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d")
    return {"date": date, "load": load, **machine()}


__all__ = [
    "backend_versions",
    "environment",
    "ipopt_version",
    "machine",
    "source_digest",
]
