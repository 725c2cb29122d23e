"""The public API line: every name in ``forcedist.__all__`` is documented with an example in
its docstring, and the examples run (doctest); ``forcedist.judge`` is the function however the
package's submodules were imported, with no module-class swap in ``forcedist/__init__.py``."""

from __future__ import annotations

import doctest
import importlib
import types

import pytest

import forcedist

PUBLIC = [name for name in forcedist.__all__ if name != "__version__"]


@pytest.mark.parametrize("name", PUBLIC)
def test_public_name_has_a_running_example(name: str) -> None:
    obj = getattr(forcedist, name)
    finder = doctest.DocTestFinder(recurse=False)
    tests = [t for t in finder.find(obj, name, globs={}) if t.examples]
    assert tests, f"forcedist.{name} has no example in its docstring"
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    for test in tests:
        runner.run(test)
    assert runner.failures == 0, f"forcedist.{name}: {runner.failures} example(s) failed"


def test_judge_is_the_function_after_its_module_is_imported() -> None:
    importlib.import_module("forcedist.solve")  # imports the judge's module
    assert isinstance(forcedist.judge, types.FunctionType)
    assert forcedist.judge is importlib.import_module("forcedist.judging").judge
    assert type(forcedist) is types.ModuleType  # a plain module: no class swapped in


def test_package_docstring_example_runs() -> None:
    failures, attempted = doctest.testmod(forcedist)
    assert attempted > 0 and failures == 0
