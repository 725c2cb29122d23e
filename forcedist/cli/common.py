"""Arguments several subcommands share."""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from collections.abc import Iterator
from typing import Any

from forcedist.errors import UsageError


def add_model_argument(
    parser: argparse.ArgumentParser, default: str | None = "awiwi-index"
) -> None:
    parser.add_argument(
        "--model",
        "-m",
        default=default,
        help=f"built-in model name or a model file (.toml, or an MJCF .xml) (default: {default})",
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


class LineWriter:
    """Whole lines to a file descriptor, one ``write`` system call each (unbuffered: a line
    is either out complete or not at all when the process is stopped)."""

    def __init__(self, fd: int, label: str) -> None:
        self.fd, self.label = fd, label

    def write(self, text: str) -> None:
        data = memoryview(text.encode())
        try:
            while data:
                data = data[os.write(self.fd, data) :]
        except OSError as e:
            raise UsageError(f"cannot write {self.label}: {e.strerror}") from e


@contextlib.contextmanager
def json_output(path: str, option: str) -> Iterator[LineWriter]:
    """A :class:`LineWriter` on ``path`` (``-``: stdout). While it is open, file descriptor 1
    is redirected to stderr, so that what libraries print (HiGHS's banner, OSQP's and IPOPT's
    messages, from C) never mixes with the JSON Lines; an unwritable path is a
    :class:`UsageError` naming it."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        if path == "-":
            fd = os.dup(saved)
            label = "stdout"
        else:
            try:
                fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
            except OSError as e:
                raise UsageError(f"cannot write {option} {path}: {e.strerror}") from e
            label = f"{option} {path}"
        os.dup2(2, 1)
        try:
            yield LineWriter(fd, label)
        finally:
            sys.stdout.flush()
            os.close(fd)
    finally:
        os.dup2(saved, 1)
        os.close(saved)


__all__ = [
    "LineWriter",
    "add_model_argument",
    "add_option_argument",
    "json_output",
    "parse_options",
]
