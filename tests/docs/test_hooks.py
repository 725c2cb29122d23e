"""The docs' generated parts (docs/hooks.py) come from the project itself: the solver table
from the registry, the CLI reference from the parser, report sections cut from results/ as
the commands wrote them. Needs the docs extra (``make docs-check`` installs it)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

pytest.importorskip("mkdocs", reason="the docs extra is not installed (make docs-check)")

ROOT = Path(__file__).resolve().parents[2]


def load_hooks():
    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "docs" / "hooks.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_solver_table_lists_every_registered_solver() -> None:
    from forcedist.solvers import REGISTRY

    table = load_hooks().solver_table()
    rows = [line for line in table.splitlines() if line.startswith("| `")]
    assert len(rows) == len(REGISTRY)
    for name, spec in REGISTRY.items():
        assert f"| `{name}` |" in table
        assert f"`{spec.optimality}`" in table


def test_cli_reference_has_every_subcommand_help() -> None:
    from forcedist.cli import COMMANDS

    text = load_hooks().cli_reference()
    for name in COMMANDS:
        assert f"## `forcedist {name}`" in text
        assert f"usage: forcedist {name}" in text


def test_report_section_is_cut_from_the_file() -> None:
    hooks = load_hooks()
    report = ROOT / "results" / "random" / "report.md"
    lines = report.read_text().splitlines()
    start = lines.index("### Summary (awiwi-index)")
    end = next(i for i in range(start + 1, len(lines)) if lines[i].startswith("### "))
    expected = "\n".join(lines[start + 1 : end]).strip()
    assert hooks.report_section("results/random/report.md#Summary (awiwi-index)") == expected
    figures = hooks.report_section("results/random/report.md#Figures (awiwi-index)")
    assert "](results/random/latency_awiwi-index.png)" in figures


@pytest.mark.parametrize(
    "where", ["results/random/report.md#No such section", "README.md#Install", "../x.md#a"]
)
def test_report_section_refuses_what_is_not_a_section_of_results(where: str) -> None:
    with pytest.raises(ValueError):
        load_hooks().report_section(where)


def test_example_file_is_the_committed_file() -> None:
    where = "examples/mjcf-wrapped-finger/finger.xml"
    block = load_hooks().example_file(where)
    text = (ROOT / where).read_text().rstrip()
    assert block == f"`{where}`:\n\n```xml\n{text}\n```"


@pytest.mark.parametrize(
    "where", ["README.md", "examples/../README.md", "examples/no-such-file.toml", "examples"]
)
def test_example_file_refuses_what_is_not_a_file_of_examples(where: str) -> None:
    with pytest.raises(ValueError, match="not a file under examples/"):
        load_hooks().example_file(where)


def test_models_check_is_what_the_command_prints(capsys) -> None:
    from forcedist.cli import main

    where = "examples/mjcf-wrapped-finger/finger.toml"
    block = load_hooks().models_check(where)
    assert main(["models", "--check", str(ROOT / where)]) == 0
    printed = capsys.readouterr().out.strip()
    assert block == f"```text\n$ forcedist models --check {where}\n{printed}\n```"
