"""One name per solver (issue 20 item 3): each solver has one canonical name, used for its
registration, its C export and (as ``c:<name>``) its compiled form; every other name is an
alias in one table that every entry point resolves through and ``forcedist solvers`` prints."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from forcedist import get_model, make_solver
from forcedist.bench.config import Profile, load_config
from forcedist.bench.harness import profiles
from forcedist.cli import main
from forcedist.exported import EXPORTS, active_set, export_key, interior_point, options
from forcedist.exported.realtime import RealtimeFunctions
from forcedist.formulations import get_formulation
from forcedist.formulations.base import StiffnessOptions
from forcedist.problem import Request
from forcedist.solver_names import SOLVER_ALIASES, canonical_solver
from forcedist.solvers import REGISTRY, get_solver
from forcedist.solvers.registry import register


@pytest.mark.parametrize(("alias", "name"), SOLVER_ALIASES.items())
def test_every_alias_is_its_solver_and_its_compiled_form(alias, name):
    assert get_solver(alias) is REGISTRY[name]
    assert alias in REGISTRY[name].aliases
    if f"c:{name}" in REGISTRY:
        assert get_solver(f"c:{alias}") is REGISTRY[f"c:{name}"]
    if name in EXPORTS:
        assert export_key(alias) == export_key(f"c:{alias}") == name


def test_the_exported_solvers_have_one_name_each():
    """The export key, the registered solver and the compiled solver share the name."""
    for key in EXPORTS:
        assert key in REGISTRY and f"c:{key}" in REGISTRY
        assert EXPORTS[key].name == key == canonical_solver(key)


@pytest.mark.parametrize("alias", ["kernel-interior-point", "interior-point"])
def test_an_alias_answers_as_the_canonical_name(alias):
    model = get_model("awiwi-index")
    request = Request(np.array([0.2, 0.1, 0.05, 0.02]), np.diag([3.0, 10.0, 3.0, 1.0]))
    canonical = make_solver("realtime", model).run(request)
    other = make_solver(alias, model)
    assert other.name == "realtime"
    np.testing.assert_array_equal(other.run(request).f, canonical.f)


def test_the_method_takes_the_solver_name_or_its_alias():
    model = get_model("awiwi-index")
    args = (model, get_formulation("7.6"), StiffnessOptions(), options.RealtimeOptions())
    by_name = RealtimeFunctions(*args, method="realtime")
    by_alias = RealtimeFunctions(*args, method="interior-point")
    assert type(by_name.iteration) is type(by_alias.iteration) is interior_point.BoxIP


def test_both_methods_share_one_options_class():
    assert interior_point.RealtimeOptions is active_set.RealtimeOptions is options.RealtimeOptions


def test_a_solver_cannot_be_registered_under_an_alias():
    with pytest.raises(ValueError, match="alias"):
        register("kernel-interior-point", formulations=("7.6",), options=object, summary="x")(
            type("Copy", (), {})
        )
    assert "kernel-interior-point" not in REGISTRY


def test_forcedist_solvers_prints_the_alias_table(capsys):
    assert main(["solvers"]) == 0
    out = capsys.readouterr().out
    section = out[out.index("\naliases") :].splitlines()[2:]
    assert [line.split() for line in section] == [[a, "=", n] for a, n in SOLVER_ALIASES.items()]


@pytest.mark.parametrize("solver", ["realtime", "kernel-interior-point"])
def test_a_bench_profile_may_name_any_name_of_its_solver(solver):
    cfg = load_config()
    profile = Profile("mine", solver, "7.6", {"max_iter": 30})
    cfg = dataclasses.replace(cfg, profiles=(profile,), extra_solvers=())
    found, notes = profiles(cfg)
    assert profile in found and not [n for n in notes if "mine" in n]
