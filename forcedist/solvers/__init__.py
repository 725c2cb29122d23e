"""Every solver module in this package registers itself on import (see :mod:`.registry`)."""

from __future__ import annotations

import importlib
import pkgutil

from forcedist.solvers.registry import REGISTRY, Output, SolverSpec, available, get_solver, register

for _info in pkgutil.iter_modules(__path__):
    if _info.name != "registry" and not _info.name.startswith("_"):
        importlib.import_module(f"{__name__}.{_info.name}")

__all__ = ["REGISTRY", "Output", "SolverSpec", "available", "get_solver", "register"]
