"""Arguments several subcommands share."""

from __future__ import annotations

import argparse
from typing import Any

from forcedist.errors import UsageError


def add_model_argument(
    parser: argparse.ArgumentParser, default: str | None = "awiwi-index"
) -> None:
    parser.add_argument(
        "--model",
        "-m",
        default=default,
        help=f"built-in model name or path to a TOML model file (default: {default})",
    )


def add_option_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--option",
        "-o",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a solver or formulation option (repeatable), e.g. -o norm=max, "
        "-o iterations=500, -o variant=printed",
    )


def parse_options(pairs: list[str]) -> dict[str, Any]:
    options: dict[str, Any] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise UsageError(f"option {pair!r} is not KEY=VALUE")
        options[key.strip()] = value.strip()
    return options


__all__ = [
    "add_model_argument",
    "add_option_argument",
    "parse_options",
]
