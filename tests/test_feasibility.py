"""Torque feasibility and exact feasibility (:mod:`forcedist.feasibility`) on cases with known
answers: the closest-torque LP and its error (which decides ``infeasible_torque``), the
epigraph LP, the mid-range start, the saturation repair and the status check."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from forcedist import make_solver
from forcedist.bench.suites import max_torque_along
from forcedist.feasibility import (
    TORQUE_TOL,
    checked_status,
    closest_torque_forces,
    exactly_feasible,
    fix_saturated,
    midrange_forces,
    minimise_max_abs,
    repair,
)
from forcedist.problem import Request, Status


def test_the_torque_tolerance_is_the_documented_value():
    assert TORQUE_TOL == 1e-9


def one_joint_beyond(model, factor: float = 1.5) -> np.ndarray:
    """A torque on joint 0 alone, ``factor`` times the largest feasible one."""
    e0 = np.eye(model.n)[0]
    return factor * max_torque_along(model, None, e0) * e0


def test_closest_torque_error_is_the_largest_joint_error(index):
    """A torque only joint 0 cannot reach: the error is the largest one over the joints (the
    other joints are met, or nearly), in-bounds forces, and no in-bounds forces do better."""
    P, tau = index.P(), one_joint_beyond(index)
    f, t = closest_torque_forces(index, P, tau)
    err = np.abs(P.T @ f - tau)
    assert t == float(err.max()) and t > 1e-3 and err.min() < t
    assert np.all(f >= index.f_min) and np.all(f <= index.f_max)
    rng = np.random.default_rng(0)
    for _ in range(200):
        g = rng.uniform(index.f_min, index.f_max)
        assert t <= np.abs(P.T @ g - tau).max()
    feasible = 0.5 * tau
    f, t = closest_torque_forces(index, P, feasible)
    assert t <= TORQUE_TOL and np.abs(P.T @ f - feasible).max() == t


def test_a_torque_beyond_one_joint_is_infeasible_for_the_solvers(index):
    """The decision of ``infeasible_torque`` (the error of the closest-torque LP): a torque
    that only one joint cannot reach is flagged, with the in-bounds closest forces."""
    req = Request(one_joint_beyond(index), np.eye(index.n))
    result = make_solver("qp-affine", index).run(req)
    assert result.status == Status.INFEASIBLE_TORQUE
    assert result.metrics.bound_violation == 0.0 and result.metrics.tau_error > 1e-3


def test_closest_torque_forces_are_clipped_into_the_bounds(index, monkeypatch):
    """The LP's answer may leave the bounds by its tolerance: the forces returned do not."""
    import forcedist.feasibility as feasibility

    P, tau = index.P(), one_joint_beyond(index)
    exact = minimise_max_abs(
        P.T, -tau, np.zeros((0, index.m)), np.zeros(0), index.f_min, index.f_max
    )
    assert exact is not None
    off = exact.copy()
    off[0], off[1] = index.f_min[0] - 1e-7, index.f_max[1] + 1e-7
    monkeypatch.setattr(feasibility, "minimise_max_abs", lambda *a, **k: off)
    f, t = closest_torque_forces(index, P, tau)
    assert f[0] == index.f_min[0] and f[1] == index.f_max[1]
    np.testing.assert_array_equal(f[2:], off[2:])
    assert t == np.abs(P.T @ f - tau).max()
    monkeypatch.setattr(feasibility, "minimise_max_abs", lambda *a, **k: None)
    with pytest.raises(RuntimeError, match=r"^torque feasibility LP failed$"):
        closest_torque_forces(index, P, tau)


def test_closest_torque_meets_feasible_torques_to_the_tolerance(index):
    """HiGHS's default primal tolerance (1e-7) would leave errors far above TORQUE_TOL on
    these; the LP's own tolerance is 1e-10."""
    rng = np.random.default_rng(5)
    P = index.P()
    for _ in range(20):
        g = rng.uniform(index.f_min, index.f_max)
        g[rng.random(index.m) < 0.4] = index.f_min[0]
        _, t = closest_torque_forces(index, P, P.T @ g)
        assert t <= TORQUE_TOL


def test_torques_at_the_edge_of_the_feasible_set_are_feasible(index):
    """Just inside the largest feasible torque along seeded directions (1 - 1e-9 of it): the
    LP meets them to TORQUE_TOL (HiGHS's default primal tolerance leaves up to 1.6e-9 Nm on
    some, which would flag them infeasible), the epigraph LP too when given the tolerance."""
    rng = np.random.default_rng(1)
    P = index.P()
    none = np.zeros((0, index.m)), np.zeros(0)
    for _ in range(40):
        d = rng.normal(size=index.n)
        d /= np.linalg.norm(d)
        for share in (1 - 1e-9, 1 - 1e-6):
            tau = share * max_torque_along(index, None, d) * d
            assert closest_torque_forces(index, P, tau)[1] <= TORQUE_TOL
            x = minimise_max_abs(P.T, -tau, *none, index.f_min, index.f_max, primal_tol=1e-10)
            assert x is not None
            f = np.clip(x, index.f_min, index.f_max)
            assert np.abs(P.T @ f - tau).max() <= TORQUE_TOL


def test_minimise_max_abs_with_and_without_equalities():
    """min max |x - c| over the box [0, 1]^2, then with x0 + x1 = 1; an empty set: None."""
    G, c, lb, ub = np.eye(2), np.array([2.0, 0.5]), np.zeros(2), np.ones(2)
    none = np.zeros((0, 2)), np.zeros(0)
    x = minimise_max_abs(G, -c, *none, lb, ub)
    assert x is not None and x[0] == pytest.approx(1.0) and abs(x[1] - 0.5) <= 1.0 + 1e-9
    # on x0 + x1 = 1 the error is max(1 + x1, |x1 - 0.5|): x = (1, 0)
    x = minimise_max_abs(G, -c, np.ones((1, 2)), np.ones(1), lb, ub, primal_tol=1e-10)
    assert x is not None and x == pytest.approx([1.0, 0.0], abs=1e-9)
    assert minimise_max_abs(G, -c, np.ones((1, 2)), np.array([3.0]), lb, ub) is None
    x = minimise_max_abs(np.eye(1), np.array([-0.25]), np.zeros((0, 1)), np.zeros(0), [0], [1])
    assert x is not None and x.shape == (1,) and x[0] == pytest.approx(0.25)
    with pytest.raises(ValueError):  # a bound per variable, or an error
        minimise_max_abs(G, -c, *none, lb, np.ones(3))


def test_fix_saturated_takes_integer_forces_and_accepts_the_tolerance_exactly():
    """Integer reference forces are forces; a torque error of exactly TORQUE_TOL is met (one
    tendon pinned at 0 for a torque of 1e-9), one of twice that is not."""
    P, lb, ub = box_problem()
    f, _ = fix_saturated(P, np.array([8.0, 3.0]), np.array([4, 4, 3]), lb, ub)
    np.testing.assert_array_equal(f, [4.0, 4.0, 3.0])
    one = np.ones((1, 1))
    f, rounds = fix_saturated(
        one, np.array([TORQUE_TOL]), np.array([5.0]), np.zeros(1), np.zeros(1)
    )
    assert rounds == 2 and f is not None and f.tolist() == [0.0]
    f, _ = fix_saturated(one, np.array([2 * TORQUE_TOL]), np.array([5.0]), np.zeros(1), np.zeros(1))
    assert f is None


def test_midrange_forces(index, thumb):
    """The torque exactly, and the smallest 2-norm change from mid-range forces (the change is
    orthogonal to the kernel), at q when given."""
    for model, q in ((index, None), (thumb, thumb.q_nominal + 0.2)):
        tau = np.linspace(-0.3, 0.4, model.n)
        f = midrange_forces(model, tau, q)
        P = model.P(q)
        assert np.abs(P.T @ f - tau).max() <= 1e-12
        _, W = model.torque_basis(q)
        change = f - 0.5 * (model.f_min + model.f_max)
        assert np.abs(W.T @ change).max() <= 1e-9 * np.abs(change).max()


def box_problem():
    """Two tendons pulling one joint (P = [1, 1]) and a third on another joint."""
    P = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    return P, np.zeros(3), np.full(3, 10.0)


def test_fix_saturated_fixes_the_worst_violation_then_recomputes():
    """tau = (14, 3) from f_ref = (9, 0, 0): the first correction is (11.5, 2.5, 3), tendon 0
    is fixed at 10 and the rest recomputed to (10, 4, 3): two rounds, exact and in bounds."""
    P, lb, ub = box_problem()
    tau = np.array([14.0, 3.0])
    f, rounds = fix_saturated(P, tau, np.array([9.0, 0.0, 0.0]), lb, ub)
    assert rounds == 2
    np.testing.assert_allclose(f, [10.0, 4.0, 3.0], atol=1e-12)
    same, r1 = fix_saturated(P, tau, np.array([9.0, 0.0, 0.0]), lb, ub, np.linalg.pinv(P.T))
    assert r1 == 2
    np.testing.assert_allclose(same, f, atol=1e-12)
    f, rounds = fix_saturated(P, np.array([8.0, 3.0]), np.array([4.0, 4.0, 3.0]), lb, ub)
    assert rounds == 1
    np.testing.assert_array_equal(f, [4.0, 4.0, 3.0])
    below, _ = fix_saturated(P, np.array([1.0, 3.0]), np.array([-2.0, 3.0, 3.0]), lb, ub)
    np.testing.assert_allclose(below, [0.0, 1.0, 3.0], atol=1e-12)


def test_fix_saturated_reports_a_torque_it_cannot_make():
    """The third tendon alone carries joint 1: beyond its bound no free tendon is left (None,
    after the rounds it took); a torque beyond both tendons of joint 0 likewise."""
    P, lb, ub = box_problem()
    f, rounds = fix_saturated(P, np.array([5.0, 12.0]), np.array([2.0, 3.0, 5.0]), lb, ub)
    assert f is None and rounds == 2
    f, rounds = fix_saturated(P, np.array([25.0, 1.0]), np.array([5.0, 5.0, 1.0]), lb, ub)
    assert f is None and rounds == 3


def test_repair_clips_then_restores_the_torque(index):
    P = index.P()
    pinv = np.linalg.pinv(P.T)
    g = np.full(index.m, 60.0)
    g[0] = index.f_max[0]
    tau = P.T @ g
    noisy = g + 1e-7 * np.sin(np.arange(index.m))
    noisy[0] = index.f_max[0] + 1e-6
    f = repair(index, P, tau, noisy, pinv)
    assert f is not None and exactly_feasible(index, P, tau, f)
    assert np.abs(f - g).max() < 1e-5
    corner = np.where(np.arange(index.m) % 2, index.f_min, index.f_max)
    tau = P.T @ corner
    f = repair(index, P, tau, corner + np.where(np.arange(index.m) % 2, -1.0, 1.0), pinv)
    assert f is not None and np.abs(f - corner).max() < 1e-9
    assert repair(index, P, 1.5 * tau, corner, pinv) is None


def test_exactly_feasible_at_the_edges(index):
    P = index.P()
    f = np.where(np.arange(index.m) % 2, index.f_min, index.f_max)
    tau = P.T @ f
    assert exactly_feasible(index, P, tau, f)
    e0 = np.eye(index.n)[0]
    assert exactly_feasible(index, P, tau + 0.9 * TORQUE_TOL * e0, f)
    assert not exactly_feasible(index, P, tau + 2 * TORQUE_TOL * e0, f)
    assert not exactly_feasible(index, P, tau - 2 * TORQUE_TOL * e0, f)
    for i, step in ((0, np.inf), (1, -np.inf)):
        g = f.copy()
        g[i] = np.nextafter(g[i], step)
        assert not exactly_feasible(index, P, P.T @ g, g)
    g = f.copy()
    g[2] = np.nan
    assert not exactly_feasible(index, P, tau, g)
    one = SimpleNamespace(f_min=np.zeros(1), f_max=np.ones(1))
    assert exactly_feasible(one, np.ones((1, 1)), np.array([TORQUE_TOL]), np.zeros(1))


def test_checked_status(index):
    P = index.P()
    good = np.full(index.m, 50.0)
    tau = P.T @ good
    bad = good.copy()
    bad[0] = index.f_max[0] + 1.0
    assert checked_status(index, P, tau, good, Status.SOLVED) == Status.SOLVED
    assert checked_status(index, P, P.T @ bad, bad, Status.SOLVED) == Status.NUMERICAL_FAILURE
    for claim in (Status.ITERATION_LIMIT, Status.INFEASIBLE_TORQUE, Status.NUMERICAL_FAILURE):
        assert checked_status(index, P, P.T @ bad, bad, claim) == claim
        assert checked_status(index, P, tau, good, claim) == claim
