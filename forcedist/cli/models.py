"""``forcedist models``: the built-in models (and a TOML file's, with --model)."""

from __future__ import annotations

import argparse

from forcedist.models import BUILTIN, get_model


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "models",
        help="list the built-in models",
        description="List the built-in models, or describe one model file.",
    )
    p.add_argument("--model", "-m", default=None, help="describe this model name or TOML file")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    names = [args.model] if args.model else list(BUILTIN)
    for name in names:
        model = get_model(name)
        coupling = "constant" if model.constant_coupling else "position-dependent"
        print(
            f"{model.name}: {model.n} joints {list(model.joints)}, {model.m} tendons, "
            f"{coupling} coupling, kernel dim {model.kernel_dim}, forces "
            f"[{model.f_min.min():g}, {model.f_max.max():g}] N"
        )
        print(f"    {model.description}")
    return 0
