"""Writing a self-contained C99 package: the CasADi-generated functions, the driver and header
rendered from ``templates/`` (``string.Template.substitute``: a missing variable is an error),
the example, the timing program, the builds, the test vectors and the README."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from string import Template

import casadi as ca
import numpy as np

from forcedist.codegen import firmware
from forcedist.errors import FieldError
from forcedist.exported import EXPORTS, build_export, resolve_export
from forcedist.exported.driver import KEEP_ABS, KEEP_REL, ZERO_ABS, Exported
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


def package_files(prefix: str) -> list[str]:
    """The names of every file a package with this prefix holds, sorted."""
    names = [n.format(prefix=prefix) for n in FILES.values()]
    return sorted([*names, f"{prefix}_casadi.c", f"{prefix}_casadi.h", VECTORS])


@dataclass(frozen=True)
class Package:
    """A generated package: its folder, symbol prefix, the model, the export and the Python
    side of the same functions (``functions.run`` is what the C driver does)."""

    directory: Path
    prefix: str
    model: HandModel
    solver: str
    functions: Exported

    @property
    def header(self) -> Path:
        return self.directory / f"{self.prefix}.h"


def check_prefix(prefix: str) -> str:
    if not re.fullmatch(r"[a-z][a-z0-9_]{0,30}", prefix):
        raise FieldError("prefix", "must be a lower-case C identifier (letters, digits, _)")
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
    ``out``; ``options`` as for :func:`forcedist.solve.make_solver`. With ``footprint`` and
    ``arm-none-eabi-gcc`` on the PATH its README states the Cortex-M7 footprint
    (:mod:`.firmware`).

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
    out.mkdir(parents=True, exist_ok=True)
    # no comments: an MX function's comments print its constants, a spring law's whole
    # coefficient table once more (a third of the file for 8 table springs of 129 points)
    cg = ca.CodeGenerator(f"{prefix}_casadi.c", {"with_header": True, "verbose": False})
    for f in fns.functions():
        cg.add(f)
    cg.generate(f"{out}/")
    casadi_c = out / f"{prefix}_casadi.c"
    casadi_c.write_text(firmware.mark_parameters_used(casadi_c.read_text()))
    # the README last: its footprint is measured on the files written before it
    for template, name in sorted(FILES.items(), key=lambda item: item[0] == README):
        if template == README:
            variables["footprint"] = _footprint_section(out, prefix, footprint)
        text = Template((TEMPLATES / template).read_text()).substitute(variables)
        (out / name.format(prefix=prefix)).write_text(text)
    write_vectors(out / VECTORS, fns, test_requests(model, vectors))
    return Package(out, prefix, model, key, fns)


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
    doubles = (
        sizes["w"]
        + 1
        + fns.data_size
        + 2 * (fns.state_size + fns.fallback.size)
        + measures
        + model.m
        + fns.starts * fns.join_size
        + 1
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
        "n": model.n,
        "n_sq": model.n * model.n,
        "m": model.m,
        "max_iter": fns.max_iter,
        "starts": fns.starts,
        "start_iter": fns.start_iter,
        "keep_rel": repr(KEEP_REL),
        "keep_abs": repr(KEEP_ABS),
        "zero_abs": repr(ZERO_ABS),
        "join_tol": repr(fns.join_tol),
        "join_size": fns.join_size,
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
    answers of the Python driver ``fns.run``, else status -1 and zeros."""
    model = fns.model
    lines = []
    for req, prev in pairs:
        q = model.q_nominal if req.q is None else req.q
        K = np.asarray(req.K_des, float)
        if expected:
            f, code, _ = fns.run(np.asarray(req.tau_des, float), K, q, prev)
        else:
            f, code = np.zeros(model.m), -1
        prev_row = np.zeros(model.m) if prev is None else prev
        row = [*req.tau_des, *K.ravel(order="F"), *q, float(prev is not None), *prev_row]
        lines.append(" ".join(f"{v:.17g}" for v in [*row, code, *f]))
    path.write_text("\n".join(lines) + "\n")


__all__ = [
    "FILES",
    "README",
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
