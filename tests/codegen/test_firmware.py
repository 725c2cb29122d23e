"""Firmware-ready C (issue 14): CasADi's output made warning-free by marking its calling
convention's parameters used, the stack bound from GCC call graphs, the Cortex-M7 footprint in
the package README. The emulated-board run is ``make firmware-check`` (firmware/check.py)."""

from __future__ import annotations

import shutil
import subprocess

import casadi as ca
import pytest

from forcedist.codegen import generate
from forcedist.codegen.firmware import (
    STRICT_CFLAGS,
    cross_compiler_available,
    footprint,
    mark_parameters_used,
    worst_stack,
)
from forcedist.models import get_model

COMPILERS = [cc for cc in ("cc", "clang") if shutil.which(cc)]


@pytest.fixture(scope="module")
def casadi_source(tmp_path_factory):
    """CasADi's C of two small functions: one uses its work vector, one neither iw nor w."""
    x = ca.SX.sym("x", 3)
    cg = ca.CodeGenerator("small.c", {"with_header": True})
    cg.add(ca.Function("small_sum", [x], [ca.sum1(ca.exp(x))]))
    cg.add(ca.Function("small_first", [x], [x[0]]))
    out = tmp_path_factory.mktemp("casadi")
    cg.generate(f"{out}/")
    return out, (out / "small.c").read_text()


def _compile(cc, path):
    return subprocess.run(
        [cc, *STRICT_CFLAGS, "-c", str(path), "-o", "/dev/null"], capture_output=True, text=True
    )


def test_mark_parameters_used_only_adds_casts(casadi_source):
    _, source = casadi_source
    marked = mark_parameters_used(source)
    added = [line for line in marked.splitlines() if line.startswith("  (void)")]
    # per function: its body, its wrapper and its release(mem)
    assert added.count("  (void)arg; (void)res; (void)iw; (void)w; (void)mem;") == 4
    assert added.count("  (void)mem;") == 2
    kept = [line for line in marked.splitlines() if not line.startswith("  (void)")]
    assert kept == source.splitlines()


@pytest.mark.parametrize("cc", COMPILERS)
def test_marked_source_compiles_with_strict_flags(casadi_source, cc):
    """The raw CasADi output fails -Wextra -Werror (unused parameters); the marked one passes."""
    out, source = casadi_source
    raw = _compile(cc, out / "small.c")
    assert raw.returncode != 0 and "unused parameter" in raw.stderr
    (out / "small_marked.c").write_text(mark_parameters_used(source))
    marked = _compile(cc, out / "small_marked.c")
    assert marked.returncode == 0, marked.stderr


def test_mark_parameters_used_rejects_an_unknown_format():
    with pytest.raises(RuntimeError, match="no CasADi function definition"):
        mark_parameters_used("int f(int a) {\n  return a;\n}\n")


def _graph(tmp_path, text):
    path = tmp_path / "g.ci"
    path.write_text('graph: { title: "g.c"\n' + text + "}\n")
    return [path]


def test_worst_stack_takes_the_deepest_chain(tmp_path):
    graph = _graph(
        tmp_path,
        'node: { title: "solve" label: "solve\\ng.c:1:5\\n100 bytes (static)" }\n'
        'node: { title: "a" label: "a\\ng.c:2:5\\n40 bytes (static)" }\n'
        'node: { title: "g.c:b.constprop.0" label: "b\\ng.c:3:5\\n300 bytes (static)" }\n'
        'node: { title: "c" label: "c\\ng.c:4:5\\n8 bytes (static)" }\n'
        'node: { title: "exp" label: "exp\\nmath.h:1:1" shape : ellipse }\n'
        'edge: { sourcename: "solve" targetname: "a" label: "g.c:1:9" }\n'
        'edge: { sourcename: "solve" targetname: "g.c:b.constprop.0" label: "g.c:1:9" }\n'
        'edge: { sourcename: "a" targetname: "c" label: "g.c:2:9" }\n'
        'edge: { sourcename: "c" targetname: "exp" label: "g.c:4:9" }\n',
    )
    assert worst_stack(graph, "solve") == (400, ("exp",))
    assert worst_stack(graph, "a") == (48, ("exp",))


@pytest.mark.parametrize(
    ("nodes", "message"),
    [
        (
            'node: { title: "solve" label: "solve\\ng.c:1:5\\n16 bytes (static)" }\n'
            'node: { title: "a" label: "a\\ng.c:2:5\\n8 bytes (static)" }\n'
            'edge: { sourcename: "solve" targetname: "a" }\n'
            'edge: { sourcename: "a" targetname: "solve" }\n',
            "recursion",
        ),
        ('node: { title: "solve" label: "solve\\ng.c:1:5\\n16 bytes (dynamic)" }\n', "dynamic"),
    ],
)
def test_worst_stack_refuses_unbounded_stacks(tmp_path, nodes, message):
    with pytest.raises(RuntimeError, match=message):
        worst_stack(_graph(tmp_path, nodes), "solve")


@pytest.mark.skipif(
    not cross_compiler_available(), reason="needs arm-none-eabi-gcc (make firmware-check)"
)
def test_readme_states_the_cortex_m7_footprint(tmp_path):
    """The README's footprint section is a fresh measurement of the package: the objects' bss is
    the static workspace, which holds at least the CasADi work vector (8-byte doubles). The
    library functions it calls are libm's sqrt and log, and not exp (the quadratic law's branch
    below f_min, decided away in every function), fmin or fmax (comparisons instead)."""
    pkg = generate(get_model("awiwi-index"), "realtime", tmp_path)
    measured = footprint(tmp_path, pkg.prefix)
    assert measured.markdown(pkg.prefix) in pkg.directory.joinpath("README.md").read_text()
    objects = measured.objects
    assert objects["fd.c"].bss == measured.workspace_bytes
    assert objects["fd_casadi.c"].bss == objects["fd_casadi.c"].data == 0
    sz_w = max(f.sz_w() for f in pkg.functions.functions())
    assert measured.workspace_bytes >= 8 * sz_w
    assert measured.linked.flash > objects["fd_casadi.c"].text
    assert 0 < measured.stack_bytes < 64 * 1024
    assert {"log", "sqrt"} <= set(measured.stack_leaves)
    assert not {"exp", "fmin", "fmax"} & set(measured.stack_leaves)
