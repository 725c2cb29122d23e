"""``forcedist solvers``: which solver runs which formulation, and whether it is installed."""

from __future__ import annotations

import argparse
import dataclasses

from forcedist.solvers import REGISTRY
from forcedist.solvers.registry import SolverSpec

HEADER = ("solver", "formulations", "backend", "summary")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "solvers",
        help="list the solvers",
        description="List every registered solver: the formulations it solves, whether its "
        "backend is installed, a summary, and under it its options with their defaults (set "
        "them with -o KEY=VALUE in solve, bench and codegen).",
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
    return 0


__all__ = [
    "HEADER",
    "add_parser",
    "options_line",
    "run",
]
