"""Writing a self-contained C99 package: the CasADi-generated functions, the driver and header
rendered from ``templates/`` (``string.Template.substitute``: a missing variable is an error),
the example, the timing program, the builds, the test vectors, the README, the list of its
files (:data:`FILE_LIST`) and, written last, its manifest (:mod:`.manifest`: what it was
generated from and by, its build flags, and the SHA-256 of every other file, the list's
included).

A package goes into a new or empty folder, or over an earlier package: a folder that holds
anything else is refused (``make`` there would run a planted ``GNUmakefile``, link a planted
object), the earlier package's build outputs are removed, and every file is written as a new
file renamed over its name, so that a symbolic link there is replaced, never written through.
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
import re
import secrets
import stat
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from string import Template

import casadi as ca
import numpy as np

from forcedist.codegen import firmware, manifest
from forcedist.codegen.manifest import BUILD_FLAGS, MANIFEST
from forcedist.errors import FieldError, UsageError
from forcedist.exported import EXPORTS, build_export, resolve_export
from forcedist.exported.box_certificate import VERDICT_NAMES, WHOLE_AFTER
from forcedist.exported.driver import FLAG_NAMES, KEPT_START, Exported
from forcedist.exported.request import INPUT_LIMIT
from forcedist.model import HandModel
from forcedist.problem import Request
from forcedist.sampling import random_requests
from forcedist.validate import check_name, echo_arg
from forcedist.version import __version__

TEMPLATES = Path(__file__).parent / "templates"
#: template -> file name in the package ({prefix} substituted)
FILES = {
    "solver.h.tmpl": "{prefix}.h",
    "solver.c.tmpl": "{prefix}.c",
    "vectors.h.tmpl": "{prefix}_vectors.h",
    "main.c.tmpl": "main.c",
    "timing.c.tmpl": "timing.c",
    "Makefile.tmpl": "Makefile",
    "CMakeLists.txt.tmpl": "CMakeLists.txt",
    "README.md.tmpl": "README.md",
}
VECTORS = "test_vectors.txt"
README = "README.md.tmpl"
#: the package's list of its files; its first line names the prefix, so that a later package
#: written into the same folder knows which files it may replace
FILE_LIST = "forcedist-files.txt"
#: the SHA-256 of the library :func:`.build.compile_library` builds, beside it
LIBRARY_HASH = "library.sha256"
#: what the package's Makefile and :func:`.build.compile_library` build ({prefix}
#: substituted): removed when a package is written over them
BUILT = (
    "{prefix}.pic.o",
    "{prefix}_casadi.pic.o",
    "lib{prefix}.so",
    LIBRARY_HASH,
    "{prefix}.o",
    "{prefix}_casadi.o",
    "lib{prefix}.a",
    "example",
    "timing",
    "timing_callgrind",
    "timing_worst",
    "{prefix}.m7.o",
    "{prefix}_casadi.m7.o",
)
#: prefixes whose files would collide with the package's others (main.c, timing.c) or shadow a
#: C99 standard header (``<math.h>`` finds ``math.h`` in the package folder when that folder is
#: on the include path, as the CMakeLists.txt puts it)
RESERVED_PREFIXES = frozenset((
    "main", "timing", "assert", "complex", "ctype", "errno", "fenv", "float", "inttypes",
    "iso646", "limits", "locale", "math", "setjmp", "signal", "stdarg", "stdbool", "stddef",
    "stdint", "stdio", "stdlib", "string", "tgmath", "time", "wchar", "wctype",
))  # fmt: skip
#: how CasADi's generated C and header end: a file without it was cut short
_CASADI_END = '#ifdef __cplusplus\n} /* extern "C" */\n#endif\n'


def package_files(prefix: str) -> list[str]:
    """The names of every file a package with this prefix holds, sorted."""
    names = [n.format(prefix=prefix) for n in FILES.values()]
    return sorted(
        [*names, f"{prefix}_casadi.c", f"{prefix}_casadi.h", VECTORS, FILE_LIST, MANIFEST]
    )


@dataclass(frozen=True)
class Package:
    """A generated package: its folder, symbol prefix, the model, the export and what builds
    the Python side of the same functions (:attr:`functions`)."""

    directory: Path
    prefix: str
    model: HandModel
    solver: str
    build: Callable[[], Exported] = field(repr=False, compare=False)

    @functools.cached_property
    def functions(self) -> Exported:
        """The Python side (``functions.run`` is what the C driver does), built on first use: a
        package reloaded from the compiled cache needs none to be called."""
        return self.build()

    @property
    def header(self) -> Path:
        return self.directory / f"{self.prefix}.h"


def check_prefix(prefix: str) -> str:
    if not re.fullmatch(r"[a-z][a-z0-9_]{0,30}", prefix):
        raise FieldError("prefix", "must be a lower-case C identifier (letters, digits, _)")
    if prefix in RESERVED_PREFIXES:
        raise FieldError(
            "prefix", f"{prefix!r} is reserved (a file of the package or a C standard header)"
        )
    return prefix


def generate(
    model: HandModel,
    solver: str,
    out: Path,
    options: dict | None = None,
    prefix: str = "fd",
    model_arg: str | None = None,
    vectors: int = 24,
    footprint: bool = True,
) -> Package:
    """Write the package of ``solver`` (``realtime`` or ``gradient``) for ``model`` into
    ``out`` (new, empty or an earlier package's: see the module docstring); ``options`` as for
    :func:`forcedist.solve.make_solver`. With ``footprint`` and ``arm-none-eabi-gcc`` on the
    PATH its README states the Cortex-M7 footprint (:mod:`.firmware`).

    Examples:
        >>> import tempfile
        >>> from forcedist import generate, get_model
        >>> with tempfile.TemporaryDirectory() as out:
        ...     package = generate(get_model("awiwi-index"), "realtime", out, footprint=False)
        ...     sorted(p.name for p in package.directory.glob("fd*.[ch]"))
        ['fd.c', 'fd.h', 'fd_casadi.c', 'fd_casadi.h', 'fd_vectors.h']
    """
    r = resolve_export(solver, options)
    return write(
        build_export(model, r.key, r.formulation_options, r.options, check_prefix(prefix)),
        r.key,
        Path(out),
        prefix,
        model_arg or model.name,
        vectors,
        footprint,
    )


def write(
    fns: Exported,
    key: str,
    out: Path,
    prefix: str,
    model_arg: str,
    vectors: int = 24,
    footprint: bool = False,
) -> Package:
    """Write the package of already built functions (see :func:`generate`)."""
    model = fns.model
    variables = _variables(fns, key, prefix, model_arg)  # checked before anything is written
    description = manifest.describe(model, key, fns.formulation_options, fns.options, prefix)
    out.mkdir(parents=True, exist_ok=True)
    for path in _stale(out, prefix):
        path.unlink()
    for name, text in _casadi_sources(fns, prefix).items():
        _put(out / name, text)
    # the README last: its footprint is measured on the files written before it
    for template, name in sorted(FILES.items(), key=lambda item: item[0] == README):
        if template == README:
            variables["footprint"] = _footprint_section(out, prefix, footprint)
        text = Template((TEMPLATES / template).read_text()).substitute(variables)
        _put(out / name.format(prefix=prefix), text)
    write_vectors(out / VECTORS, fns, test_requests(model, vectors))
    header = f"forcedist package, prefix {prefix}\n# written by forcedist {__version__}: "
    _put(out / FILE_LIST, header + "its files\n" + "\n".join(package_files(prefix)) + "\n")
    files = manifest.file_hashes(out, [n for n in package_files(prefix) if n != MANIFEST])
    _put(out / MANIFEST, manifest.render(description, echo_arg(model_arg), files))
    return Package(out, prefix, model, key, lambda: fns)


def _ours(prefix: str) -> set[str]:
    """The names a package of this prefix writes or builds."""
    return {*package_files(prefix), *(n.format(prefix=prefix) for n in BUILT)}


def _stale(out: Path, prefix: str) -> list[Path]:
    """What of the folder ``out`` a package of ``prefix`` removes before it is written: the
    build outputs, and the files of the earlier package its :data:`FILE_LIST` names that this
    one does not write. A :class:`UsageError` when ``out`` holds anything else (or an entry of
    those names that is not a file or a symbolic link). A temporary file of :func:`_put` that a
    killed writer left is removed too."""
    earlier = _listed_prefix(out / FILE_LIST)
    ours = _ours(prefix) | (_ours(earlier) if earlier else set())
    entries = list(os.scandir(out))
    foreign = sorted(
        e.name
        for e in entries
        if _TEMPORARY.sub(r"\1", e.name) not in ours
        or not (e.is_symlink() or e.is_file(follow_symlinks=False))
    )
    if foreign:
        more = f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
        raise UsageError(
            f"{out} holds what is not a forcedist package's ({', '.join(map(repr, foreign[:3]))}"
            f"{more}): write the package into a new or empty folder, or over an earlier package"
        )
    keep = set(package_files(prefix))
    return [Path(e.path) for e in entries if e.name not in keep]


def _listed_prefix(path: Path) -> str | None:
    """The prefix the first line of a package's file list names; None when ``path`` is not a
    regular file (never opened through a link, never waited on: a FIFO) or not such a list."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError:
        return None
    with os.fdopen(fd, "rb") as fh:
        head = fh.read(100) if stat.S_ISREG(os.fstat(fd).st_mode) else b""
    match = re.match(rb"forcedist package, prefix ([a-z][a-z0-9_]{0,30})\n", head)
    return match.group(1).decode() if match else None


#: the temporary name :func:`_put` writes ``NAME`` under
_TEMPORARY = re.compile(r"^\.(.+)\.[0-9a-f]{8}\.tmp$")


def _put(path: Path, text: str) -> None:
    """Write ``text`` as a new file renamed over ``path``: a symbolic link at ``path`` is
    replaced, its target untouched. A write that fails (a full disk) is a :class:`UsageError`
    and leaves ``path`` as it was."""
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        with open(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except OSError as e:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise UsageError(f"cannot write {path}: {e.strerror or e}") from e


def _casadi_sources(fns: Exported, prefix: str) -> dict[str, str]:
    """CasADi's generated C (its parameters marked used, :func:`.firmware.mark_parameters_used`)
    and header, by file name. CasADi writes them into a temporary folder of this process and
    says nothing when a write fails, so a file cut short (a full disk, a file size limit) is
    found by its end and is a :class:`UsageError`."""
    # no comments: an MX function's comments print its constants, a spring law's whole
    # coefficient table once more (a third of the file for 8 table springs of 129 points)
    cg = ca.CodeGenerator(f"{prefix}_casadi.c", {"with_header": True, "verbose": False})
    for f in fns.functions():
        cg.add(f)
    names = (f"{prefix}_casadi.c", f"{prefix}_casadi.h")
    with tempfile.TemporaryDirectory(prefix="fd-casadi-") as tmp:
        cg.generate(f"{tmp}/")
        texts = {name: (Path(tmp) / name).read_text() for name in names}
        for name, text in texts.items():
            if not text.endswith(_CASADI_END):
                raise UsageError(
                    f"CasADi's {name} was cut short in {tmp}: is the disk full, or a file size "
                    "limit (ulimit -f) set?"
                )
    texts[names[0]] = firmware.mark_parameters_used(texts[names[0]])
    return texts


def _footprint_section(out: Path, prefix: str, measure: bool) -> str:
    if measure and firmware.cross_compiler_available():
        return firmware.footprint(out, prefix).markdown(prefix)
    return (
        f"Not measured when this package was generated ({firmware.CROSS_CC} was not used). "
        "`make footprint` prints the `arm-none-eabi-size` of the Cortex-M7 objects (flash = "
        "text + data, RAM = data + bss, the bss being the static workspace)."
    )


def _variables(fns: Exported, key: str, prefix: str, model_arg: str) -> dict[str, object]:
    model, functions = fns.model, fns.functions()
    sizes = {k: max(getattr(f, f"sz_{k}")() for f in functions) for k in ("arg", "res", "iw", "w")}
    measures = fns.step.size1_out(2)
    cert = fns.certificate
    boxes, presplit = (cert.boxes, cert.presplit) if cert is not None else (0, 0)
    doubles = (
        sizes["w"]
        + 1
        + fns.data_size
        + 2 * (fns.state_size + fns.fallback.size)
        + measures
        + model.m
        + fns.starts * (fns.join_size + 1)
        + len(KEPT_START)
        + 2 * model.m
        + 1
        + 2 * (presplit + 1)
        + (boxes + 2**presplit) * (3 * model.m + 1)
        + 4 * model.m
    )
    pointers = sizes["arg"] + sizes["res"]
    mid = 0.5 * (model.f_min + model.f_max)
    return {
        "prefix": prefix,
        "P": prefix.upper(),
        "guard": f"{prefix.upper()}_H",
        "title": EXPORTS[key].title,
        "method": EXPORTS[key].method,
        # the only text from outside in the generated files, each checked for its target
        "model": check_name(model.name, "model name"),
        "model_arg": echo_arg(model_arg),
        "solver": key,
        "version": __version__,
        "cflags": " ".join(BUILD_FLAGS["CFLAGS"]),
        "m7_flags": " ".join(BUILD_FLAGS["M7_FLAGS"]),
        "warnings": " ".join(BUILD_FLAGS["target_compile_options"]),
        "n": model.n,
        "n_sq": model.n * model.n,
        "m": model.m,
        "max_iter": fns.max_iter,
        "starts": fns.starts,
        "start_iter": fns.start_iter,
        "join_size": fns.join_size,
        "kept": len(KEPT_START),
        "boxes": boxes,
        "presplit": presplit,
        "whole_after": WHOLE_AFTER,
        "kept_start": ", ".join(_c_double(x) for x in KEPT_START),
        "flag_enum": ", ".join(f"{prefix.upper()}_{n} = {v}" for v, n in enumerate(FLAG_NAMES)),
        "verdict_enum": ", ".join(
            f"{prefix.upper()}_{n} = {v}" for v, n in enumerate(VERDICT_NAMES)
        ),
        "data_size": fns.data_size,
        "state_size": fns.state_size,
        "fallback_iter": fns.fallback.max_iter,
        "fallback_size": fns.fallback.size,
        "measures": measures,
        **{f"sz_{k}": v for k, v in sizes.items()},
        "workspace_bytes": 8 * (doubles + pointers + sizes["iw"] + 1),
        "input_limit": f"{INPUT_LIMIT:g}",
        "f_min": _c_array(model.f_min),
        "f_max": _c_array(model.f_max),
        "f_min_doc": f"{model.f_min.min():g}, {model.f_max.max():g}",
        "pretension": _c_array(mid),
        "pretension_doc": "(f_min + f_max) / 2 = "
        + ", ".join(f"{x:g}" for x in mid[:3])
        + (", ..." if model.m > 3 else ""),
        "q_note": "" if not model.constant_coupling else " (unused: constant coupling)",
    }


def _c_double(x: float) -> str:
    """A C double literal (HUGE_VAL for an infinity)."""
    return repr(float(x)) if math.isfinite(x) else ("HUGE_VAL" if x > 0 else "-HUGE_VAL")


def _c_array(x: np.ndarray) -> str:
    return ", ".join(f"{v:.17g}" for v in x)


def test_requests(model: HandModel, count: int) -> list[tuple[Request, np.ndarray | None]]:
    """(request, previous forces) pairs of the test vectors: seeded random requests (the thumb
    at varying q), one warm-started, an infeasible torque, and invalid input (NaN; 1e308, with
    previous forces, which are then the answer)."""
    q_range = 0.0 if model.constant_coupling else 0.4
    base = random_requests(model, max(count, 2), seed=0, q_range=q_range)
    r0 = base[0]
    f_prev = np.minimum(0.5 * (model.f_min + model.f_max) + 3.0, model.f_max)
    huge = np.array(r0.K_des, float)
    huge[0, 0] = 1e308
    return [
        *((r, None) for r in base),
        (base[1], f_prev),
        (Request(r0.tau_des * 100.0, r0.K_des, r0.q), None),
        (Request(np.full(model.n, np.nan), r0.K_des, r0.q), None),
        (Request(r0.tau_des, huge, r0.q), f_prev),
    ]


def write_vectors(
    path: Path, fns: Exported, pairs: list[tuple[Request, np.ndarray | None]], expected=True
) -> None:
    """The vector file the C programs read (format in ``vectors.h``); with ``expected`` the
    answers of the Python driver ``fns.run`` (forces, status and certified), else status -1,
    zeros and certified -1."""
    model = fns.model
    lines = []
    for req, prev in pairs:
        q = model.q_nominal if req.q is None else req.q
        K = np.asarray(req.K_des, float)
        if expected:
            f, code, _, _, _, certified = fns.run(np.asarray(req.tau_des, float), K, q, prev)
        else:
            f, code, certified = np.zeros(model.m), -1, -1
        prev_row = np.zeros(model.m) if prev is None else prev
        row = [*req.tau_des, *K.ravel(order="F"), *q, float(prev is not None), *prev_row]
        lines.append(" ".join(f"{v:.17g}" for v in [*row, code, *f, int(certified)]))
    _put(path, "\n".join(lines) + "\n")


__all__ = [
    "BUILT",
    "FILES",
    "FILE_LIST",
    "LIBRARY_HASH",
    "README",
    "RESERVED_PREFIXES",
    "TEMPLATES",
    "VECTORS",
    "Package",
    "check_prefix",
    "generate",
    "package_files",
    "test_requests",
    "write",
    "write_vectors",
]
