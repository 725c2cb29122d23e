"""Solvers registered by name with a decorator; one module per solver in this package.

A solver is a class: ``__init__(model, formulation, formulation_options, options)`` does the
build work (symbolic graphs, factorizations, problem objects), once; ``solve(request,
warm_start)`` takes a validated :class:`~forcedist.problem.Request` and returns an
:class:`Output`. Everything else (validation, timing, the judge, infeasible-torque detection) is
done once for all solvers by :class:`forcedist.solve.BoundSolver`. A solver has one name; its
other names are aliases in :data:`forcedist.solver_names.SOLVER_ALIASES`.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from forcedist.errors import UnknownNameError
from forcedist.problem import Status
from forcedist.solver_names import aliases_of, canonical_solver


@dataclass
class Output:
    """A solver's answer, before the judge."""

    f: np.ndarray
    status: Status
    iterations: int = 0
    info: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SolverSpec:
    name: str
    cls: type
    formulations: tuple[str, ...]
    options: type
    summary: str
    requires: tuple[str, ...] = ()
    #: what the solver's answers can be: "certified" (global, with a bound), "local" (a
    #: stationary point) or "none"; each answer's label is checked (forcedist.solve)
    optimality: str = "none"

    @property
    def aliases(self) -> tuple[str, ...]:
        """Its other names (:data:`forcedist.solver_names.SOLVER_ALIASES`)."""
        return aliases_of(self.name)

    @property
    def installed(self) -> bool:
        """Whether every backend module this solver imports is installed."""
        return all(importlib.util.find_spec(mod) is not None for mod in self.requires)

    @property
    def install_hint(self) -> str:
        return f"pip install {' '.join(self.requires)}"


REGISTRY: dict[str, SolverSpec] = {}


def register(
    name: str,
    *,
    formulations: tuple[str, ...],
    options: type,
    summary: str,
    requires: tuple[str, ...] = (),
    optimality: str = "none",
) -> Callable[[type], type]:
    """Class decorator: register a solver under its canonical ``name`` (its aliases:
    :data:`forcedist.solver_names.SOLVER_ALIASES`)."""

    def decorate(cls: type) -> type:
        if name in REGISTRY or canonical_solver(name) != name:
            raise ValueError(f"solver {name!r} registered twice, or under an alias")
        REGISTRY[name] = SolverSpec(name, cls, formulations, options, summary, requires, optimality)
        return cls

    return decorate


def get_solver(name: str) -> SolverSpec:
    """A solver by name or alias."""
    spec = REGISTRY.get(canonical_solver(name))
    if spec is None:
        raise UnknownNameError("solver", name, list(REGISTRY))
    return spec


def available() -> list[str]:
    """Names of the registered solvers whose backends are installed."""
    return [name for name, spec in REGISTRY.items() if spec.installed]


__all__ = [
    "REGISTRY",
    "Output",
    "SolverSpec",
    "available",
    "get_solver",
    "register",
]
