"""Generated C round trip (issue 5): generate, compile with the strict flags, load with ctypes,
compare with the Python driver of the same functions; the package's make targets; a fuzz run of
hostile inputs in C; the registered ``c:`` solvers; the timing program.
Measured: 73 s in the full suite (CI, 2026-12-18: 2 cores, two xdist workers, builds cached
by the files before it in its worker)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from forcedist.bench.config import load_config
from forcedist.bench.suites import make_suite
from forcedist.cli import main
from forcedist.codegen import c_timing, generate
from forcedist.codegen.build import CompiledLibrary, compile_library
from forcedist.exported.driver import STATUS_CODES
from forcedist.models import get_model
from forcedist.problem import Request, Status
from forcedist.sampling import random_requests
from forcedist.solve import make_solver

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler (cc)")
#: a hand whose tendons wrap spheres and cylinders, with side sites and a pulley (issue 21)
WRAPPED = str(Path(__file__).resolve().parents[2] / "examples/mjcf-wrapped-finger/finger.toml")


@pytest.fixture(scope="session", autouse=True)
def _cache(tmp_path_factory):
    """The c: solvers cache their packages in a fresh folder, not in ~/.cache."""
    mp = pytest.MonkeyPatch()
    mp.setenv("FORCEDIST_CACHE", str(tmp_path_factory.mktemp("cache")))
    yield
    mp.undo()


@pytest.fixture(scope="session")
def compiled(tmp_path_factory):
    """(package, library) per (model, solver), generated and compiled once."""
    built = {}

    def get(model_name: str, solver: str):
        """``solver`` a name, or ``single`` for the single-start ``realtime``."""
        if (model_name, solver) not in built:
            out = tmp_path_factory.mktemp(f"{Path(model_name).stem}-{solver}")
            name, options = (
                ("realtime", {"multistart": False}) if solver == "single" else (solver, {})
            )
            pkg = generate(get_model(model_name), name, out, options)
            compile_library(pkg)  # -std=c99 -O2 -Wall -Wextra -Werror -pedantic
            built[model_name, solver] = pkg, CompiledLibrary(pkg)
        return built[model_name, solver]

    return get


def suite(model, count, seed):
    return random_requests(model, count, seed, q_range=0.0 if model.constant_coupling else 0.4)


@pytest.mark.parametrize(
    ("model_name", "count", "solver"),
    [
        ("awiwi-index", 60, "realtime"),
        ("awiwi-thumb", 30, "realtime"),
        ("awiwi-index", 20, "active-set"),
        ("awiwi-thumb", 10, "active-set"),
        ("awiwi-thumb", 20, "single"),
        pytest.param(WRAPPED, 6, "realtime", id="mjcf-wrapped-finger-6-realtime"),
    ],
)
def test_realtime_round_trip(compiled, model_name, count, solver):
    """Seeded requests, cold and warm-started from the previous answer, plus an infeasible
    torque: the C forces equal the Python driver's within 1e-9 N, with the same statuses and
    the same certificate (label, lower bound and gap to rounding; either local method of the
    exact solver, and the single start: its C driver has no further start's functions). Both
    labels occur."""
    pkg, lib = compiled(model_name, solver)
    model = pkg.model
    requests = suite(model, count, seed=30)
    requests.append(Request(requests[0].tau_des * 100, requests[0].K_des, requests[0].q))
    previous, labels = None, set()
    for req in requests:
        q = model.q_nominal if req.q is None else req.q
        for prev in (None, previous):
            py = pkg.functions.run(req.tau_des, req.K_des, q, prev)
            f_c, code_c, it_c, _ = lib.solve(req.tau_des, req.K_des, q, prev)
            np.testing.assert_allclose(f_c, py.f, atol=1e-9, rtol=0)
            assert (code_c, it_c) == (py.code, py.iterations)
            certified, lower, gap = lib.certificate()
            assert certified == py.certified
            for c_value, py_value in ((lower, py.lower_bound), (gap, py.gap)):
                assert c_value == py_value or abs(c_value - py_value) <= 1e-9 * (1 + abs(lower))
            labels.add(certified)
        previous = f_c
    assert code_c == 1 and not certified and lower == -np.inf  # the infeasible torque, last
    assert labels == {True, False}


@pytest.mark.parametrize(
    ("model_name", "solver"),
    [("awiwi-index", "realtime"), ("awiwi-thumb", "realtime"), ("awiwi-index", "active-set")],
)
def test_closest_torque_fallback_in_c(compiled, model_name, solver):
    """Infeasible torques (the bench's kind: 1.05-1.5 times the largest feasible torque along a
    random direction): the C answer is the Python driver's within 1e-9 N, in bounds, status
    infeasible_torque, with the smallest 2-norm torque error in the box (SciPy's BVLS)."""
    pkg, lib = compiled(model_name, solver)
    model = pkg.model
    params = {**load_config().suite("random"), "n": 12, "infeasible_share": 1.0}
    for case in make_suite("random", model, params, seed=35).cases:
        req = case.request
        q = model.q_nominal if req.q is None else req.q
        f_c, code_c, _, used_fallback = lib.solve(req.tau_des, req.K_des, q, None)
        f_py, code_py = pkg.functions.run(req.tau_des, req.K_des, q, None)[:2]
        np.testing.assert_allclose(f_c, f_py, atol=1e-9, rtol=0)
        assert code_c == code_py == 1 and used_fallback
        assert np.all((f_c >= model.f_min) & (f_c <= model.f_max))
        P = model.P(q)
        scale = 1.0 / np.abs(P).max()
        box = (model.f_min, model.f_max)
        best = lsq_linear(scale * P.T, scale * req.tau_des, box, method="bvls", tol=1e-15)
        ours, ref = (
            np.linalg.norm(P.T @ f_c - req.tau_des),
            np.linalg.norm(P.T @ best.x - req.tau_des),
        )
        assert ref * (1 - 1e-9) <= ours <= ref * (1 + 1e-8)


def test_gradient_round_trip(compiled):
    """Algorithm 2 (1000 iterations of accept/reject decisions) in C and in Python agree."""
    pkg, lib = compiled("awiwi-index", "gradient")
    model = pkg.model
    codes = set()
    for req in suite(model, 6, seed=31):
        f_py, code_py = pkg.functions.run(req.tau_des, req.K_des, model.q_nominal, None)[:2]
        f_c, code_c, it_c, _ = lib.solve(req.tau_des, req.K_des, model.q_nominal, None)
        np.testing.assert_allclose(f_c, f_py, atol=1e-9, rtol=0)
        assert code_c == code_py and it_c == pkg.functions.max_iter
        assert np.all((f_c >= model.f_min) & (f_c <= model.f_max))
        codes.add(code_c)
    assert 0 in codes  # some solved, not only fallbacks


def test_example_builds_and_matches_its_test_vectors(compiled):
    """`make run` with the package's own Makefile: the strict flags, then main.c on the test
    vectors (Python answers, incl. warm start, infeasible torque, NaN and 1e308 input)."""
    pkg, _ = compiled("awiwi-thumb", "realtime")
    done = subprocess.run(["make", "-s", "run"], cwd=pkg.directory, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    lines = (pkg.directory / "test_vectors.txt").read_text().splitlines()
    assert f"{len(lines)}/{len(lines)} test vectors match" in done.stdout


def _hostile(model, count: int, rng) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random requests, a third of them spoiled: NaN, +-Inf, +-1e308 entries, negative or
    asymmetric stiffness, torques up to 1e11 Nm, absurd joint positions."""
    n = model.n
    tau = rng.normal(size=(count, n)) * 10.0 ** rng.uniform(-3, 1, (count, 1))
    A = rng.normal(size=(count, n, n))
    K = np.einsum("bij,bkj->bik", A, A) * 10.0 ** rng.uniform(-2, 2, (count, 1, 1))
    q = rng.uniform(-0.5, 0.5, (count, n))
    kind = rng.integers(0, 9, count)
    for i in np.flatnonzero(kind > 0):
        target = (tau, K, q)[rng.integers(0, 3)][i].reshape(-1)
        j = rng.integers(0, target.size)
        match kind[i]:
            case 1:
                target[j] = np.nan
            case 2:
                target[j] = rng.choice([np.inf, -np.inf])
            case 3:
                target[j] = rng.choice([1e308, -1e308])
            case 4:
                K[i] = -K[i]
            case 5:
                tau[i] *= 10.0 ** rng.uniform(2, 11)
            case 6:
                K[i, 0, -1] += 1.0
            case 7:
                q[i] *= 10.0 ** rng.uniform(1, 11)
    return tau, K, q


@pytest.mark.parametrize(
    ("model_name", "count", "solver"),
    [
        ("awiwi-index", 100_000, "realtime"),
        ("awiwi-thumb", 30_000, "realtime"),
        ("awiwi-index", 30_000, "active-set"),
    ],
)
def test_fuzz_hostile_inputs(compiled, model_name, count, solver):
    """Batched C calls on hostile inputs: no crash, finite forces inside the limits, a status
    for each, the iteration cap never exceeded; then per-call hostile previous forces."""
    pkg, lib = compiled(model_name, solver)
    model, rng = pkg.model, np.random.default_rng(32)
    tau, K, q = _hostile(model, count, rng)
    forces, codes, iterations = lib.solve_batch(tau, K, q)
    assert np.all(np.isfinite(forces))
    assert np.all((forces >= model.f_min) & (forces <= model.f_max))
    assert set(np.unique(codes)) <= set(range(len(STATUS_CODES)))
    assert iterations.max() <= pkg.functions.max_iter
    statuses = {STATUS_CODES[c] for c in codes}
    assert {Status.SOLVED, Status.INFEASIBLE_TORQUE, Status.INVALID_INPUT} <= statuses
    prev_kinds = [np.nan, np.inf, -1e308, 1e308, model.f_max[0] + 1.0, -1.0]
    for i in range(600):
        prev = rng.uniform(model.f_min, model.f_max)
        prev[rng.integers(0, model.m)] = prev_kinds[i % len(prev_kinds)]
        f, code, its, _ = lib.solve(tau[i], K[i], q[i], prev)
        assert np.all(np.isfinite(f)) and np.all((f >= model.f_min) & (f <= model.f_max))
        assert 0 <= code < len(STATUS_CODES) and its <= pkg.functions.max_iter


def test_registered_c_solver_matches_python():
    """`c:realtime` through make_solver (generated, compiled, cached, loaded): the same answers
    as `realtime` through the same BoundSolver, one at a time and batched."""
    model = get_model("awiwi-index")
    c_solver, py_solver = make_solver("c:realtime", model), make_solver("realtime", model)
    requests = suite(model, 20, seed=33)
    for req in requests:
        a, b = c_solver.run(req), py_solver.run(req)
        np.testing.assert_allclose(a.f, b.f, atol=1e-9, rtol=0)
        assert a.status == b.status and a.metrics.bound_violation == 0.0
    F, statuses = c_solver.impl.solve_batch(requests)
    F_py, statuses_py = py_solver.impl.solve_batch(requests)
    np.testing.assert_allclose(F, F_py, atol=1e-9, rtol=0)
    assert statuses == statuses_py
    assert (
        make_solver("c:realtime", model).impl.package.directory == c_solver.impl.package.directory
    )


@pytest.mark.parametrize("solver", ["realtime", "active-set"])
def test_c_timing_reports_latency_and_instruction_counts(solver):
    model = get_model("awiwi-index")
    requests = suite(model, 8, seed=34)
    infeasible = [Request(r.tau_des * 100, r.K_des, r.q) for r in requests[:3]]
    t = c_timing(model, solver, requests, repeats=20, infeasible=infeasible, warm=True)
    assert t["solver"] == f"c:{solver}" and t["requests"] == 8 and t["repeats"] == 20
    assert 0 < t["min_us"] <= t["median_us"] <= t["p99_us"] <= t["max_us"]
    assert t["iterations_max"] <= t["max_iter"]
    assert isinstance(t["cpu"], str) and t["cpu"]
    if shutil.which("valgrind"):
        assert 0 < t["instructions_max"] < t["instructions_worst_case"]
        # the worst-case build runs every iteration of both caps: above every real solve
        for key in ("infeasible", "warm"):
            assert 0 < t[f"instructions_{key}_median"] <= t[f"instructions_{key}_max"]
            assert t[f"instructions_{key}_max"] < t["instructions_worst_case"]
    else:
        assert t["instructions_max"] is t["instructions_infeasible_max"] is None


def test_cli_codegen(tmp_path, capsys):
    out = tmp_path / "pkg"
    assert (
        main(["codegen", "--model", "awiwi-index", "--solver", "realtime", "--out", str(out)]) == 0
    )
    assert (out / "fd.h").is_file() and (out / "fd_casadi.c").is_file()
    assert "int fd_solve(" in (out / "fd.h").read_text()
    out = tmp_path / "active-set"
    assert main(["codegen", "--solver", "active-set", "--out", str(out)]) == 0
    assert "active-set iteration" in (out / "fd.c").read_text()
    assert main(["codegen", "--solver", "ipopt", "--out", str(tmp_path / "x")]) == 2
    assert "cannot be exported" in capsys.readouterr().err
