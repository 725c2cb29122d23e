"""What importing a module loads: the control loop needs no plotting library."""

import subprocess
import sys

import pytest


def _loaded(statement: str, modules: list[str]) -> list[str]:
    """The ``modules`` in sys.modules after ``statement`` in a fresh interpreter."""
    code = f"import sys\n{statement}\nprint(' '.join(m for m in {modules!r} if m in sys.modules))"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return run.stdout.split()


@pytest.mark.parametrize(
    "statement",
    ["import forcedist.control.loop", "from forcedist.control.tendon import TendonController"],
)
def test_the_loop_does_not_load_matplotlib(statement):
    assert _loaded(statement, ["matplotlib"]) == []


def test_the_check_sees_a_loaded_module():
    assert _loaded("import forcedist.control.simulations", ["matplotlib"]) == ["matplotlib"]
