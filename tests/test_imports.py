"""What importing a module or running a command loads: the CLI and the solvers that do not use
JAX never import it (its backend is built at import), the control loop needs no plotting
library."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "requests.jsonl"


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


@pytest.mark.parametrize(
    "statement",
    [
        "import forcedist.cli",
        "from forcedist.cli import build_parser; build_parser()",  # forcedist --help
        "import forcedist.solvers, forcedist.codegen, forcedist.bench.runner",
        f"from forcedist.cli import main; main(['solve', '--solver', 'realtime', '--input', "
        f"{str(EXAMPLE)!r}, '--output', '/dev/null'])",
    ],
)
def test_jax_loads_only_where_used(statement):
    assert _loaded(statement, ["jax"]) == []


def test_the_jax_solver_loads_jax():
    statement = (
        "from forcedist import get_model, make_solver\n"
        "make_solver('gradient-jax', get_model('awiwi-index'), '7.7')"
    )
    assert _loaded(statement, ["jax"]) == ["jax"]
