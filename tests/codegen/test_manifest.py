"""The package's manifest (issue 20, item 4): what a generated package records of itself, and
the compiled cache keyed on it, reloaded without running CasADi's code generation."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import platform
import re
import shutil

import casadi
import numpy as np
import pytest

from forcedist.codegen import manifest, package
from forcedist.codegen.build import CompiledLibrary, compiled_package
from forcedist.errors import UsageError
from forcedist.exported import EXPORTS
from forcedist.exported.options import RealtimeOptions
from forcedist.formulations.base import StiffnessOptions
from forcedist.problem import Request
from forcedist.solve import make_solver
from forcedist.solvers.registry import REGISTRY
from forcedist.springs import QuadraticSpring
from forcedist.version import __version__

needs_cc = pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler (cc)")
WEIGHT = [[1.0, 2.0, 1.0, 1.0], [2.0, 1.0, 1.0, 1.0], [1.0, 1.0, 1.0, 1.0], [1.0, 1.0, 1.0, 3.0]]


class GeneratedError(Exception):
    """Raised by a CasADi code generator that a test forbids."""


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("FORCEDIST_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache" / "c"


@pytest.fixture
def generations(monkeypatch):
    """Counts the CasADi code generators made from now on (one per package written)."""
    made = []
    original = casadi.CodeGenerator

    def spy(*args, **kwargs):
        made.append(args[0])
        return original(*args, **kwargs)

    monkeypatch.setattr(casadi, "CodeGenerator", spy)
    return made


def forbid_generation(monkeypatch):
    def refuse(*args, **kwargs):
        raise GeneratedError(args[0])

    monkeypatch.setattr(casadi, "CodeGenerator", refuse)


def test_the_manifest_records_what_the_package_was_made_from(tmp_path, index):
    out = tmp_path / "pkg"
    options = {"max_iter": 25, "multistart": False, "weight": WEIGHT}
    package.generate(index, "realtime", out, options, prefix="ab", vectors=2, footprint=False)
    got = json.loads((out / manifest.MANIFEST).read_text())

    assert got["prefix"] == "ab"
    assert got["model"] == {
        "name": "awiwi-index",
        "sha256": manifest.model_hash(index),
        "argument": "awiwi-index",
    }
    assert got["solver"]["export"] == "realtime"
    assert got["solver"]["registered"] == EXPORTS["realtime"].name
    assert got["solver"]["registered"] in REGISTRY
    expected = dataclasses.asdict(RealtimeOptions(max_iter=25, multistart=False))
    assert got["solver"]["options"] == expected
    assert got["formulation"] == {"name": "7.6", "options": {"norm": "fro", "weight": WEIGHT}}
    assert got["versions"]["forcedist"] == __version__
    assert got["versions"]["casadi"] == casadi.CasadiMeta.version()
    assert got["versions"]["numpy"] == np.__version__
    assert got["versions"]["python"] == platform.python_version()

    # the flags are those the builds use
    makefile = (out / "Makefile").read_text()
    cflags = re.search(r"^CFLAGS \?= (.*)$", makefile, re.M)
    m7 = re.search(r"^M7_FLAGS = (.*)$", makefile, re.M)
    assert cflags and cflags.group(1).split() == got["flags"]["CFLAGS"]
    assert m7 and m7.group(1).split() == got["flags"]["M7_FLAGS"]
    cmake = re.search(
        r"target_compile_options\(ab PRIVATE (.*)\)", (out / "CMakeLists.txt").read_text()
    )
    assert cmake and cmake.group(1).split() == got["flags"]["target_compile_options"]

    # every other file of the package, by its hash; the file list names the manifest
    listed = (out / package.FILE_LIST).read_text().splitlines()[2:]
    assert listed == package.package_files("ab") and manifest.MANIFEST in listed
    assert sorted(got["files"]) == [n for n in listed if n != manifest.MANIFEST]
    for name, digest in got["files"].items():
        assert hashlib.sha256((out / name).read_bytes()).hexdigest() == digest, name


def test_the_model_hash_follows_the_definition(index):
    rebuilt = dataclasses.replace(index)  # another object of the same definition
    assert manifest.model_hash(rebuilt) == manifest.model_hash(index)
    stiffer = QuadraticSpring(index.springs[0].k0 * 1.001, index.springs[0].c)
    changed = [
        dataclasses.replace(index, f_max=index.f_max + 1.0),
        dataclasses.replace(index, springs=(stiffer, *index.springs[1:])),
        dataclasses.replace(index, name="awiwi-index-2"),
    ]
    hashes = {manifest.model_hash(m) for m in changed}
    assert len(hashes) == len(changed) and manifest.model_hash(index) not in hashes


@needs_cc
def test_a_warm_cache_reloads_without_generating(cache, monkeypatch, index):
    """``make_solver("c:...")`` generated the whole package (CasADi's C, the test vectors) on
    every call to hash its sources; now a cached build is found without generating C."""
    first = make_solver("c:realtime", index)
    forbid_generation(monkeypatch)
    again = make_solver("c:realtime", index)
    assert again.impl.package.directory == first.impl.package.directory
    recorded = json.loads((again.impl.package.directory / manifest.MANIFEST).read_text())
    assert recorded["model"]["sha256"] == manifest.model_hash(index)
    request = Request(np.array([0.1, 0.0, 0.05, 0.0]), np.eye(4))
    np.testing.assert_array_equal(again.run(request).f, first.run(request).f)
    # the Python side is still there when asked for, built without generating C
    assert again.impl.package.functions.max_iter == first.impl.package.functions.max_iter


@needs_cc
def test_a_changed_option_model_or_version_is_another_entry(cache, monkeypatch, index, thumb):
    make_solver("c:realtime", index)
    forbid_generation(monkeypatch)
    # the default spelled out: the same entry
    make_solver("c:realtime", index, options={"max_iter": 40})
    stiffer = QuadraticSpring(index.springs[0].k0 * 1.001, index.springs[0].c)
    misses = [
        lambda: make_solver("c:realtime", index, options={"max_iter": 30}),
        lambda: make_solver("c:realtime", index, options={"weight": WEIGHT}),
        lambda: make_solver("c:active-set", index),
        lambda: make_solver("c:realtime", thumb),
        lambda: make_solver("c:realtime", dataclasses.replace(index, f_min=index.f_min + 0.5)),
        lambda: make_solver(
            "c:realtime", dataclasses.replace(index, springs=(stiffer, *index.springs[1:]))
        ),
    ]
    for miss in misses:
        with pytest.raises(GeneratedError):
            miss()
    for name, value in [("source_hash", lambda: "edited"), ("version", lambda name: "3.0")]:
        with monkeypatch.context() as patch, pytest.raises(GeneratedError):
            patch.setattr(manifest, name, value)  # an edited checkout, another CasADi
            make_solver("c:realtime", index)


@needs_cc
def test_a_corrupted_library_is_rebuilt_and_then_reloaded(cache, generations, index):
    """The library's SHA-256 is still checked on the path that generates nothing (the library
    is not loaded before it is truncated: a loaded one would be truncated under its mapping)."""
    options = (index, "realtime", StiffnessOptions(), RealtimeOptions())
    pkg = compiled_package(*options)
    assert len(generations) == 1
    lib = pkg.directory / "libfd.so"
    lib.write_bytes(lib.read_bytes()[:1000])  # truncated
    with pytest.raises(UsageError, match="does not match its recorded hash"):
        CompiledLibrary(pkg)
    rebuilt = compiled_package(*options)
    assert rebuilt.directory == pkg.directory and len(generations) == 2
    make_solver("c:realtime", index)  # verified, loaded, nothing generated
    assert len(generations) == 2
