"""forcedist: tendon force distribution for tendon-driven hands with nonlinear springs.

The public names, each with an example in its docstring: a hand model (:func:`get_model`,
:class:`HandModel`), a request (:class:`Request`), a solver (:func:`make_solver`, a
:class:`BoundSolver`) and its :class:`Result` (:class:`Status`, :class:`Optimality`,
:class:`Metrics`), batches (:func:`solve_batch`), the one judge (:func:`judge`), the C export
(:func:`generate`) and the benchmark (:func:`load_config`, :func:`run_bench`). Everything else
in the package is internal: its modules' ``__all__`` name what other modules of the package
use, not a stable interface. The formulations of chapter 7 are :mod:`forcedist.formulations`
(the top-level folder ``formulations/``).

Example::

    >>> import forcedist
    >>> forcedist.judge.__module__
    'forcedist.judging'
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from forcedist.version import __version__

if TYPE_CHECKING:
    from forcedist.batch import solve_batch
    from forcedist.bench import load_config, run_bench
    from forcedist.codegen import generate
    from forcedist.judging import judge
    from forcedist.model import HandModel
    from forcedist.models import get_model
    from forcedist.problem import Metrics, Optimality, Request, Result, Status
    from forcedist.solve import BoundSolver, make_solver

#: where each public name lives; imported on first use, so that ``import forcedist`` (and the
#: start of the ``forcedist`` command, which installs its Ctrl-C handling first) is quick. No
#: public name is also a submodule's name, so importing a submodule never replaces one.
_EXPORTS = {
    "BoundSolver": "forcedist.solve",
    "HandModel": "forcedist.model",
    "Metrics": "forcedist.problem",
    "Optimality": "forcedist.problem",
    "Request": "forcedist.problem",
    "Result": "forcedist.problem",
    "Status": "forcedist.problem",
    "generate": "forcedist.codegen",
    "get_model": "forcedist.models",
    "judge": "forcedist.judging",
    "load_config": "forcedist.bench",
    "make_solver": "forcedist.solve",
    "run_bench": "forcedist.bench",
    "solve_batch": "forcedist.batch",
}


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'forcedist' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})


__all__ = [
    "BoundSolver",
    "HandModel",
    "Metrics",
    "Optimality",
    "Request",
    "Result",
    "Status",
    "__version__",
    "generate",
    "get_model",
    "judge",
    "load_config",
    "make_solver",
    "run_bench",
    "solve_batch",
]
