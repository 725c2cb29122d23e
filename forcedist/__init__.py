"""forcedist: tendon force distribution for tendon-driven hands with nonlinear springs.

The objects a user needs: :func:`get_model` (a :class:`HandModel`), :class:`Request`,
:func:`make_solver` (a :class:`BoundSolver` whose ``run`` returns a :class:`Result` judged by
:func:`judge`), and the formulations of chapter 7 in :mod:`forcedist.formulations` (the
top-level folder ``formulations/``; ``forcedist/formulations`` links to it).
"""

from forcedist.judge import judge
from forcedist.model import HandModel
from forcedist.models import get_model
from forcedist.problem import Metrics, Request, Result, Status
from forcedist.solve import BoundSolver, make_solver
from forcedist.version import __version__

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
