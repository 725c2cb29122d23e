"""The ``forcedist`` command. One module per subcommand in this package, each with
``add_parser(subparsers)`` (which sets ``run``) and ``run(args) -> int``.

Exit status: 0 when the command did its work (per-request failures of ``solve`` are reported in
the output lines, not by the exit status); 2 on a usage error (unknown model, solver or
formulation, bad option, unreadable file) or a fault of an output (unwritable, full), with a
one-line message and no traceback; 130 when interrupted (Ctrl-C; within a second whatever the
solver is doing, see :mod:`forcedist.interrupt`). Any other status is a bug.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import signal
import sys

from forcedist import interrupt
from forcedist.errors import ForcedistError
from forcedist.version import __version__

#: the subcommands, in the order ``--help`` lists them
COMMANDS = ("solve", "models", "solvers", "bench", "codegen", "simulate", "atlas")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="forcedist",
        description="Tendon force distribution for tendon-driven hands with nonlinear springs.",
        epilog="Exit status: 0 done, 2 usage error or unwritable output, 130 interrupted.",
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
    # the subcommands' imports (JAX, CasADi, ...) take seconds: a Ctrl-C then exits at once
    previous = interrupt.exit_at_once()
    try:
        try:  # the subcommands' modules are imported here; a broken install is a usage error
            parser = build_parser()
        except ForcedistError as e:
            _say(f"forcedist: error: {e}")
            return 2
        args = parser.parse_args(argv)
        command = f"forcedist {args.command}"
        with interrupt.handling(f"{command}: interrupted"):
            try:
                return int(args.run(args))
            except KeyboardInterrupt:
                _say(f"{command}: interrupted")
                return 130
            except Exception as e:
                # a library that catches the interrupt raises its own error instead (CasADi's
                # conversion of a DM to numpy a TypeError): after a Ctrl-C it is the interrupt
                if interrupt.requested():
                    _say(f"{command}: interrupted")
                    return 130
                if isinstance(e, ForcedistError):
                    _say(f"{command}: error: {e}")
                    return 2
                if isinstance(e, OSError):  # an unwritable or full output, a vanished input
                    where = f" {e.filename}" if e.filename else ""
                    _say(f"{command}: error: cannot access{where}: {e.strerror or e}")
                    return 2
                raise
    finally:
        if previous is not None:  # for callers in the same process (tests)
            signal.signal(signal.SIGINT, previous)


def entry() -> None:
    """The ``forcedist`` command: :func:`main`, then exit with its status. After an interrupt
    the process ends at once (``os._exit``, output flushed): the interpreter's teardown of JAX,
    CasADi and the solver libraries took 3-4 s, longer than a Ctrl-C should."""
    code = main()
    if code == 130:
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(OSError, ValueError):
                stream.flush()
        os._exit(130)
    sys.exit(code)


def _say(line: str) -> None:
    """One line on stderr, even when stderr itself is gone."""
    with contextlib.suppress(OSError):
        print(line, file=sys.stderr, flush=True)


__all__ = [
    "COMMANDS",
    "build_parser",
    "entry",
    "main",
]
