"""``forcedist simulate``: the control simulations of chapters 8-10 (plots and metrics)."""

from __future__ import annotations

import argparse
from pathlib import Path

from forcedist.errors import UsageError

NAMES = ("stiffness", "observer", "tendon", "cascade", "closed-loop")
DEFAULT_ROOT = Path("results") / "simulations"
DEFAULT_MODEL = "awiwi-index"


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "simulate",
        help="run a control simulation (chapters 8-10) and write plots and metrics",
        description=(
            "Run one simulation of the control around the distribution: stiffness (ch. 8, "
            "stiffness correction), observer (ch. 9, friction observer), tendon (ch. 10, "
            "fixed vs scheduled tendon force control), cascade (the whole chain on the finger "
            "at 1 kHz), closed-loop (the distributions compared inside the cascade on a grasp "
            "and release, MuJoCo plant, cross-checked against the in-house plant; builds the "
            "C solvers to time them). With --model, cascade and closed-loop run on that model, "
            "on its own MJCF file as the MuJoCo plant where it has one. Writes metrics.json, "
            "metrics.md and PNG figures."
        ),
    )
    p.add_argument("name", choices=NAMES, help="which simulation")
    p.add_argument(
        "--model",
        "-m",
        default=None,
        metavar="M",
        help="cascade and closed-loop only: built-in model name or a model file (.toml, or an "
        f"MJCF .xml) (default: {DEFAULT_MODEL}); a model with an MJCF file runs on that file as "
        f"the MuJoCo plant. The report of another model goes to {DEFAULT_ROOT}/NAME/<model name>/",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="DIR",
        help=f"output folder (default: {DEFAULT_ROOT}/NAME/); files of the same names are replaced",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")  # files only; never open a window
    # matplotlib and the solvers load only here
    from forcedist.control.simulations import ON_A_MODEL, SIMULATIONS
    from forcedist.models import get_model

    name: str | None = args.model
    folder = DEFAULT_ROOT / args.name
    if name is not None:
        if args.name not in ON_A_MODEL:
            raise UsageError(f"--model: applies to {' and '.join(ON_A_MODEL)} only")
        model = get_model(name)  # a bad file or name: one line, before any run
        if name != DEFAULT_MODEL:
            folder = folder / model.name  # a checked name: letters, digits, _ . -
    out = args.out if args.out is not None else folder
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: exists and is not a folder")
    try:
        written = SIMULATIONS[args.name](out) if name is None else ON_A_MODEL[args.name](out, name)
    except PermissionError as e:
        raise UsageError(f"--out {out}: cannot write there ({e.strerror})") from e
    for path in written:
        print(path)
    return 0


__all__ = [
    "DEFAULT_MODEL",
    "DEFAULT_ROOT",
    "NAMES",
    "add_parser",
    "run",
]
