"""Every public module states its public names (``__all__``), and each one exists."""

import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _public_modules() -> list[str]:
    names = []
    for p in sorted((ROOT / "forcedist").rglob("*.py")):
        parts = p.relative_to(ROOT).with_suffix("").parts
        if any(part.startswith("_") for part in parts if part != "__init__"):
            continue  # private modules (_jax), __main__
        module = ".".join(parts).removesuffix(".__init__")
        if module != "forcedist.control":  # a namespace of modules that imports nothing
            names.append(module)
    return names


@pytest.mark.parametrize("name", _public_modules())
def test_public_module_lists_its_names(name):
    module = importlib.import_module(name)
    assert isinstance(getattr(module, "__all__", None), list), f"{name} has no __all__"
    missing = [n for n in module.__all__ if not hasattr(module, n)]
    assert not missing, f"{name}.__all__ names what it does not define: {missing}"
