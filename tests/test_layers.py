"""No module imports from a layer above its own (the docs' "Conventions and layout" page describes).

Every ``forcedist`` import in the package source (module level or inside a function) is read
from the syntax tree and checked against the layer table below; a new top-level module or
package must be given a layer here.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: lowest first; a unit may import from its own layer and the ones below
LAYERS: list[set[str]] = [
    {
        "errors",
        "problem",
        "_jax",
        "backend",
        "springs",
        "model",
        "models",
        "machine",
        "version",
        "serialize",
        "validate",
        "interrupt",
        "solver_names",
    },
    {"formulations", "feasibility", "judging", "sampling", "symbolic", "options", "jsonl"},
    {"spring_bounds"},
    {"exported", "qp", "kernel"},
    {"codegen"},
    {"solvers"},
    {"solve"},
    {"batch", "atlas"},
    {"bench", "control"},
    {"cli", "__main__", "__init__"},
]
LAYER = {unit: i for i, units in enumerate(LAYERS) for unit in units}


def _sources() -> list[tuple[str, Path]]:
    """(unit, file): the unit is the first part below ``forcedist`` (``__init__`` for the
    package's own ``__init__.py``); ``formulations/`` is ``forcedist.formulations``."""
    out = [("formulations", p) for p in sorted((ROOT / "formulations").rglob("*.py"))]
    for p in sorted((ROOT / "forcedist").rglob("*.py")):
        rel = p.relative_to(ROOT / "forcedist")
        out.append((rel.parts[0].removesuffix(".py"), p))
    return out


def _imported_units(path: Path) -> set[str]:
    units = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module == "forcedist":  # from forcedist import x: x is the unit
                units |= {a.name if a.name in LAYER else "__init__" for a in node.names}
            elif node.module.startswith("forcedist."):
                units.add(node.module.split(".")[1])
        elif isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[0] == "forcedist":
                    units.add(parts[1] if len(parts) > 1 else "__init__")
    return units


SOURCES = _sources()


def test_every_unit_has_a_layer():
    assert {unit for unit, _ in SOURCES} <= set(LAYER), "give new modules a layer in LAYERS"


@pytest.mark.parametrize(
    ("unit", "path"), SOURCES, ids=[str(p.relative_to(ROOT)) for _, p in SOURCES]
)
def test_no_import_from_a_layer_above(unit, path):
    above = {u for u in _imported_units(path) if LAYER.get(u, len(LAYERS)) > LAYER[unit]}
    assert not above, f"{path.relative_to(ROOT)} ({unit}) imports from a layer above: {above}"


#: what a unit above the solvers may import from them: the registry, never a plugin's module
#: (shared maths lives below the solvers, e.g. :mod:`forcedist.kernel`)
SOLVER_FRONT = {"forcedist.solvers", "forcedist.solvers.registry"}


def _solver_modules(path: Path) -> set[str]:
    mods = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = (
            [node.module]
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module
            else [a.name for a in node.names]
            if isinstance(node, ast.Import)
            else []
        )
        mods |= {n for n in names if n.startswith("forcedist.solvers")}
    return mods


@pytest.mark.parametrize(
    ("unit", "path"),
    [(u, p) for u, p in SOURCES if LAYER[u] > LAYER["solvers"]],
    ids=[str(p.relative_to(ROOT)) for u, p in SOURCES if LAYER[u] > LAYER["solvers"]],
)
def test_no_solver_plugin_imported_from_above(unit, path):
    """The front, the batch, the bench, the control loop and the CLI reach solvers through
    the registry only."""
    plugins = _solver_modules(path) - SOLVER_FRONT
    assert not plugins, f"{path.relative_to(ROOT)} imports solver plugins: {plugins}"


def test_the_plugin_check_sees_plugin_imports(tmp_path):
    src = tmp_path / "x.py"
    src.write_text("from forcedist.solvers.branch_bound import search\nimport forcedist.solvers\n")
    assert _solver_modules(src) == {"forcedist.solvers.branch_bound", "forcedist.solvers"}


def test_the_check_sees_upward_imports(tmp_path):
    """The parser finds imports inside functions too (the check could otherwise pass
    vacuously)."""
    src = tmp_path / "x.py"
    src.write_text("def f():\n    from forcedist.solvers import get_solver\n    import forcedist\n")
    assert _imported_units(src) == {"solvers", "__init__"}
