"""The ``forcedist`` command. One module per subcommand in this package, each with
``add_parser(subparsers)`` (which sets ``run``) and ``run(args) -> int``.

Exit status: 0 when the command did its work (per-request failures of ``solve`` are reported in
the output lines, not by the exit status); 2 on a usage error (unknown model, solver or
formulation, bad option, unreadable file), with a one-line message and no traceback;
130 when interrupted. Any other status is a bug.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from forcedist.errors import ForcedistError
from forcedist.version import __version__

#: the subcommands, in the order ``--help`` lists them
COMMANDS = ("solve", "models", "solvers", "bench", "codegen", "simulate", "atlas")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="forcedist",
        description="Tendon force distribution for tendon-driven hands with nonlinear springs.",
        epilog="Exit status: 0 done, 2 usage error, 130 interrupted.",
    )
    parser.add_argument("--version", action="version", version=f"forcedist {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"forcedist.cli.{name}")
        except ModuleNotFoundError as e:
            if e.name != f"forcedist.cli.{name}":
                raise
            continue  # a subcommand not present in this build
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args))
    except ForcedistError as e:
        print(f"forcedist {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"forcedist {args.command}: interrupted", file=sys.stderr)
        return 130


__all__ = [
    "COMMANDS",
    "build_parser",
    "main",
]
