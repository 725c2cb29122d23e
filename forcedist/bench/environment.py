"""Where a measurement was made: the CPU, Python, platform, the version of every backend and
of forcedist's own source (the report headers and the store's machine record)."""

from __future__ import annotations

import datetime
import importlib.metadata
import os
import platform
from pathlib import Path
from typing import Any

from forcedist.codegen.manifest import source_hash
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


def machine() -> dict[str, Any]:
    """Where a measurement was made: CPU, Python, platform, every backend's version and
    forcedist's (with the start of its source hash, :func:`.manifest.source_hash`)."""
    return {
        "cpu": f"{cpu_name()} ({os.cpu_count()} logical cores)",
        "python": platform.python_version(),
        "platform": f"{platform.system()} {platform.machine()}",
        "forcedist": f"{__version__} (source {source_hash()[:16]})",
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
]
