"""Sections from other modules are optional: a missing module or function is a note."""

from forcedist.bench import extras
from forcedist.bench.runner import run_bench


def test_missing_module_is_a_note():
    fn, why = extras.provided("no_such_module_here", "c_timing")
    assert fn is None and "forcedist.no_such_module_here" in why


def test_missing_function_is_a_note():
    fn, why = extras.provided("bench", "no_such_function")
    assert fn is None and "no_such_function" in why


def test_present_function_is_returned():
    fn, why = extras.provided("bench", "run_bench")
    assert fn is run_bench and why == ""
