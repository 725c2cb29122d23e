"""``forcedist solve``: solve a JSON Lines file of requests (see :mod:`forcedist.jsonl`)."""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Iterator
from typing import IO

import numpy as np

from forcedist import interrupt
from forcedist.cli.common import (
    add_model_argument,
    add_option_argument,
    json_output,
    parse_options,
)
from forcedist.errors import UsageError
from forcedist.jsonl import parse_line, read_lines, result_line
from forcedist.models import get_model
from forcedist.problem import Result, Status
from forcedist.solve import make_solver


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "solve",
        help="solve a JSON Lines file of requests",
        description="Solve every request line of --input; one result line each. "
        "A bad line yields status invalid_input; the others still "
        "run. stdout carries only the result lines (library messages go to stderr). "
        "Exit status 0 when every line was processed, 2 on a "
        "usage error or an unwritable output, 130 when interrupted (complete lines only).",
    )
    add_model_argument(p)
    p.add_argument("--formulation", "-f", default="7.6", help="7.5, 7.6 or 7.7 (default 7.6)")
    p.add_argument(
        "--solver", "-s", default="ipopt", help="solver name (default ipopt; see forcedist solvers)"
    )
    add_option_argument(p)
    p.add_argument("--input", "-i", required=True, help="request file (JSON Lines; - for stdin)")
    p.add_argument(
        "--out",
        "--output",
        "-O",
        dest="output",
        default="-",
        help="result file (default: stdout; --output is the same option)",
    )
    p.add_argument(
        "--warm-start",
        action="store_true",
        help="start each request from the previous request's forces (trajectories)",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    model = get_model(args.model)
    solver = make_solver(args.solver, model, args.formulation, parse_options(args.option))
    with _open_input(args.input) as stream, json_output(args.output, "--out") as out:
        previous: np.ndarray | None = None
        for number, raw in read_lines(stream):
            interrupt.check()
            line = parse_line(number, raw)
            if line is None:
                continue
            rid = line.id
            try:  # the per-line guard: nothing about one line can stop the others
                if line.request is None:
                    result = Result.failed(model.m, Status.INVALID_INPUT, line.error)
                else:
                    result = solver.run(line.request, previous if args.warm_start else None)
                text = result_line(rid, number, result)
            except Exception as e:
                interrupt.check()
                failed = Result.failed(model.m, Status.NUMERICAL_FAILURE, f"{type(e).__name__}")
                result, text = failed, result_line(rid, number, failed)
            if result.status not in (Status.INVALID_INPUT, Status.NUMERICAL_FAILURE):
                previous = result.f
            out.write(text)
    return 0


@contextlib.contextmanager
def _open_input(path: str) -> Iterator[IO[bytes]]:
    if path == "-":
        yield sys.stdin.buffer
        return
    try:
        fh = open(path, "rb")  # noqa: SIM115 (closed below)
    except OSError as e:
        raise UsageError(f"cannot read --input {path}: {e.strerror}") from e
    with fh:
        yield fh


__all__ = [
    "add_parser",
    "run",
]
