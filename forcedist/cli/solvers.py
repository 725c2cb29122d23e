"""``forcedist solvers``: which solver runs which formulation, and whether it is installed."""

from __future__ import annotations

import argparse

from forcedist.solvers import REGISTRY


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "solvers",
        help="list the solvers",
        description="List every registered solver: the formulations it solves, "
        "whether its backend is installed, and its options.",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    width = max(len(n) for n in REGISTRY)
    for name, spec in REGISTRY.items():
        forms = ",".join(spec.formulations)
        state = "installed" if spec.installed else f"missing ({spec.install_hint})"
        alias = f" (alias: {', '.join(spec.aliases)})" if spec.aliases else ""
        print(f"{name:<{width}}  {forms:<11}  {state:<10}  {spec.summary}{alias}")
    return 0
