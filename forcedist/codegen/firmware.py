"""The generated package on a microcontroller: strict flags, the Cortex-M7 cross build and its
footprint (issue 14, "Firmware-ready C").

The target is an ARM Cortex-M7 with the double-precision FPU (``arm-none-eabi-gcc
-mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard``, newlib's libm). :func:`footprint` compiles
the two library files of a package for it and measures them with ``arm-none-eabi-size``: the
objects (flash = text + data, RAM = data + bss, the static workspace being all of the bss), the
static workspace (``sizeof(<prefix>_workspace)`` on the target, where pointers take 4 bytes), the
worst-case stack of one call (GCC's ``-fcallgraph-info=su``: the deepest call chain from
``<prefix>_solve``, the package's frames summed; the libm leaves it calls are named, not sized),
and what a firmware image grows by when it links the solver (``--gc-sections``, libm included)
over an empty program. ``make firmware-check`` (``firmware/check.py``) runs the package's test
vectors on an emulated board with it.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from functools import cache
from pathlib import Path

#: the warnings, errors, that every build of a package turns on (the CMake build's options)
WARNINGS = ("-Wall", "-Wextra", "-Werror", "-pedantic")
#: the strict flags every file of a package compiles with, on every compiler
STRICT_CFLAGS = ("-std=c99", "-O2", *WARNINGS)
#: Cortex-M7, double-precision FPU, hard-float calling convention
CORTEX_M7 = ("-mcpu=cortex-m7", "-mfpu=fpv5-d16", "-mfloat-abi=hard", "-mthumb")
CROSS_CC = "arm-none-eabi-gcc"
CROSS_SIZE = "arm-none-eabi-size"
CROSS_NM = "arm-none-eabi-nm"
#: keep unused functions out of a linked image, as firmware builds do
SECTIONS = ("-ffunction-sections", "-fdata-sections")

#: the definitions in CasADi's generated C whose parameters a body may leave unused: the calling
#: convention (arg, res, iw, w, mem) of every function and wrapper, and ``<name>_release(mem)``
_CASADI_DEFINITION = re.compile(
    r"^((?:static |CASADI_SYMBOL_EXPORT )?(?:int|void) \w+\("
    r"(const casadi_real\*\* arg, casadi_real\*\* res, casadi_int\* iw, casadi_real\* w, int mem"
    r"|int mem)\) ?\{)$",
    re.M,
)

_EMPTY = "int main(void) { return 0; }\n"
# one call through the public entry point; volatile inputs so that nothing is folded away
_ONE_CALL = """#include "{prefix}.h"
volatile double {prefix}_input[{P}_N * ({P}_N + 2)];
int main(void) {{
    double tau[{P}_N], K_des[{P}_N * {P}_N], q[{P}_N], f[{P}_M];
    int i;
    for (i = 0; i < {P}_N; ++i) tau[i] = {prefix}_input[i];
    for (i = 0; i < {P}_N * {P}_N; ++i) K_des[i] = {prefix}_input[{P}_N + i];
    for (i = 0; i < {P}_N; ++i) q[i] = {prefix}_input[{P}_N * ({P}_N + 1) + i];
    return {prefix}_solve(tau, K_des, q, (const double*)0, f, ({prefix}_info*)0) + (f[0] > 0.0);
}}
"""


@dataclass(frozen=True)
class Size:
    """``arm-none-eabi-size`` of one object or image (bytes)."""

    text: int
    data: int
    bss: int

    @property
    def flash(self) -> int:
        return self.text + self.data

    @property
    def ram(self) -> int:
        return self.data + self.bss


@dataclass(frozen=True)
class Footprint:
    """The package on the Cortex-M7: its objects, the static workspace, the linked growth."""

    objects: dict[str, Size]  #: file name -> size of its object
    workspace_bytes: int  #: sizeof(<prefix>_workspace) on the target
    stack_bytes: int  #: the deepest call chain of <prefix>_solve, the package's frames
    stack_leaves: tuple[str, ...]  #: functions it calls that are not the package's (libm)
    linked: Size  #: an image calling <prefix>_solve once minus an empty image (libm included)
    compiler: str  #: the cross compiler's version line

    def markdown(self, prefix: str) -> str:
        """The README section."""
        rows = [
            f"| `{name}` | {s.text} | {s.data} | {s.bss} | {s.flash} | {s.ram} |"
            for name, s in self.objects.items()
        ]
        t = Size(*(sum(getattr(s, k) for s in self.objects.values()) for k in Size.__annotations__))
        link = self.linked
        flags = " ".join((*STRICT_CFLAGS, *CORTEX_M7, *SECTIONS))
        return "\n".join(
            [
                f"Measured with `{CROSS_SIZE}` for an ARM Cortex-M7 with the double-precision FPU "
                f"(`{CROSS_CC} {flags}`; {self.compiler}; "
                "`make footprint` repeats it). "
                "Flash = text + data, RAM = data + bss; the bss is the static workspace of "
                f"`{prefix}_solve`.",
                "",
                "| object | text | data | bss | flash | RAM |",
                "|---|---:|---:|---:|---:|---:|",
                *rows,
                f"| all | {t.text} | {t.data} | {t.bss} | {t.flash} | {t.ram} |",
                "",
                f"- static workspace `sizeof({prefix}_workspace)`: {self.workspace_bytes} bytes "
                f"on the Cortex-M7 (32-bit pointers); `{prefix}_solve_ws` runs in a workspace of "
                "the caller's instead.",
                f"- stack: at most {self.stack_bytes} bytes in the package's functions on the "
                f"deepest call chain of `{prefix}_solve` (GCC `-fcallgraph-info=su`), plus the "
                f"frames of the library functions it calls ({', '.join(self.stack_leaves)}).",
                f"- a firmware image that calls `{prefix}_solve` grows by {link.flash} bytes of "
                f"flash and {link.ram} bytes of RAM over an empty `main` (newlib's libm "
                "included, `-ffunction-sections -fdata-sections -Wl,--gc-sections`).",
            ]
        )


def mark_parameters_used(source: str) -> str:
    """CasADi's generated C with ``(void)`` casts of the calling convention's parameters as the
    first statement of each function that takes them, so that it compiles with ``-Wextra
    -Werror`` (CasADi 3.8 has no option for it; ``-Wunused-parameter`` was the only warning).
    A cast of a parameter the body uses changes nothing; no other line changes. A
    :class:`RuntimeError` when no definition matches (a changed CasADi output format)."""

    def cast(match: re.Match) -> str:
        names = [p.split()[-1].lstrip("*") for p in match.group(2).split(",")]
        return match.group(1) + "\n  " + " ".join(f"(void){name};" for name in names)

    marked, count = _CASADI_DEFINITION.subn(cast, source)
    if count == 0:
        raise RuntimeError("no CasADi function definition found to mark its parameters used")
    return marked


def cross_compiler_available() -> bool:
    return all(shutil.which(t) for t in (CROSS_CC, CROSS_SIZE, CROSS_NM))


def _run(cmd: list[str], cwd: Path) -> str:
    done = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed in {cwd}:\n{done.stdout}{done.stderr}")
    return done.stdout


def _sizes(paths: list[Path], cwd: Path) -> list[Size]:
    """text, data, bss columns of ``arm-none-eabi-size`` (Berkeley format)."""
    lines = _run([CROSS_SIZE, *map(str, paths)], cwd).splitlines()[1:]
    return [Size(*map(int, line.split()[:3])) for line in lines]


def cross_objects(directory: Path, prefix: str, out: Path) -> list[Path]:
    """Compile the package's library files for the Cortex-M7 into ``out`` (strict flags,
    -Werror: a warning fails; call graphs with stack sizes beside them, ``*.ci``). Returns the
    object paths."""
    objects = []
    for name in (f"{prefix}.c", f"{prefix}_casadi.c"):
        obj = out / f"{Path(name).stem}.o"
        _run(
            [CROSS_CC, *STRICT_CFLAGS, *CORTEX_M7, *SECTIONS, "-fcallgraph-info=su", "-c",
             str(directory / name), "-o", str(obj)],
            directory,
        )  # fmt: skip
        objects.append(obj)
    return objects


def footprint(directory: Path, prefix: str) -> Footprint:
    """Cross-compile and measure the package in ``directory`` (see the module docstring)."""
    directory = directory.resolve()  # the compiler runs in a temporary folder
    P = prefix.upper()
    with tempfile.TemporaryDirectory(prefix="fd-footprint-") as tmp:
        work = Path(tmp)
        objects = cross_objects(directory, prefix, work)
        sizes = _sizes(objects, work)
        symbols = _run([CROSS_NM, "-S", str(objects[0])], work)
        match = re.search(rf"^\w+ (\w+) [bB] {prefix}_static_workspace$", symbols, re.M)
        if match is None:
            raise RuntimeError(f"no {prefix}_static_workspace in {objects[0].name}")
        stack, leaves = worst_stack([o.with_suffix(".ci") for o in objects], f"{prefix}_solve")
        (work / "empty.c").write_text(_EMPTY)
        (work / "one_call.c").write_text(_ONE_CALL.format(prefix=prefix, P=P))
        images = []
        for main, extra in (("empty", []), ("one_call", [str(o) for o in objects])):
            _run(
                [CROSS_CC, *STRICT_CFLAGS, *CORTEX_M7, *SECTIONS, f"-I{directory}",
                 "--specs=nosys.specs", "-Wl,--gc-sections", f"{main}.c", *extra, "-lm",
                 "-o", f"{main}.elf"],
                work,
            )  # fmt: skip
            images.append(work / f"{main}.elf")
        empty, one = _sizes(images, work)
        version = _run([CROSS_CC, "--version"], work).splitlines()[0]
    return Footprint(
        objects={f"{prefix}.c": sizes[0], f"{prefix}_casadi.c": sizes[1]},
        workspace_bytes=int(match.group(1), 16),
        stack_bytes=stack,
        stack_leaves=leaves,
        linked=Size(one.text - empty.text, one.data - empty.data, one.bss - empty.bss),
        compiler=version,
    )


_NODE = re.compile(r'node: \{ title: "([^"]+)" label: "[^"]*?(?:\\n(\d+) bytes \((\w+)\))?"')
_EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')


def worst_stack(graphs: list[Path], root: str) -> tuple[int, tuple[str, ...]]:
    """The largest sum of stack frames along a call chain from ``root`` in GCC call graphs
    (``-fcallgraph-info=su``), and the reachable functions without a frame size (defined
    elsewhere). A frame that is not ``static`` (dynamic, alloca) or a cycle is an error: the
    bound would not hold."""
    text = "".join(g.read_text() for g in graphs)
    frames: dict[str, int] = {}
    for name, size, kind in _NODE.findall(text):
        if size:
            if kind != "static":
                raise RuntimeError(f"{name}: {kind} stack frame, no static bound")
            frames[name] = int(size)
    calls: dict[str, set[str]] = {}
    for source, target in _EDGE.findall(text):
        calls.setdefault(source, set()).add(target)
    leaves: set[str] = set()
    visiting: set[str] = set()

    @cache
    def deepest(f: str) -> int:
        if f not in frames:
            leaves.add(f)
            return 0
        if f in visiting:
            raise RuntimeError(f"recursion through {f}: no static stack bound")
        visiting.add(f)
        below = max((deepest(g) for g in calls.get(f, ())), default=0)
        visiting.discard(f)
        return frames[f] + below

    if root not in frames:
        raise RuntimeError(f"{root} not in the call graphs")
    return deepest(root), tuple(sorted(leaves))


__all__ = [
    "CORTEX_M7",
    "CROSS_CC",
    "CROSS_NM",
    "CROSS_SIZE",
    "SECTIONS",
    "STRICT_CFLAGS",
    "Footprint",
    "Size",
    "cross_compiler_available",
    "cross_objects",
    "footprint",
    "mark_parameters_used",
    "worst_stack",
]
