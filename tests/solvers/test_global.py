"""The certified global solver of (7.6) (``global``): its bounds, its certificate, dense scans of
the one kernel coordinate of the 3-tendon example finger, and SCIP as an independent check.
Measured: 33 s in the full suite (CI, 2026-12-18: 2 cores, two xdist workers, builds cached
by the files before it in its worker)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from forcedist.bench.suites import max_torque_along
from forcedist.judging import judge
from forcedist.kernel import Problem, is_local_minimum, root_box
from forcedist.models import get_model
from forcedist.problem import Request, Status
from forcedist.sampling import random_requests
from forcedist.solve import make_solver
from forcedist.spring_bounds import law_bounds
from forcedist.springs import PiecewiseSpring, QuadraticSpring

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
FINGER = str(EXAMPLES / "finger-3t" / "hand.toml")
SHEATH = str(EXAMPLES / "sheath-hand" / "hand.toml")


def certified_within(result, rel: float = 1e-6, abs_: float = 1e-9) -> bool:
    info = result.info
    return info["gap"] <= max(rel * abs(info["objective"]), abs_) and info["certified"]


def scan(prob: Problem, points: int = 20001) -> tuple[np.ndarray, np.ndarray]:
    """J on a uniform grid of the polytope's single kernel coordinate."""
    lo, hi, _ = root_box(prob)
    alpha = np.linspace(lo[0], hi[0], points)
    return alpha, np.array([prob.objective(np.array([a])) for a in alpha])


def scan_minima(alpha: np.ndarray, J: np.ndarray) -> list[int]:
    """Indices of the grid's local minima (the ends included)."""
    left = np.r_[True, J[1:] < J[:-1]]
    right = np.r_[J[:-1] < J[1:], True]
    return np.flatnonzero(left & right).tolist()


@pytest.mark.parametrize(
    "law",
    [
        QuadraticSpring(1000.0, 4.0e6),
        PiecewiseSpring.from_polynomial([0.0, 20000.0, -1.0e6], 0.009),
        get_model(SHEATH).springs[0],  # a calibration table
    ],
    ids=["quadratic", "softening-polynomial", "table"],
)
def test_spring_bands_enclose_the_law(law):
    """k(f) - s f lies in the computed band at every sampled force, for intervals that reach
    into the continuations below and above the calibrated range; the k, k', k'' ranges
    enclose the sampled values."""
    bounds = law_bounds(law)
    rng = np.random.default_rng(0)
    for _ in range(60):
        lo, hi = np.sort(rng.uniform(-20.0, 140.0, 2))
        f = np.linspace(lo, hi, 401)
        vals = np.array([bounds.at(x) for x in f])
        for s in (0.0, rng.normal(0.0, 300.0), (vals[-1, 0] - vals[0, 0]) / (hi - lo)):
            e_lo, e_hi = bounds.band(lo, hi, s)
            dev = vals[:, 0] - s * f
            assert e_lo <= dev.min() + 1e-9 and dev.max() <= e_hi + 1e-9
            # and tight: its ends are attained (the grid's extremes refined locally)
            for sign, end in ((1.0, e_lo), (-1.0, e_hi)):
                i = int(np.argmin(sign * dev))
                a, b = f[max(i - 1, 0)], f[min(i + 1, len(f) - 1)]
                best = minimize_scalar(
                    lambda x, s=s, sign=sign: sign * (bounds.at(x)[0] - s * x),
                    bounds=(a, b),
                    method="bounded",
                    options={"xatol": 1e-12},
                )
                attained = min(sign * dev[i], best.fun) if b > a else sign * dev[i]
                assert abs(attained - sign * end) <= 1e-7 * (1 + abs(end))
        for j, (a, b) in enumerate(bounds.derivative_ranges(lo, hi)):
            assert a <= vals[:, j].min() + 1e-9 and vals[:, j].max() <= b + 1e-9


def test_finger_has_one_kernel_coordinate_and_two_minima_on_some_requests():
    model = get_model(FINGER)
    assert model.kernel_dim == 1
    solver = make_solver("global", model)
    counts = []
    for req in random_requests(model, 12, seed=0):
        prob = solver.impl.problem(req.validated(model.n))
        counts.append(len(scan_minima(*scan(prob, 4001))))
    assert max(counts) >= 2 and min(counts) == 1


def test_global_matches_a_dense_scan_on_the_finger():
    """Kernel dimension 1: the certified optimum is the grid's minimum (to the grid's
    resolution), the lower bound is below every grid value, and every local minimum of the
    grid is one the solver reported."""
    model = get_model(FINGER)
    solver = make_solver("global", model)
    multimodal = 0
    for req in random_requests(model, 10, seed=0):
        result = solver.run(req)
        assert result.status == Status.SOLVED and certified_within(result)
        prob = solver.impl.problem(req.validated(model.n))
        alpha, J = scan(prob)
        J_star = result.metrics.objective
        assert result.info["lower_bound"] <= J.min() + 1e-12
        assert J_star <= J.min() + 1e-9 * (1 + J.min())
        # the grid spacing is ~1e-2 N: the grid minimum is within 1e-6 relative of J*
        assert J.min() - J_star <= 1e-6 * J_star
        grid = sorted(J[i] for i in scan_minima(alpha, J))
        found = result.info["minima"]
        assert len(found) == len(grid)
        assert np.allclose(found, grid, rtol=1e-5)
        multimodal += len(grid) > 1
    assert multimodal >= 3


def test_two_minimum_request_local_solvers_miss():
    """finger-3t, request 3 of seed 0: IPOPT from mid-range and the single-start real-time
    solver end in the other minimum (6.5 % above); the global solver returns the global one."""
    model = get_model(FINGER)
    req = random_requests(model, 4, seed=0)[3]
    best = make_solver("global", model).run(req)
    assert len(best.info["minima"]) == 2
    single = make_solver("realtime", model, options={"multistart": False})
    for local in (make_solver("ipopt", model).run(req), single.run(req)):
        J = local.metrics.objective
        assert local.success and 1.05 * best.metrics.objective < J
        assert abs(J - best.info["minima"][1]) <= 1e-6 * J


def _finger_requests() -> list:
    """The example finger's two requests (``two-minima``, a full K_des) and 20 random ones."""
    model = get_model(FINGER)
    lines = (EXAMPLES / "finger-3t" / "requests.jsonl").read_text().splitlines()
    shipped = [json.loads(x) for x in lines]
    return [
        *(Request(np.array(r["tau"]), np.array(r["K_des"]), id=r["id"]) for r in shipped),
        *random_requests(model, 20, seed=0),
    ]


@pytest.mark.parametrize("solver", ["realtime", "c:realtime"])
@pytest.mark.parametrize("hand", [FINGER, SHEATH], ids=lambda h: Path(h).parent.name)
def test_realtime_reaches_the_certified_optimum(solver, hand):
    """The multi-start real-time solver, in Python and as compiled C, returns the certified
    global optimum (within the bench's 1e-6 relative, 1e-9 absolute) on requests with two or
    more local minima: the example finger's ``two-minima`` request and the multimodal ones
    among seeded random requests of the two small example hands (several of which the
    single-start solver misses)."""
    model = get_model(hand)
    requests = _finger_requests() if hand == FINGER else random_requests(model, 16, seed=0)
    best, rt = make_solver("global", model), make_solver(solver, model)
    single = make_solver("realtime", model, options={"multistart": False})
    multimodal = single_misses = 0
    for req in requests:
        ref = best.run(req)
        if len(ref.info["minima"]) < 2:
            continue
        multimodal += 1
        J_star, tol = ref.metrics.objective, max(1e-6 * ref.metrics.objective, 1e-9)
        single_misses += single.run(req).metrics.objective - J_star > tol
        ours = rt.run(req)
        assert ours.status == Status.SOLVED, req.id
        assert ours.optimality in ("local", "certified"), req.id
        assert ours.metrics.objective - J_star <= tol, req.id
        assert ours.metrics.tau_error <= 1e-9 and ours.metrics.bound_violation == 0.0
    assert multimodal >= 6 and single_misses >= 2


@pytest.mark.parametrize(
    ("name", "count", "q_range"),
    [("awiwi-index", 3, 0.0), ("awiwi-thumb", 3, 0.4), (SHEATH, 6, 0.0), (FINGER, 6, 0.0)],
)
def test_lower_bound_never_above_a_feasible_objective(name, count, q_range):
    """On random requests, the certified lower bound is below J at the answer and at random
    feasible points (convex combinations of the polytope's extreme points); the answer is
    feasible, torque-exact and a verified local minimum."""
    model = get_model(name)
    solver = make_solver("global", model)
    rng = np.random.default_rng(1)
    for req in random_requests(model, count, seed=7, q_range=q_range):
        result = solver.run(req)
        assert result.success and certified_within(result)
        lb = result.info["lower_bound"]
        assert lb <= result.metrics.objective + 1e-12 * (1 + result.metrics.objective)
        prob = solver.impl.problem(req.validated(model.n))
        _, _, extremes = root_box(prob)
        for _ in range(200):
            weights = rng.dirichlet(np.ones(len(extremes)))
            f = prob.forces(weights @ np.array(extremes))
            f = np.clip(f, model.f_min, model.f_max)
            assert lb <= judge(model, req.validated(model.n), f).objective + 1e-9
        alpha = prob.W.T @ (result.f - prob.f0)
        assert is_local_minimum(prob, alpha)


def test_stop_at_the_node_limit_is_labelled():
    model = get_model("awiwi-index")
    req = random_requests(model, 1, seed=3)[0]
    options = {"max_nodes": 2, "linearized": False}  # the tree alone: it certifies this one
    result = make_solver("global", model, options=options).run(req)
    assert result.status == Status.ITERATION_LIMIT
    assert result.info["certified"] is False
    assert result.info["lower_bound"] <= result.metrics.objective
    assert result.info["gap"] > 0


def test_a_stopped_tree_is_certified_where_the_dual_bound_closes_the_gap():
    """Requests 2 and 3 of seed 3 stopped after one node, without the linearised bound: the
    real-time solver's dual bound at the answer certifies request 2 (the full tree needs 45
    nodes), with the full search's optimum; request 3 it does not (its dual bound is 0), which
    stays `iteration_limit`. Both bounds are below the full search's optimum."""
    model = get_model("awiwi-index")
    reqs = random_requests(model, 4, seed=3)
    stopped = make_solver("global", model, options={"max_nodes": 1, "linearized": False})
    full = make_solver("global", model, options={"linearized": False})
    for i, closes in ((2, True), (3, False)):
        result, reference = stopped.run(reqs[i]), full.run(reqs[i])
        assert reference.info["certified"] and reference.info["nodes"] > 1
        info = result.info
        assert info["stopped"] is True and info["nodes"] == 1
        assert info["certified"] is closes
        assert result.status == (Status.SOLVED if closes else Status.ITERATION_LIMIT)
        assert info["lower_bound"] == max(info["dual_bound"], info["lower_bound"])
        assert info["dual_bound"] <= reference.metrics.objective
        assert info["lower_bound"] <= reference.metrics.objective
        if closes:
            assert info["lower_bound"] == info["dual_bound"]
            assert certified_within(result)
            assert result.metrics.objective <= reference.metrics.objective + info["gap"]
        else:
            assert info["gap"] > max(1e-6 * info["objective"], 1e-9)


def torque_exact_objective(model, req, f):
    """The objective at f moved onto the torque's plane by the least-norm correction of the
    tendons off their bounds: SCIP's forces meet the torque only to its feasibility tolerance
    (2.5e-10 N m measured on awiwi-index), which put its objective 1.3e-8 below the optimum that
    a tree at gap 1e-12 certifies, and below the linearised bound. The moved forces must stay in
    bounds."""
    P = model.P(req.q)
    free = (f > model.f_min + 1e-6) & (f < model.f_max - 1e-6)
    moved = f.copy()
    moved[free] += np.linalg.lstsq(P[free].T, req.tau_des - P.T @ f, rcond=None)[0]
    assert np.all((moved >= model.f_min) & (moved <= model.f_max))
    assert np.allclose(P.T @ moved, req.tau_des, rtol=0, atol=1e-13)
    return judge(model, req.validated(model.n), moved).objective


@pytest.mark.parametrize(("name", "q_range"), [("awiwi-index", 0.0), ("awiwi-thumb", 0.3)])
def test_scip_agrees_with_the_branch_and_bound(name, q_range):
    """Two independent certificates: each solver's lower bound is below the other's objective
    (SCIP's at its forces made torque-exact), and the objectives agree to the gap tolerance."""
    model = get_model(name)
    ours, scip = make_solver("global", model), make_solver("scip", model)
    for req in random_requests(model, 2, seed=3, q_range=q_range):
        a, b = ours.run(req), scip.run(req)
        assert a.success and b.success and b.info["certified"]
        Ja, Jb = a.metrics.objective, b.metrics.objective
        assert a.info["lower_bound"] <= torque_exact_objective(model, req, b.f) + 1e-9
        assert b.info["lower_bound"] <= Ja + 1e-9
        assert abs(Ja - Jb) <= 1e-6 * Ja


@pytest.mark.parametrize("solver", ["global", "scip"])
def test_an_infeasible_torque_is_flagged_with_in_bounds_forces(solver):
    """1.2 times the largest feasible torque along a direction: `infeasible_torque` and the
    in-bounds forces closest to it, not a numerical failure."""
    model = get_model("awiwi-index")
    d = np.array([0.3, -0.5, 0.6, 0.2]) / np.linalg.norm([0.3, -0.5, 0.6, 0.2])
    req = Request(tau_des=1.2 * max_torque_along(model, None, d) * d, K_des=np.eye(model.n))
    result = make_solver(solver, model).run(req)
    assert result.status == Status.INFEASIBLE_TORQUE
    assert result.metrics.bound_violation == 0.0 and result.metrics.tau_error > 1e-3


def test_scip_refuses_piecewise_laws():
    from forcedist.errors import UsageError

    with pytest.raises(UsageError, match="quadratic springs"):
        make_solver("scip", get_model(SHEATH))


@pytest.mark.parametrize(
    ("solver", "label", "options"),
    [
        ("global", "certified", {}),
        ("ipopt", "local", {}),
        ("realtime", "certified", {}),  # by the box search
        ("realtime", "local", {"boxes": 0}),  # the Lagrangian bound alone leaves these local
        ("qp-affine", "none", {}),
    ],
)
def test_optimality_labels(solver, label, options):
    """Each answer says what is known of its optimality; a certified one carries the bound."""
    model = get_model("awiwi-index")
    for req in random_requests(model, 2, seed=2):
        result = make_solver(solver, model, options=options).run(req)
        assert result.optimality == label
        if label == "certified":
            assert result.lower_bound <= result.metrics.objective + 1e-12
            assert result.gap == pytest.approx(result.info["gap"])
        elif solver == "realtime":  # local, with the bound its starts reached (issue 22)
            assert result.lower_bound < result.metrics.objective
            assert result.gap == pytest.approx(result.metrics.objective - result.lower_bound)
        else:
            assert result.lower_bound is None and result.gap is None


def test_a_local_label_is_checked_not_taken_from_the_status():
    """The stationarity check behind "local": it accepts IPOPT's optimum and rejects an
    in-bounds, torque-exact point that is not stationary (between two polytope vertices); an answer
    that is not judged successful (IPOPT stopped after 2 iterations) is "none"."""
    model = get_model("awiwi-index")
    req = random_requests(model, 1, seed=3)[0].validated(model.n)
    solver = make_solver("ipopt", model)
    good = solver.run(req)
    assert solver._stationary(req, good.f)
    prob = solver._kernel.problem(req)
    _, _, extremes = root_box(prob)
    other = prob.forces(0.5 * (extremes[0] + extremes[1]))
    assert judge(model, req, other).feasible()
    assert not solver._stationary(req, other)
    stopped = make_solver("ipopt", model, options={"max_iter": 2}).run(req)
    assert stopped.status != Status.SOLVED and stopped.optimality == "none"


@pytest.mark.parametrize(
    "hand", ["awiwi-index", "awiwi-thumb", FINGER, SHEATH], ids=lambda h: Path(h).parent.name
)
def test_solve_cli_writes_bound_and_gap(tmp_path, hand):
    """``forcedist solve --solver global``: every line has the forces, the lower bound and
    the gap, labelled certified."""
    from forcedist.cli import main

    model = get_model(hand)
    source = Path(hand).parent / "requests.jsonl"
    if source.is_file():
        lines = source.read_text()
    else:
        lines = "".join(
            json.dumps({"id": r.id, "tau": r.tau_des.tolist(), "K_des": r.K_des.tolist()}) + "\n"
            for r in random_requests(model, 2, seed=5)
        )
    (tmp_path / "in.jsonl").write_text(lines)
    out = tmp_path / "out.jsonl"
    args = ["solve", "--model", hand, "--solver", "global", "-i", str(tmp_path / "in.jsonl")]
    assert main([*args, "-O", str(out)]) == 0
    records = [json.loads(x) for x in out.read_text().splitlines()]
    assert len(records) == len(lines.splitlines())
    for rec in records:
        assert rec["status"] == "solved" and rec["optimality"] == "certified"
        assert len(rec["f"]) == model.m
        assert rec["lower_bound"] <= rec["objective"] + 1e-12
        assert rec["gap"] <= max(1e-6 * rec["objective"], 1e-9)
