"""The lean ctypes path of the compiled solvers (issue 14, item 2): reused buffers give fresh
results, any array layout the old per-call conversions accepted gives the same answer, the
C driver's own input checks stay the validation, and the chunked two-thread batch equals one call
at a time."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from forcedist.codegen.build import CompiledLibrary, compiled_package
from forcedist.exported import resolve_export
from forcedist.exported.driver import STATUS_CODES, batch_arrays
from forcedist.problem import Request, Status
from forcedist.sampling import random_requests
from forcedist.solve import make_solver

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler (cc)")


@pytest.fixture(scope="module")
def library(tmp_path_factory, thumb):
    """The thumb (position-dependent coupling: q matters) compiled into a fresh cache."""
    mp = pytest.MonkeyPatch()
    mp.setenv("FORCEDIST_CACHE", str(tmp_path_factory.mktemp("cache")))
    r = resolve_export("realtime")
    yield CompiledLibrary(compiled_package(thumb, r.key, r.formulation_options, r.options))
    mp.undo()


@pytest.fixture(scope="module")
def requests(thumb):
    return [r.validated(thumb.n) for r in random_requests(thumb, 40, seed=41, q_range=0.4)]


def test_results_are_fresh_arrays(library, requests):
    """The output buffer is reused: each result is a copy that a later call leaves alone."""
    a, b = requests[0], requests[1]
    f_a = library.solve(a.tau_des, a.K_des, a.q, None)[0]
    kept = f_a.copy()
    f_b = library.solve(b.tau_des, b.K_des, b.q, None)[0]
    assert not np.shares_memory(f_a, f_b)
    np.testing.assert_array_equal(f_a, kept)
    assert not np.array_equal(f_a, f_b)


def test_any_layout_gives_the_same_answer(library, requests):
    """Lists, strided views and a Fortran-ordered K_des: the answer of contiguous arrays, bit
    for bit (the inputs are copied into the bound buffers, K_des column-major)."""
    r = requests[2]
    warm = library.solve(r.tau_des, r.K_des, r.q, None)[0]
    expected = library.solve(r.tau_des, r.K_des, r.q, warm)
    wide = np.zeros((2, r.tau_des.size))
    wide[0] = r.tau_des
    layouts = [
        (list(r.tau_des), r.K_des.tolist(), list(r.q), list(warm)),
        (wide[0], np.asfortranarray(r.K_des), r.q[::1], np.repeat(warm, 2)[::2]),
    ]
    for tau, K, q, prev in layouts:
        got = library.solve(tau, K, q, prev)
        np.testing.assert_array_equal(got[0], expected[0])
        assert got[1:] == expected[1:]


def test_the_driver_still_validates(library, requests):
    """No Python-side checks were added or dropped: NaN, absurd and asymmetric input reach the
    C driver, which answers invalid input with the safe forces (the previous ones here)."""
    r = requests[3]
    prev = library.solve(r.tau_des, r.K_des, r.q, None)[0]
    asymmetric = r.K_des.copy()
    asymmetric[0, 1] += 1.0
    for tau, K, q in [
        (np.full_like(r.tau_des, np.nan), r.K_des, r.q),
        (r.tau_des, r.K_des * 1e300, r.q),
        (r.tau_des, asymmetric, r.q),
        (r.tau_des, asymmetric.T, r.q),
    ]:
        f, code, _, _ = library.solve(tau, K, q, prev)
        assert STATUS_CODES[code] == Status.INVALID_INPUT
        np.testing.assert_array_equal(f, prev)


def test_a_wrong_shape_is_an_error_not_a_read_past_the_buffer(library, requests):
    r = requests[0]
    with pytest.raises(ValueError):
        library.solve(r.tau_des[:-1], r.K_des, r.q, None)


@pytest.mark.parametrize(("count", "threads", "chunk"), [(1, 2, 64), (37, 2, 8), (40, 3, 64)])
def test_chunked_batch_equals_one_at_a_time(library, requests, thumb, count, threads, chunk):
    tau, K, q = batch_arrays(thumb, requests[:count])
    F, codes, iterations = library.solve_batch(tau, K, q, threads=threads, chunk=chunk)
    assert F.shape == (count, thumb.m) and codes.shape == iterations.shape == (count,)
    for i in range(count):
        f, code, its, _ = library.solve(tau[i], K[i], q[i], None)
        np.testing.assert_array_equal(F[i], f)
        assert (codes[i], iterations[i]) == (code, its)
    again = library.solve_batch(tau, K, q, threads=1, chunk=count)
    np.testing.assert_array_equal(again[0], F)


def test_an_empty_batch(library, thumb):
    n = thumb.n
    F, codes, _ = library.solve_batch(np.empty((0, n)), np.empty((0, n, n)), np.empty((0, n)))
    assert F.shape == (0, thumb.m) and codes.shape == (0,)


def test_registered_solver_calls_the_lean_path(library, thumb, requests, monkeypatch):
    """`c:realtime` built through make_solver (the API and `forcedist solve`; the package from
    the fixture's cache) answers through CompiledLibrary.solve, warm start included."""
    solver = make_solver("c:realtime", thumb)
    assert solver.impl.package.directory == library.package.directory
    calls = []
    original = solver.impl.library.solve
    monkeypatch.setattr(
        solver.impl.library, "solve", lambda *a: calls.append(a[3] is not None) or original(*a)
    )
    r = requests[4]
    cold = solver.run(r)
    warm = solver.run(Request(r.tau_des, r.K_des, r.q), cold.f)
    assert calls == [False, True]
    np.testing.assert_array_equal(warm.f, original(r.tau_des, r.K_des, r.q, cold.f)[0])
