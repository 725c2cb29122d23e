"""``forcedist codegen``: write the self-contained C99 package of an exported solver."""

from __future__ import annotations

import argparse
import subprocess
from pathlib import Path

from forcedist.cli.common import add_model_argument, add_option_argument, parse_options
from forcedist.codegen.build import compiler, make_command
from forcedist.codegen.package import generate, package_files
from forcedist.errors import UsageError
from forcedist.exported import EXPORTS
from forcedist.models import get_model


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "codegen",
        help="generate the C code of a solver for one hand model",
        description="Write a self-contained C99 package (solver, header, example, timing "
        "program, Makefile, CMakeLists.txt, test vectors, README) of an exported solver with "
        "the model's numbers baked in. Exit status 0 when written (and, with --check, built "
        "and matching its test vectors), 2 on a usage error.",
    )
    add_model_argument(p)
    p.add_argument(
        "--solver",
        "-s",
        default="realtime",
        help=f"the solver to export: {', '.join(EXPORTS)} (default realtime)",
    )
    add_option_argument(p)
    p.add_argument(
        "--out",
        required=True,
        help="output folder: created, or empty, or an earlier package (its files replaced)",
    )
    p.add_argument("--prefix", default="fd", help="C symbol and file prefix (default fd)")
    p.add_argument(
        "--check",
        action="store_true",
        help="also build with make and run the example on the test vectors",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if not args.out:
        raise UsageError("--out must name a folder (it is empty)")
    model = get_model(args.model)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out} exists and is not a folder")
    pkg = generate(
        model, args.solver, out, parse_options(args.option), args.prefix, model_arg=args.model
    )
    names = package_files(pkg.prefix)
    print(f"wrote {len(names)} files to {out}/: {', '.join(names)}")
    if args.check:
        for cmd in (make_command(f"CC={compiler()}"), make_command("run")):
            done = subprocess.run(cmd, cwd=out, capture_output=True, text=True)
            if done.returncode != 0:
                raise UsageError(f"{' '.join(cmd)} in {out} failed:\n{done.stdout}{done.stderr}")
        print(done.stdout.strip())
    return 0


__all__ = [
    "add_parser",
    "run",
]
