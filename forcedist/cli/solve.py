"""``forcedist solve``: solve a JSON Lines file of requests (see :mod:`forcedist.jsonl`)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from forcedist.cli.common import add_model_argument, add_option_argument, parse_options
from forcedist.errors import FieldError, UsageError
from forcedist.jsonl import parse_request, request_id, result_record
from forcedist.models import get_model
from forcedist.problem import Result, Status
from forcedist.solve import make_solver


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "solve",
        help="solve a JSON Lines file of requests",
        description="Solve every request line of --input; one result line each. "
        "A bad line yields status invalid_input; the others still "
        "run. Exit status 0 when every line was processed, 2 on a "
        "usage error.",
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
    lines = _read_lines(args.input)
    out = sys.stdout if args.output == "-" else _open_output(args.output)
    previous: np.ndarray | None = None
    try:
        for number, line in enumerate(lines, start=1):
            if not line.strip():
                continue
            default_id = str(number)
            try:
                request = parse_request(line, model.n, default_id)
            except FieldError as e:
                result = Result(
                    f=np.full(model.m, np.nan), status=Status.INVALID_INPUT, error=str(e)
                )
                rid = request_id(line, default_id)
            else:
                result = solver.run(request, previous if args.warm_start else None)
                rid = request.id
                if result.status != Status.INVALID_INPUT:
                    previous = result.f
            out.write(json.dumps(result_record(rid, number, result), allow_nan=False) + "\n")
            out.flush()
    finally:
        if out is not sys.stdout:
            out.close()
    return 0


def _read_lines(path: str) -> list[str]:
    if path == "-":
        return sys.stdin.read().splitlines()
    try:
        return Path(path).read_text().splitlines()
    except OSError as e:
        raise UsageError(f"cannot read --input {path}: {e.strerror}") from e
    except UnicodeDecodeError as e:
        raise UsageError(f"--input {path} is not a text file") from e


def _open_output(path: str):
    try:
        return open(path, "w")
    except OSError as e:
        raise UsageError(f"cannot write --output {path}: {e.strerror}") from e


__all__ = [
    "add_parser",
    "run",
]
