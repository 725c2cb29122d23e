"""Problem formulations of chapter 7, one module each, found automatically.

Imported as ``forcedist.formulations``: the top-level folder ``formulations/``, which
``forcedist/formulations`` links to. A module in this package that defines ``FORMULATION`` (a
:class:`.base.Formulation`) is registered under its equation number ("7.6") and its alias
("constrained").
"""

from __future__ import annotations

import importlib
import pkgutil

from forcedist.errors import UnknownNameError
from forcedist.formulations.base import Formulation, Params, StiffnessOptions, Terms, objective

FORMULATIONS: dict[str, Formulation] = {}
for _info in pkgutil.iter_modules(__path__):
    _module = importlib.import_module(f"{__name__}.{_info.name}")
    if hasattr(_module, "FORMULATION"):
        FORMULATIONS[_module.FORMULATION.key] = _module.FORMULATION


def get_formulation(key: str) -> Formulation:
    """A formulation by equation number ("7.6") or alias ("constrained")."""
    for form in FORMULATIONS.values():
        if key in (form.key, form.name, f"({form.key})"):
            return form
    raise UnknownNameError(
        "formulation", key, [*FORMULATIONS, *(f.name for f in FORMULATIONS.values())]
    )


__all__ = [
    "FORMULATIONS",
    "Formulation",
    "Params",
    "StiffnessOptions",
    "Terms",
    "get_formulation",
    "objective",
]
