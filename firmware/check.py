"""``make firmware-check``: the generated C packages are firmware-ready (issue 14, item 3).

For every built-in model and every exported solver, and for the example hand whose tendons wrap
with the solvers :data:`EXAMPLES` names, the package that ``forcedist codegen`` writes is checked
to

1. compile warning-free, every ``.c`` file, with ``-std=c99 -O2 -Wall -Wextra -Werror -pedantic``
   on each host compiler (gcc, clang), and match its test vectors on the host (``make run``);
2. cross-compile with the same flags for an ARM Cortex-M7 with the double-precision FPU
   (``arm-none-eabi-gcc -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard``), the arithmetic in
   hardware: f64 instructions in the objects, no soft-float helper (``__aeabi_d*``) among their
   undefined symbols;
3. match its test vectors on an emulated board (QEMU ``mps2-an500``, a Cortex-M7; the vectors
   compiled in, output and exit status over semihosting: ``firmware/board.c``), and count the
   ARM instructions of each ``fd_solve`` there (:func:`solve_counts`, checked on calibration
   windows of known instruction counts);
4. state its footprint in its README: the section equals a fresh
   :func:`forcedist.codegen.firmware.footprint` measurement.

The footprints and instruction counts measured are written to ``results/firmware/footprint.md``
and ``footprint.json`` (``--footprint-out``), which the documentation site shows.

The instruction count: QEMU runs the board with ``-icount shift=10``, so its virtual clock
advances 2^10 ns per guest instruction executed (as QEMU's TCG counts them: an instruction
skipped by its condition counts, an exception entry does not run here) and nothing else; the
board's CMSDK APB timer runs on that clock at 25 MHz, 25.6 ticks per instruction, so the ticks
between two timer reads give the instructions between them exactly. The board first prints
three windows whose instructions are known from their assembly; the check fails unless each
converts to its count. These are instructions, not cycles: a real Cortex-M7's time per solve
depends on its dual issue, the 20-30 cycle double divisions and square roots, and the memory's
wait states, none of which QEMU models.

Prints one line per check and a summary; exit status 0 when everything passed, 1 when a check
failed, 2 when a tool is missing (``firmware/toolchain.sh`` installs them).
"""

from __future__ import annotations

import argparse
import datetime
import json
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

from forcedist.codegen import EXPORTS, generate
from forcedist.codegen.build import make_command
from forcedist.codegen.firmware import (
    CORTEX_M7,
    CROSS_CC,
    SECTIONS,
    STRICT_CFLAGS,
    Footprint,
    cross_objects,
    footprint,
)
from forcedist.model import HandModel
from forcedist.models import BUILTIN, get_model

HERE = Path(__file__).resolve().parent
FOOTPRINT_OUT = HERE.parent / "results" / "firmware"
#: the TOML models checked besides the built-in ones (relative to the repository), with their
#: solvers when ``--solvers`` is not given: a hand whose tendons wrap spheres and cylinders, with
#: side sites and a pulley (issue 21). Not ``gradient`` there: its 1000 fixed accept/reject steps
#: carry rounding into the answer (on the board, newlib's libm in the wrapping geometry moved
#: 2 of 28 answers by up to 4e-7 N; in Python a 1-ulp change of q moves the thumb's by 3e-6 N),
#: so its board answers do not meet the check's 1e-9 N there
EXAMPLES = {"examples/mjcf-wrapped-finger/finger.toml": ("realtime", "active-set")}
HOST_COMPILERS = ("gcc", "clang")
TOOLS = (*HOST_COMPILERS, CROSS_CC, "arm-none-eabi-objdump", "qemu-system-arm", "make")
#: QEMU's virtual clock advances 2**ICOUNT_SHIFT ns per instruction (``-icount shift=``)
ICOUNT_SHIFT = 10
#: the clock of the mps2 board's APB timers in QEMU (the board's 25 MHz SYSCLK)
TIMER_HZ = 25_000_000
#: 2**10 ns at 25 MHz: 25.6 ticks per instruction, so a count rounds to the exact instruction
TICKS_PER_INSTRUCTION = Fraction(2**ICOUNT_SHIFT * TIMER_HZ, 10**9)
#: the board's calibration windows (``firmware/board.c``) and their instructions, from their
#: assembly: two timer reads back to back, with 1000 nops between, with a two-instruction loop
#: of 100000 iterations between (a window counts one of its two reads)
CALIBRATION = {"empty": 1, "nop1000": 1001, "loop100000": 200001}
#: the budget the counts are set against: one 1 kHz control tick on a 480 MHz Cortex-M7, at an
#: ASSUMED one instruction per cycle (not measured: QEMU models no timing; the M7 can issue two
#: per cycle, its double divisions and square roots take 20-30 cycles and flash wait states
#: stall it)
CPU_HZ, TICK_HZ, ASSUMED_IPC = 480_000_000, 1000, 1.0
TICK_INSTRUCTIONS = round(CPU_HZ / TICK_HZ * ASSUMED_IPC)
QEMU = (
    "qemu-system-arm", "-M", "mps2-an500", "-nographic", "-monitor", "none", "-serial", "none",
    "-semihosting-config", "enable=on,target=native", "-icount", f"shift={ICOUNT_SHIFT}",
    "-kernel",
)  # fmt: skip
QEMU_TIMEOUT_S = 120


def run(cmd: list[str], cwd: Path, timeout: float | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)


def c_literal(value: str) -> str:
    x = float(value)
    if x != x:
        return "NAN"
    if abs(x) == float("inf"):
        return "INFINITY" if x > 0 else "-INFINITY"
    return repr(x)


def read_vectors(vectors: Path, n: int, m: int) -> list[dict[str, list[str]]]:
    """``test_vectors.txt`` (format in the package's ``<prefix>_vectors.h``): per line, its
    fields' numbers as written."""
    widths = {"tau": n, "K_des": n * n, "q": n, "have_prev": 1, "f_prev": m, "status": 1}
    widths |= {"f_expected": m, "certified": 1}
    rows = []
    for line in vectors.read_text().split("\n"):
        values = line.split()
        if not values:
            continue
        if len(values) != sum(widths.values()):
            raise ValueError(f"{vectors}: a line of {len(values)} numbers")
        fields, at = {}, 0
        for name, width in widths.items():
            fields[name], at = values[at : at + width], at + width
        rows.append(fields)
    return rows


def board_vectors(vectors: list[dict[str, list[str]]]) -> str:
    """The vectors (:func:`read_vectors`) as the C initialiser of ``board_vector``
    (``firmware/board.c``)."""
    rows = []
    for fields in vectors:
        arrays = ", ".join(
            "{" + ", ".join(map(c_literal, fields[k])) + "}"
            for k in ("tau", "K_des", "q", "f_prev", "f_expected")
        )
        flags = ", ".join(
            str(int(float(fields[k][0]))) for k in ("have_prev", "status", "certified")
        )
        rows.append(f"    {{{arrays}, {flags}}}")
    return "static const board_vector board_vectors[] = {\n" + ",\n".join(rows) + "\n};\n"


@dataclass(frozen=True)
class SolveCounts:
    """The ARM instructions of each ``fd_solve`` on the board, by test vector (in the order of
    ``test_vectors.txt``), with the status the vector expects."""

    instructions: tuple[int, ...]
    status: tuple[int, ...]

    @property
    def median(self) -> float:
        return statistics.median(self.instructions)

    @property
    def worst(self) -> int:
        return max(self.instructions)

    @property
    def worst_vector(self) -> int:
        return self.instructions.index(self.worst)


def board_ticks(text: str) -> dict[str, int]:
    """The ``ticks <window> <count>`` lines of the board's output, by window."""
    return {m[1]: int(m[2]) for m in re.finditer(r"^ticks (\w+) (\d+)$", text, re.M)}


def instructions(ticks: int) -> int:
    """The instructions of a window of ``ticks`` timer ticks (:data:`TICKS_PER_INSTRUCTION`)."""
    return round(ticks / TICKS_PER_INSTRUCTION)


def solve_counts(text: str, statuses: list[int]) -> tuple[dict[str, int], SolveCounts | None]:
    """The board's output as instructions: the calibration windows' (to compare with
    :data:`CALIBRATION`), and those of each solve, one timer read less (None when a solve's
    line is missing)."""
    ticks = board_ticks(text)
    calibration = {name: instructions(ticks[name]) for name in CALIBRATION if name in ticks}
    names = [f"solve{k}" for k in range(len(statuses))]
    if any(name not in ticks for name in names):
        return calibration, None
    read = CALIBRATION["empty"]
    solves = tuple(instructions(ticks[name]) - read for name in names)
    return calibration, SolveCounts(solves, tuple(statuses))


class Checks:
    """Collects pass/fail lines."""

    def __init__(self) -> None:
        self.failed: list[str] = []
        self.count = 0

    def record(self, name: str, ok: bool, detail: str = "", output: str = "") -> bool:
        self.count += 1
        print(f"{'ok  ' if ok else 'FAIL'} {name}{': ' + detail if detail else ''}", flush=True)
        if not ok:
            self.failed.append(name)
            if output:
                print("     " + output.strip().replace("\n", "\n     ")[:4000], flush=True)
        return ok


def load(model_name: str) -> HandModel:
    """A built-in model, or a TOML file relative to the repository (or absolute)."""
    return get_model(model_name if model_name in BUILTIN else HERE.parent / model_name)


def check_board(text: str, statuses: list[int], tag: str, checks: Checks) -> SolveCounts | None:
    """The instruction counts of the board's output (:func:`solve_counts`), when its
    calibration windows convert to their known counts."""
    calibration, counts = solve_counts(text, statuses)
    ok = checks.record(
        f"{tag} instruction count calibration (qemu -icount shift={ICOUNT_SHIFT})",
        calibration == CALIBRATION,
        ", ".join(f"{k} {calibration.get(k)} (known {v})" for k, v in CALIBRATION.items()),
        text,
    )
    ok = checks.record(
        f"{tag} instructions per fd_solve",
        ok and counts is not None,
        "" if counts is None else (
            f"median {counts.median:,.0f}, max {counts.worst:,} (vector {counts.worst_vector}), "
            f"by vector: {' '.join(map(str, counts.instructions))}"
        ),
    ) and ok  # fmt: skip
    return counts if ok else None


def check_package(
    model: HandModel, model_arg: str, solver: str, root: Path, checks: Checks
) -> tuple[Footprint, SolveCounts | None, SolveCounts | None] | None:
    """Runs the checks on one package of ``model`` (``model_arg``: as ``--models`` gave it, for
    the package's README); its footprint and instruction counts (of the package, and of its
    worst-case build) when it got that far."""
    model_name = model.name
    tag = f"{model_name}/{solver}"
    pkg_dir = root / f"{model_name}-{solver}"
    pkg = generate(model, solver, pkg_dir, model_arg=model_arg)
    sources = sorted(p.name for p in pkg_dir.glob("*.c"))

    for cc in HOST_COMPILERS:
        failed, warnings, output = [], 0, ""
        for src in sources:
            done = run([cc, *STRICT_CFLAGS, "-c", src, "-o", "/dev/null"], pkg_dir)
            if done.returncode != 0:
                # counted without -Werror (which stops clang after 20)
                lenient = [f for f in STRICT_CFLAGS if f != "-Werror"]
                again = run([cc, *lenient, "-c", src, "-o", "/dev/null"], pkg_dir)
                failed.append(src)
                warnings += again.stderr.count("warning:")
                output += done.stderr
        checks.record(
            f"{tag} {cc} {' '.join(STRICT_CFLAGS)}",
            not failed,
            f"{len(sources)} files ({', '.join(sources)}), failing: {', '.join(failed) or 'none'}"
            f", {warnings} warnings",
            output,
        )
        run(make_command("clean"), pkg_dir)
        done = run(make_command("run", f"CC={cc}"), pkg_dir)
        checks.record(
            f"{tag} host test vectors ({cc}, make run)",
            done.returncode == 0,
            done.stdout.strip().splitlines()[-1] if done.stdout.strip() else "",
            done.stdout + done.stderr,
        )

    work = root / f"{model_name}-{solver}-m7"
    work.mkdir()
    try:
        objects = cross_objects(pkg_dir, pkg.prefix, work)
    except RuntimeError as e:
        checks.record(f"{tag} {CROSS_CC} strict cross-compile", False, output=str(e))
        return None
    checks.record(
        f"{tag} {CROSS_CC} {' '.join(CORTEX_M7)} strict",
        True,
        ", ".join(f"{pkg.prefix}{s}.c" for s in ("", "_casadi")),
    )
    disassembly = run(["arm-none-eabi-objdump", "-d", *map(str, objects)], work).stdout
    f64 = sum(".f64" in line for line in disassembly.splitlines())
    undefined = run(["arm-none-eabi-nm", "-u", *map(str, objects)], work).stdout.split()
    soft = sorted({s for s in undefined if s.startswith("__aeabi_d")})
    checks.record(
        f"{tag} hardware double",
        f64 > 0 and not soft,
        f"{f64} f64 instructions, soft-float helpers: {', '.join(soft) or 'none'}",
    )

    vectors = read_vectors(pkg_dir / "test_vectors.txt", model.n, model.m)
    (work / "board_vectors.h").write_text(board_vectors(vectors))
    text, code = run_board(work, pkg_dir, objects, "board")
    if code is None:
        checks.record(f"{tag} board build", False, output=text)
        return None
    summary = f"{len(vectors)}/{len(vectors)} test vectors match"
    checks.record(
        f"{tag} board test vectors (qemu mps2-an500, Cortex-M7)",
        code == 0 and summary in text,
        text.strip().splitlines()[-1] if text.strip() else f"exit status {code}",
        text,
    )
    statuses = [int(float(v["status"][0])) for v in vectors]
    counts = check_board(text, statuses, tag, checks)
    # the bounded worst case: the driver built with <P>_WORST_CASE (every iteration of the cap
    # and the fallback run, as the x86 worst-case count of forcedist.codegen.timing)
    driver = work / f"{pkg.prefix}_worst_case.o"
    done = run(
        [CROSS_CC, *STRICT_CFLAGS, *CORTEX_M7, *SECTIONS, f"-D{pkg.prefix.upper()}_WORST_CASE",
         "-c", str(pkg_dir / f"{pkg.prefix}.c"), "-o", str(driver)],
        work,
    )  # fmt: skip
    text, code = (done.stderr, None) if done.returncode else run_board(
        work, pkg_dir, [driver, objects[1]], "board_worst_case", ("-DBOARD_COUNT_ONLY",)
    )  # fmt: skip
    worst = None
    last = text.strip().splitlines()[-1] if text.strip() else f"exit status {code}"
    if checks.record(f"{tag} worst-case build on the board", code == 0, last, text):
        worst = check_board(text, statuses, f"{tag} worst-case build", checks)

    measured = footprint(pkg_dir, pkg.prefix)
    readme = (pkg_dir / "README.md").read_text()
    checks.record(
        f"{tag} README footprint",
        measured.markdown(pkg.prefix) in readme,
        f"flash {sum(s.flash for s in measured.objects.values())} B, RAM "
        f"{sum(s.ram for s in measured.objects.values())} B, workspace "
        f"{measured.workspace_bytes} B, stack {measured.stack_bytes} B, linked +"
        f"{measured.linked.flash} B flash",
    )
    return measured, counts, worst


def run_board(
    work: Path, pkg_dir: Path, objects: list[Path], name: str, defines: tuple[str, ...] = ()
) -> tuple[str, int | None]:
    """Builds ``name``.elf in ``work`` (``firmware/board.c`` with ``defines``, the vectors'
    ``board_vectors.h`` there, the package's ``objects``) and runs it on the emulated board:
    (its output, exit status; -1 past the time limit), or (the build's errors, None)."""
    steps = [
        [CROSS_CC, *STRICT_CFLAGS, *CORTEX_M7, *SECTIONS, *defines, f"-I{pkg_dir}", f"-I{work}",
         "-c", str(HERE / "board.c"), "-o", f"{name}.o"],
        [CROSS_CC, *CORTEX_M7, "-c", str(HERE / "startup.S"), "-o", "startup.o"],
        [CROSS_CC, *CORTEX_M7, "-nostartfiles", "--specs=nosys.specs", "-T",
         str(HERE / "board.ld"), "-Wl,--gc-sections", "startup.o", f"{name}.o",
         *map(str, objects), "-lm", "-o", f"{name}.elf"],
    ]  # fmt: skip
    for cmd in steps:
        done = run(cmd, work)
        if done.returncode != 0:
            return done.stderr, None
    try:
        done = run([*QEMU, f"{name}.elf"], work, timeout=QEMU_TIMEOUT_S)
        return done.stdout + done.stderr, done.returncode
    except subprocess.TimeoutExpired:
        return f"no answer within {QEMU_TIMEOUT_S} s", -1


def counts_data(c: SolveCounts | None) -> dict | None:
    """Instruction counts as the JSON report gives them."""
    if c is None:
        return None
    return {
        "median": c.median,
        "max": c.worst,
        "max_vector": c.worst_vector,
        "by_vector": list(c.instructions),
        "status_by_vector": list(c.status),
    }


def write_footprints(
    measured: dict[tuple[str, str], Footprint],
    solves: dict[tuple[str, str], SolveCounts],
    worst: dict[tuple[str, str], SolveCounts],
    out: Path,
) -> None:
    """The footprint and the instructions per solve of every package checked, as tables
    (``footprint.md``, shown by the docs) and as data (``footprint.json``)."""
    out.mkdir(parents=True, exist_ok=True)
    compilers = sorted({f.compiler for f in measured.values()})
    flags = " ".join((*STRICT_CFLAGS, *CORTEX_M7, *SECTIONS))
    rows = []
    for (model_name, solver), f in measured.items():
        flash = sum(s.flash for s in f.objects.values())
        ram = sum(s.ram for s in f.objects.values())
        rows.append(
            f"| `{model_name}` | `{solver}` | {flash:,} | {ram:,} | {f.workspace_bytes:,} | "
            f"{f.stack_bytes:,} | {f.linked.flash:,} |"
        )
    date = datetime.datetime.now(datetime.UTC).date().isoformat()
    lines = [
        f"Written by `make firmware-check` (`firmware/check.py`) on {date}: `{CROSS_CC} {flags}`, "
        f"{'; '.join(compilers)}. Flash = text + data and RAM = data + bss of the package's "
        "objects; the workspace is the static one of the solve (within the RAM); the stack is "
        "the package's deepest call chain without libm's frames; linked is what an image that "
        "calls the solve grows by over an empty `main`, libm included.",
        "",
        "| model | solver | flash (B) | RAM (B) | workspace (B) | stack (B) | linked flash (B) |",
        "|---|---|---:|---:|---:|---:|---:|",
        *rows,
        "",
        f"ARM instructions per `fd_solve` on the emulated board (QEMU `mps2-an500`, `-icount "
        f"shift={ICOUNT_SHIFT}`: the board's timer read before and after each call, the count "
        "checked on windows of known instructions), over the package's test vectors (random "
        "requests, one warm-started, one infeasible torque, two invalid inputs; the status is "
        "the one the vector expects), and the largest of its worst-case build (the driver "
        "compiled with `FD_WORST_CASE`: every iteration of the budget and the fallback run, the "
        "bounded worst case but for libm's data-dependent cost). Instructions as QEMU executes "
        "them, not cycles; the shares set them against one 1 kHz tick of a "
        f"{CPU_HZ / 1e6:.0f} MHz Cortex-M7 at an assumed {ASSUMED_IPC:g} instruction per cycle "
        f"({TICK_INSTRUCTIONS:,} instructions), which QEMU does not measure.",
        "",
        "| model | solver | vectors | median | max | max at vector (status) | max / 1 kHz tick "
        "| worst-case build max | its share of the tick |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
        *(
            f"| `{model_name}` | `{solver}` | {len(c.instructions)} | {c.median:,.0f} | "
            f"{c.worst:,} | {c.worst_vector} ({c.status[c.worst_vector]}) | "
            f"{c.worst / TICK_INSTRUCTIONS:.0%} | "
            + (
                "- | - |"
                if (w := worst.get((model_name, solver))) is None
                else f"{w.worst:,} | {w.worst / TICK_INSTRUCTIONS:.0%} |"
            )
            for (model_name, solver), c in solves.items()
        ),
    ]
    (out / "footprint.md").write_text("\n".join(lines) + "\n")
    data = {
        "date": date,
        "compiler": compilers,
        "flags": flags,
        "instructions_counted": {
            "qemu_icount_shift": ICOUNT_SHIFT,
            "timer_hz": TIMER_HZ,
            "calibration": CALIBRATION,
            "tick_instructions": TICK_INSTRUCTIONS,
            "assumed_instructions_per_cycle": ASSUMED_IPC,
        },
        "packages": [
            {
                "model": model_name,
                "solver": solver,
                "flash": sum(s.flash for s in f.objects.values()),
                "ram": sum(s.ram for s in f.objects.values()),
                "workspace": f.workspace_bytes,
                "stack": f.stack_bytes,
                "stack_leaves": list(f.stack_leaves),
                "linked_flash": f.linked.flash,
                "linked_ram": f.linked.ram,
                "objects": {
                    name: {"text": s.text, "data": s.data, "bss": s.bss}
                    for name, s in f.objects.items()
                },
                "instructions_per_solve": counts_data(solves.get((model_name, solver))),
                "worst_case_build": counts_data(worst.get((model_name, solver))),
            }
            for (model_name, solver), f in measured.items()
        ],
    }
    (out / "footprint.json").write_text(json.dumps(data, indent=2) + "\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument(
        "--models",
        default=",".join([*BUILTIN, *EXAMPLES]),
        help="comma-separated: built-in names or TOML files (relative to the repository)",
    )
    parser.add_argument(
        "--solvers",
        help=f"comma-separated (default: all, {', '.join(EXPORTS)}; for the examples theirs)",
    )
    parser.add_argument("--keep", help="write the packages and builds here (default: a temp dir)")
    parser.add_argument(
        "--footprint-out",
        type=Path,
        default=FOOTPRINT_OUT,
        help="write footprint.md and footprint.json here (default: results/firmware)",
    )
    args = parser.parse_args(argv)
    missing = [t for t in TOOLS if shutil.which(t) is None]
    if missing:
        print(f"missing tools: {', '.join(missing)} (firmware/toolchain.sh installs them)")
        return 2
    t0 = time.perf_counter()
    checks = Checks()
    measured: dict[tuple[str, str], Footprint] = {}
    solves: dict[tuple[str, str], SolveCounts] = {}
    worst: dict[tuple[str, str], SolveCounts] = {}
    with tempfile.TemporaryDirectory(prefix="fd-firmware-") as tmp:
        root = Path(args.keep) if args.keep else Path(tmp)
        root.mkdir(parents=True, exist_ok=True)
        for model_name in args.models.split(","):
            model = load(model_name)
            solvers = EXAMPLES.get(model_name, tuple(EXPORTS))
            for solver in args.solvers.split(",") if args.solvers else solvers:
                package = check_package(model, model_name, solver, root, checks)
                if package is not None:
                    measured[model.name, solver], counts, worst_case = package
                    if counts is not None:
                        solves[model.name, solver] = counts
                    if worst_case is not None:
                        worst[model.name, solver] = worst_case
    if measured:
        write_footprints(measured, solves, worst, args.footprint_out)
    seconds = time.perf_counter() - t0
    passed = checks.count - len(checks.failed)
    print(f"firmware-check: {passed}/{checks.count} checks passed in {seconds:.0f} s")
    return 1 if checks.failed else 0


if __name__ == "__main__":
    sys.exit(main())
