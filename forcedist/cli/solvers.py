"""``forcedist solvers``: which solver runs which formulation, whether it is installed, and the
aliases (:data:`forcedist.solver_names.SOLVER_ALIASES`)."""

from __future__ import annotations

import argparse
import dataclasses

from forcedist.solver_names import SOLVER_ALIASES
from forcedist.solvers import REGISTRY
from forcedist.solvers.registry import SolverSpec

HEADER = ("solver", "formulations", "backend", "summary")
ALIASES_HEADER = "\naliases (another name of a solver; c:ALIAS is c:SOLVER, its compiled form):"


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "solvers",
        help="list the solvers",
        description="List every registered solver: the formulations it solves, whether its "
        "backend is installed, a summary, and under it its options with their defaults (set "
        "them with -o KEY=VALUE in solve, bench and codegen); then the aliases, the other names "
        "each solver answers to.",
    )
    p.set_defaults(run=run)


def options_line(spec: SolverSpec) -> str:
    """``key=default, ...`` of the solver's options dataclass."""
    fields = dataclasses.fields(spec.options)
    return ", ".join(f"{f.name}={_default(f)}" for f in fields) or "(none)"


def _default(f: dataclasses.Field) -> str:
    if f.default is not dataclasses.MISSING:
        return str(f.default)
    if f.default_factory is not dataclasses.MISSING:
        return str(f.default_factory())
    return "(required)"


def run(args: argparse.Namespace) -> int:
    width = max(len(HEADER[0]), *(len(n) for n in REGISTRY))
    print(f"{HEADER[0]:<{width}}  {HEADER[1]:<12}  {HEADER[2]:<10}  {HEADER[3]}")
    for name, spec in REGISTRY.items():
        forms = ",".join(spec.formulations)
        state = "installed" if spec.installed else f"missing ({spec.install_hint})"
        alias = f" (alias: {', '.join(spec.aliases)})" if spec.aliases else ""
        print(f"{name:<{width}}  {forms:<12}  {state:<10}  {spec.summary}{alias}")
        print(f"{'':<{width}}  options: {options_line(spec)}")
    print(ALIASES_HEADER)
    width = max(len(alias) for alias in SOLVER_ALIASES)
    for alias, name in SOLVER_ALIASES.items():
        print(f"  {alias:<{width}}  = {name}")
    return 0


__all__ = [
    "ALIASES_HEADER",
    "HEADER",
    "add_parser",
    "options_line",
    "run",
]
