"""``forcedist models``: the built-in models (and a model file's, with --model); ``--check FILE``
checks a model before it is solved (see :mod:`forcedist.atlas.check`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from forcedist.errors import FieldError
from forcedist.models import BUILTIN, get_model


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "models",
        help="list the built-in models, describe or check one",
        description="List the built-in models, or describe one model file. With --check FILE: "
        "rank and conditioning of P(q) over sampled joint positions, kernel dimension, the "
        "torque-free pretension inside the force limits, the torque box per joint, the range "
        "of each diagonal stiffness at zero torque and warnings; with --out, the spring laws' "
        "k_t(f) curves in a PNG. Exit status 0 when the model can work (warnings or not), 2 "
        "when it cannot (the reason is printed) or on a usage error.",
    )
    p.add_argument(
        "--model", "-m", default=None, help="describe this model name or model file (.toml, .xml)"
    )
    p.add_argument(
        "--check",
        default=None,
        metavar="FILE",
        help="check this model name or model file (.toml, .xml)",
    )
    p.add_argument(
        "--out",
        default=None,
        help="with --check: draw the k_t(f) curves into this PNG file (none without it)",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.check:
        return _check(args.check, args.out)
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


def _check(name: str, out: str | None) -> int:
    from forcedist.atlas.check import check_model

    png = None if out is None else Path(out)
    if png is not None and png.suffix.lower() != ".png":
        raise FieldError("--out", "must name a .png file (the k_t(f) curves)")
    model = get_model(name)
    report = check_model(model, png)
    print("\n".join(report.lines(model.joints)))
    if png is not None:
        print(f"  k_t(f) curves: {png}")
    if report.fatal:
        print(f"forcedist models: {model.name} cannot work: {report.fatal[0]}", file=sys.stderr)
        return 2
    return 0


__all__ = [
    "add_parser",
    "run",
]
