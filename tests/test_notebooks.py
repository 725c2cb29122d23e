"""Every notebook runs without error, within its time limit, and its two forms are in sync.

The text form (``notebooks/*.py``, jupytext percent format) is the source; the paired
``.ipynb`` is committed with outputs stripped (``notebooks/jupytext.toml``; after an edit:
``jupytext --sync notebooks/*.py``). Each notebook is executed from its text form with nbclient
in a fresh kernel, with the notebook folder as working directory, and gets LIMIT_S seconds in
all: each cell may use what the previous cells left.

Measured: 124 s in the full suite (CI, 2026-12-18: 2 cores, two xdist workers, builds cached
by the files before it in its worker).
"""

from __future__ import annotations

import time
from pathlib import Path

import jupytext
import nbformat
import pytest
from nbclient import NotebookClient
from nbclient.exceptions import CellTimeoutError

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
SOURCES = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.py"))
LIMIT_S = 120.0  # the issue: each notebook runs in under 2 minutes on 2 cores


def test_the_four_notebooks_exist():
    names = [p.stem for p in SOURCES]
    assert names == [
        "01_formulations",
        "02_solver_comparison",
        "03_your_own_hand",
        "04_control_cascade",
    ]


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: p.stem)
def test_paired_ipynb_in_sync_and_stripped(source):
    text = jupytext.read(source)
    paired = nbformat.read(source.with_suffix(".ipynb"), as_version=4)
    assert [(c.cell_type, c.source) for c in paired.cells] == [
        (c.cell_type, c.source) for c in text.cells
    ], f"{source.name} and its .ipynb differ: run jupytext --sync notebooks/*.py"
    for cell in paired.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, "commit outputs stripped"


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: p.stem)
def test_notebook_runs(source):
    nb = jupytext.read(source)
    client = NotebookClient(
        nb,
        kernel_name="python3",
        resources={"metadata": {"path": str(NOTEBOOKS)}},
        allow_errors=False,
    )
    deadline = time.monotonic() + LIMIT_S
    with client.setup_kernel():
        for index, cell in enumerate(nb.cells):
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                pytest.fail(f"{source.name}: over {LIMIT_S:.0f} s before cell {index}")
            client.timeout = int(remaining) + 1
            try:
                client.execute_cell(cell, index)
            except CellTimeoutError:
                pytest.fail(f"{source.name}: over {LIMIT_S:.0f} s in cell {index}")
    outputs = [o for c in nb.cells for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    if any("matplotlib" in c.source for c in nb.cells if c.cell_type == "code"):
        check_figures_shown(source.name, outputs)


def check_figures_shown(name: str, outputs: list) -> None:
    """A notebook that plots shows images: at least one PNG, and no figure displayed as its
    text form only (``<Figure size ...>``, what a forced non-interactive backend gives)."""
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    text_only = [
        o
        for o in outputs
        if "image/png" not in o.get("data", {})
        and str(o.get("data", {}).get("text/plain", "")).startswith("<Figure size")
    ]
    assert images, f"{name} plots but shows no image"
    assert not text_only, f"{name}: {len(text_only)} figure(s) shown as text only"


def test_the_figure_check_fails_on_text_only_figures():
    text_only = nbformat.v4.new_output(
        "display_data", data={"text/plain": "<Figure size 900x1100 with 4 Axes>"}
    )
    image = nbformat.v4.new_output("display_data", data={"image/png": "iVBOR", "text/plain": "x"})
    with pytest.raises(AssertionError, match="shows no image"):
        check_figures_shown("nb", [text_only])
    with pytest.raises(AssertionError, match="text only"):
        check_figures_shown("nb", [image, text_only])
    check_figures_shown("nb", [image])
