"""forcedist: tendon force distribution for tendon-driven hands with nonlinear springs.

The objects a user needs: :func:`get_model` (a :class:`HandModel`), :class:`Request`,
:func:`make_solver` (a :class:`BoundSolver` whose ``run`` returns a :class:`Result` judged by
:func:`judge`), and the formulations of chapter 7 in :mod:`forcedist.formulations` (the
top-level folder ``formulations/``; ``forcedist/formulations`` links to it).
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING, Any

from forcedist.version import __version__

if TYPE_CHECKING:
    from forcedist.judge import judge
    from forcedist.model import HandModel
    from forcedist.models import get_model
    from forcedist.problem import Metrics, Request, Result, Status
    from forcedist.solve import BoundSolver, make_solver

#: where each public name lives; imported on first use, so that ``import forcedist`` (and the
#: start of the ``forcedist`` command, which installs its Ctrl-C handling first) is quick
_EXPORTS = {
    "judge": "forcedist.judge",
    "HandModel": "forcedist.model",
    "get_model": "forcedist.models",
    "Metrics": "forcedist.problem",
    "Request": "forcedist.problem",
    "Result": "forcedist.problem",
    "Status": "forcedist.problem",
    "BoundSolver": "forcedist.solve",
    "make_solver": "forcedist.solve",
}


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'forcedist' has no attribute {name!r}")


class _Package(types.ModuleType):
    """``forcedist.judge`` is the function, as ever, although a submodule of the same name is
    imported lazily (the import system would set the attribute to the module)."""

    @property
    def judge(self) -> Any:
        return importlib.import_module("forcedist.judge").judge

    @judge.setter
    def judge(self, value: Any) -> None:
        pass


sys.modules[__name__].__class__ = _Package


__all__ = [
    "BoundSolver",
    "HandModel",
    "Metrics",
    "Request",
    "Result",
    "Status",
    "__version__",
    "get_model",
    "judge",
    "make_solver",
]
