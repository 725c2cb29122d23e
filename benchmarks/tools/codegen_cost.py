"""What generating and building the C of a model costs, and the latency of the result, side by
side for several models in one run (issue 13: calibrated springs at real-time speed):

    .venv/bin/python benchmarks/tools/codegen_cost.py examples/calibrated-hand/hand.toml awiwi-index

Per model: ``forcedist codegen`` wall time, CPU time and peak memory (``/usr/bin/time -v``), the
size of the generated ``fd_casadi.c``, the same for the first build (``make timing``, the
package's own flags), and the compiled solver's latency on the package's test vectors, timed
in C (``./timing test_vectors.txt REPEATS``: median and p99 over all calls). One JSON line per
model on stdout, the CPU named. Needs GNU time (``/usr/bin/time``) and a C compiler.

``--straight``: for a TOML model with an ``mjcf`` file, also the same hand with straight
tendons (its MJCF with the wrapping geoms taken out of every spatial tendon: the same joints,
sites, side sites and pulleys), the comparison of issue 21 (exported C on a wrapped hand):

    .venv/bin/python benchmarks/tools/codegen_cost.py --straight \
        examples/mjcf-wrapped-finger/finger.toml
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

from forcedist.codegen.build import make_command
from forcedist.machine import cpu_name

FORCEDIST = Path(sys.executable).with_name("forcedist")


def _timed(cmd: list[str], cwd: Path | None = None) -> dict[str, float]:
    run = subprocess.run(
        ["/usr/bin/time", "-v", *cmd], cwd=cwd, capture_output=True, text=True, check=True
    )

    def field(name: str) -> str:
        found = re.search(rf"{re.escape(name)}: (.+)", run.stderr)
        if found is None:
            raise RuntimeError(f"/usr/bin/time -v printed no {name!r}")
        return found.group(1).strip()

    parts = [float(p) for p in field("Elapsed (wall clock) time (h:mm:ss or m:ss)").split(":")]
    wall = sum(p * 60**i for i, p in enumerate(reversed(parts)))
    cpu = float(field("User time (seconds)")) + float(field("System time (seconds)"))
    return {
        "wall_s": wall,
        "cpu_s": cpu,
        "peak_mb": float(field("Maximum resident set size (kbytes)")) / 1e3,
    }


def measure(model: str, repeats: int, work: Path) -> dict[str, object]:
    out = work / re.sub(r"[^A-Za-z0-9]+", "_", model)
    codegen = _timed([str(FORCEDIST), "codegen", "--model", model, "--out", str(out)])
    build = _timed(make_command("timing"), cwd=out)
    timing = subprocess.run(
        ["./timing", "test_vectors.txt", str(repeats)],
        cwd=out,
        capture_output=True,
        text=True,
        check=True,
    )
    stats = json.loads(timing.stdout)
    return {
        "model": model,
        "cpu": cpu_name(),
        "codegen": codegen,
        "build": build,
        "c_file_kb": (out / "fd_casadi.c").stat().st_size / 1e3,
        "latency_median_us": stats["median_ns"] / 1e3,
        "latency_p99_us": stats["p99_ns"] / 1e3,
        "requests": stats["requests"],
        "repeats": stats["repeats"],
        "iterations_max": stats["iterations_max"],
    }


def straight(model: str, work: Path) -> str:
    """A copy of the TOML model ``model`` (with ``mjcf``) in ``work``, named ``<name>-straight``,
    whose MJCF keeps every spatial tendon's sites and pulleys but none of its wrapping geoms."""
    toml = Path(model)
    data = tomllib.loads(toml.read_text())
    tree = ET.parse(toml.parent / data["mjcf"])
    for tendon in tree.iter("spatial"):
        for geom in tendon.findall("geom"):
            tendon.remove(geom)
    folder = work / "straight"
    shutil.copytree(toml.parent, folder)
    tree.write(folder / data["mjcf"])
    name = data["name"]
    text = toml.read_text().replace(f'name = "{name}"', f'name = "{name}-straight"', 1)
    (folder / toml.name).write_text(text)
    return str(folder / toml.name)


def main() -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("models", nargs="+", help="model names or TOML files")
    parser.add_argument("--repeats", type=int, default=1000)
    parser.add_argument(
        "--straight",
        action="store_true",
        help="also each MJCF model with its wrapping geoms taken out (straight tendons)",
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="fd-codegen-cost-") as tmp:
        for model in args.models:
            print(json.dumps(measure(model, args.repeats, Path(tmp))), flush=True)
            if args.straight:
                same = straight(model, Path(tmp))
                print(json.dumps(measure(same, args.repeats, Path(tmp))), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
