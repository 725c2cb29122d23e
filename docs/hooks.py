"""MkDocs hooks: the pages' generated parts, made at build time from the project itself.

- every ``results/**/*.md`` and figure becomes a page or file of the site under ``results/``
  (the reports the project's commands wrote, rendered as they are, never copied by hand);
  the notebooks are ``docs/notebooks/``, links to ``notebooks/*.ipynb`` (mkdocs-jupyter renders
  them as committed);
- the docstrings' Sphinx roles are shown as code (``:func:`make_solver``` as ``make_solver``);
- ``<!-- generated: NAME -->`` in a page is replaced by the table or text ``NAME`` below: the
  solver table from :data:`forcedist.solvers.REGISTRY`, the CLI reference from the argparse
  parser's ``format_help``, the firmware footprint from ``results/firmware/footprint.md``
  (written by ``make firmware-check``), ``section results/FILE.md#HEADING``: one section of
  a generated report, as the command wrote it, ``example examples/FILE``: a file of an example
  as it is committed, and ``models-check examples/FILE.toml``: what ``forcedist models --check``
  prints for that model, run at build time.
"""

from __future__ import annotations

import argparse
import os
import re
from collections.abc import Callable
from pathlib import Path

from mkdocs.config.defaults import MkDocsConfig
from mkdocs.structure.files import File, Files
from mkdocs.structure.pages import Page

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "results"
#: the footprint table, included in a page (not a page of its own)
FIRMWARE = RESULTS / "firmware"
EXAMPLES = ROOT / "examples"
#: the code-block language of an example file, by suffix
LANGUAGES = {".xml": "xml", ".toml": "toml", ".jsonl": "json", ".csv": "text"}
#: what the site takes from results/: the reports and the figures they show
RESULT_SUFFIXES = (".md", ".png")
#: the CLI reference's line width, the same wherever the docs are built
HELP_COLUMNS = "80"
#: ``<!-- generated: NAME -->`` or ``<!-- generated: NAME ARGUMENT -->``
PLACEHOLDER = re.compile(r"<!-- generated: ([a-z-]+)(?: (.+?))? -->")
HEADING = re.compile(r"^(#+) (.*)$")
#: a Sphinx role of the docstrings (``:func:`x```) as mkdocstrings renders it: the role's name
#: before the code, and a ``~`` that shortens the path
SPHINX_ROLE = re.compile(r":(?:func|class|mod|meth|attr|data|exc):<code>~?([^<]*)</code>")


def on_files(files: Files, config: MkDocsConfig) -> Files:
    for path in sorted(RESULTS.rglob("*")):
        if path.is_file() and path.suffix in RESULT_SUFFIXES and path.parent != FIRMWARE:
            uri = path.relative_to(ROOT).as_posix()
            files.append(File.generated(config, uri, abs_src_path=str(path)))
    return files


def solver_table() -> str:
    from forcedist.solvers import REGISTRY

    rows = [
        "| solver | aliases | formulations | optimality | what it is |",
        "|---|---|---|---|---|",
    ]
    for name, spec in sorted(REGISTRY.items()):
        aliases = ", ".join(f"`{a}`" for a in spec.aliases)
        formulations = ", ".join(f"({f})" for f in spec.formulations)
        summary = spec.summary.replace("|", "\\|")
        rows.append(f"| `{name}` | {aliases} | {formulations} | `{spec.optimality}` | {summary} |")
    return "\n".join(rows)


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def cli_reference() -> str:
    from forcedist.cli import build_parser

    os.environ["COLUMNS"] = HELP_COLUMNS
    parser = build_parser()
    parts = ["## `forcedist`", "", "```text", parser.format_help().rstrip(), "```"]
    for name, sub in _subcommands(parser).items():
        parts += ["", f"## `forcedist {name}`", "", "```text", sub.format_help().rstrip(), "```"]
    return "\n".join(parts)


def firmware_footprint() -> str:
    table = FIRMWARE / "footprint.md"
    if not table.is_file():
        return (
            '!!! note "Not measured in this checkout"\n\n'
            "    `make firmware-check` writes `results/firmware/footprint.md`; the table "
            "appears here once it has run."
        )
    return table.read_text(encoding="utf-8")


def report_section(where: str) -> str:
    """The body of the section titled HEADING in ``results/FILE.md`` (``FILE.md#HEADING``), to
    the next heading of its level or above; its figures' links made relative to the docs' top
    folder, where the pages that include a section are."""
    name, _, title = where.partition("#")
    path = ROOT / name
    if not path.resolve().is_relative_to(RESULTS) or not path.is_file():
        raise ValueError(f"{where}: not a file under results/")
    lines = path.read_text(encoding="utf-8").splitlines()
    headings = {i: HEADING.match(line) for i, line in enumerate(lines)}
    found = [(i, h) for i, h in headings.items() if h and h.group(2) == title]
    if not found:
        raise ValueError(f"{where}: no section titled {title!r}")
    start, heading = found[0]
    level = len(heading.group(1))
    body = []
    for line in lines[start + 1 :]:
        heading = HEADING.match(line)
        if heading and len(heading.group(1)) <= level:
            break
        body.append(line)
    folder = path.parent.relative_to(ROOT).as_posix()
    text = "\n".join(body).strip()
    return re.sub(r"!\[([^\]]*)\]\(([^/:)]+)\)", rf"![\1]({folder}/\2)", text)


def _example(where: str) -> Path:
    path = ROOT / where
    if not path.resolve().is_relative_to(EXAMPLES) or not path.is_file():
        raise ValueError(f"{where}: not a file under examples/")
    return path


def example_file(where: str) -> str:
    """The file ``examples/...`` as a code block under its name, as committed."""
    path = _example(where)
    text = path.read_text(encoding="utf-8").rstrip()
    return f"`{where}`:\n\n```{LANGUAGES.get(path.suffix, 'text')}\n{text}\n```"


def models_check(where: str) -> str:
    """``forcedist models --check examples/...toml`` as a code block: the command and the lines
    it prints (the same :func:`~forcedist.atlas.check.check_model` report), computed now."""
    from forcedist.atlas.check import check_model
    from forcedist.models import get_model

    model = get_model(_example(where))
    lines = check_model(model, None).lines(model.joints)
    return "```text\n$ forcedist models --check " + where + "\n" + "\n".join(lines) + "\n```"


GENERATORS: dict[str, Callable[..., str]] = {
    "solvers": solver_table,
    "cli": cli_reference,
    "firmware-footprint": firmware_footprint,
    "section": report_section,
    "example": example_file,
    "models-check": models_check,
}


def on_page_markdown(markdown: str, page: Page, config: MkDocsConfig, files: Files) -> str:
    def fill(match: re.Match[str]) -> str:
        name, argument = match.group(1), match.group(2)
        if name not in GENERATORS:
            raise ValueError(f"{page.file.src_uri}: no generator named {name!r}")
        return GENERATORS[name](argument) if argument else GENERATORS[name]()

    return PLACEHOLDER.sub(fill, markdown)


def on_page_content(html: str, page: Page, config: MkDocsConfig, files: Files) -> str:
    return SPHINX_ROLE.sub(r"<code>\1</code>", html)
