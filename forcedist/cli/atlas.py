"""``forcedist atlas``: the achievable-stiffness atlas of a model (see :mod:`forcedist.atlas`)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from forcedist.atlas import write_atlas
from forcedist.cli.common import add_model_argument
from forcedist.errors import FieldError
from forcedist.models import get_model


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "atlas",
        help="achievable stiffness ranges and torque/stiffness workspace of a model",
        description="At one torque (default: that of mid-range forces): the exact range of "
        "each diagonal joint stiffness, and samples of the achievable set on pairs of "
        "entries; over a grid of torques on two joints: the maximum uniform stiffness and "
        "the stiffness ranges. Writes ranges.png, pairs.png, grid.png, atlas.md and "
        "atlas.json.",
    )
    add_model_argument(p)
    p.add_argument("--out", default=None, help="output folder (default results/atlas/<model>/)")
    p.add_argument("--tau", default=None, help="the torque, comma-separated (Nm)")
    p.add_argument("--q", default=None, help="the joint position, comma-separated (rad)")
    p.add_argument(
        "--joints",
        default="0,1",
        help="the two joints (indices) of the torque grid (default 0,1)",
    )
    p.add_argument("--points", type=int, default=9, help="grid points per joint (default 9)")
    p.add_argument(
        "--pair",
        action="append",
        default=None,
        metavar="J,L",
        help="plot K[J,J] against K[L,L] (repeatable; default: neighbouring joints)",
    )
    p.set_defaults(run=run)


def _numbers(text: str, field: str, count: int, kind: type = float) -> list:
    try:
        values = [kind(x) for x in text.split(",")]
    except ValueError as e:
        raise FieldError(field, f"must be {count} comma-separated numbers") from e
    if len(values) != count:
        raise FieldError(field, f"must have {count} entries, got {len(values)}")
    return values


def run(args: argparse.Namespace) -> int:
    model = get_model(args.model)
    tau = None if args.tau is None else _numbers(args.tau, "--tau", model.n)
    q = None if args.q is None else _numbers(args.q, "--q", model.n)
    joints = tuple(_numbers(args.joints, "--joints", 2, int))
    if args.points < 2:
        raise FieldError("--points", "must be at least 2")
    pairs = None
    if args.pair:
        pairs = []
        for text in args.pair:
            j, k = _numbers(text, "--pair", 2, int)
            if not (0 <= j < model.n and 0 <= k < model.n):
                raise FieldError("--pair", f"joints must be in 0..{model.n - 1}")
            pairs.append(((j, j), (k, k)))
    out = Path(args.out) if args.out else Path("results") / "atlas" / model.name
    paths = write_atlas(
        model,
        out,
        tau=None if tau is None else np.array(tau),
        q=None if q is None else np.array(q),
        pairs=pairs,
        joints=joints,
        points=args.points,
    )
    for path in paths:
        print(path)
    return 0


__all__ = [
    "add_parser",
    "run",
]
