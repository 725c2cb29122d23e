"""The bounds of (7.6) over a box against answers known without them: interval tightening on a
polytope worked out by hand, the convexity bound on a box shrunk to a point (where it must
reach its formula at that point: sigma_min(G)^2 + the smallest curvature term) on the thumb
away from q_nominal (coupling depending on q), the derivatives there, and the dense QP's
choice between DAQP's and Clarabel's answers."""

from __future__ import annotations

import dataclasses
import warnings
from types import SimpleNamespace

import numpy as np
import pytest

import forcedist.qp.dense as dense
from forcedist.kernel import Problem, hessian_floor, root_box, tighten
from forcedist.models import get_model
from forcedist.sampling import random_requests
from forcedist.solve import make_solver


def polytope(f_max) -> Problem:
    """Kernel coordinates a with forces (a1, a2, a1 + a2) in [0, f_max] (f0 = 0); only W, f0
    and the force bounds matter to tightening."""
    W = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    zero = np.zeros((1, 3))
    return Problem(zero, zero, np.ones(1), np.zeros(1), np.zeros(3), W, np.zeros(3), f_max, [])


def test_tightening_a_box_worked_out_by_hand():
    """From [-5, 5]^2 with forces (a1, a2, a1 + a2) in [0, 1] x [0, 1] x [0, 0.5]: the first
    round gives [0, 1]^2 (rows 1 and 2), the second [0, 0.5]^2 (row 3); the force ranges
    [0, 0.5] each. A kernel axis a force does not depend on (W = 0) adds no bound and no
    division warning."""
    prob = polytope(np.array([1.0, 1.0, 0.5]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        lo, hi, f_lo, f_hi = tighten(prob, np.full(2, -5.0), np.full(2, 5.0))
        # a1 <= 0: force 1's bound on a2 (W = 0) is 0 / 0
        edge = tighten(prob, np.array([-1.0, 0.0]), np.array([0.0, 1.0]))
    np.testing.assert_array_equal(lo, [0.0, 0.0])
    np.testing.assert_array_equal(hi, [0.5, 0.5])
    np.testing.assert_array_equal(f_lo, [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(f_hi, [0.5, 0.5, 0.5])
    assert edge is not None
    for got, want in zip(
        edge, ([0.0, 0.0], [0.0, 0.5], [0.0, 0.0, 0.0], [0.0, 0.5, 0.5]), strict=True
    ):
        np.testing.assert_array_equal(got, want)
    assert tighten(prob, np.array([0.6, 0.0]), np.array([1.0, 1.0])) is None


def test_tightening_a_point_and_a_box_inverted_by_rounding():
    """A feasible point as a box stays that point; lo above hi by less than 1e-12 (1 + |hi|)
    (rounding) is that point too, by more it is empty."""
    prob = polytope(np.array([20.0, 20.0, 40.0]))
    a = np.array([10.0, 10.0])
    lo, hi, f_lo, f_hi = tighten(prob, a, a)
    np.testing.assert_array_equal(lo, a)
    np.testing.assert_array_equal(hi, a)
    np.testing.assert_array_equal(f_lo, [10.0, 10.0, 20.0])
    np.testing.assert_array_equal(f_hi, [10.0, 10.0, 20.0])
    tol = 1e-12 * (1 + 10.0)
    lo, hi, _, _ = tighten(prob, a + 0.5 * tol, a)
    np.testing.assert_array_equal(lo, a + 0.5 * tol)
    np.testing.assert_array_equal(hi, lo)
    assert tighten(prob, a + 1.05 * tol, a) is None


@pytest.fixture(scope="module")
def thumb():
    """(7.6) on the thumb at a joint position away from q_nominal (its second-derivative term
    B is not 0), and the centre of its extreme points."""
    model = get_model("awiwi-thumb")
    req = random_requests(model, 1, seed=4, q_range=0.4)[0].validated(model.n)
    prob = make_solver("global", model).impl.problem(req)
    assert np.abs(prob.B).max() > 1e-3
    return prob, np.mean(root_box(prob)[2], axis=0)


def test_derivatives_with_the_second_derivative_term(thumb):
    """Gradient and Hessian against central differences where B matters."""
    prob, alpha = thumb
    _, g, H = prob.derivatives(alpha)
    h = 1e-4
    for j in range(prob.r):
        e = np.zeros(prob.r)
        e[j] = h
        fd = (prob.objective(alpha + e) - prob.objective(alpha - e)) / (2 * h)
        assert g[j] == pytest.approx(fd, rel=1e-6, abs=1e-12)
        fd2 = (prob.derivatives(alpha + e)[1] - prob.derivatives(alpha - e)[1]) / (2 * h)
        np.testing.assert_allclose(H[:, j], fd2, rtol=1e-4, atol=1e-10)


@pytest.mark.parametrize(
    "rows",
    [list(range(10)), [0, 4, 7, 9], [0]],
    ids=["all-entries", "the-diagonal-as-many-as-r", "one-fewer-than-r"],
)
def test_the_hessian_floor_of_a_point_box_is_its_formula_there(thumb, rows):
    """On a box 1e-8 wide the ranges of k_t, k_t', k_t'' are points: the floor is
    sigma_min(G)^2 (0 with fewer residual rows than kernel coordinates, where G^T G is
    singular) plus the smallest curvature term k_t'' (A_w^T r), to 1e-6; and below the
    Hessian's smallest eigenvalue. The residual restricted to some of K's entries (the
    diagonal: as many rows as kernel coordinates, sigma_min^2 = 3.8e-7 with B, 3.0e-6 with
    B's sign flipped)."""
    prob, alpha = thumb
    prob = dataclasses.replace(
        prob, A=prob.A[rows], B=prob.B[rows], w=prob.w[rows], kd=prob.kd[rows]
    )
    f = prob.forces(alpha)
    k, k1, k2 = prob.stiffness(f)
    G = (prob.Aw * k1 + prob.Bw) @ prob.W
    res = prob.Aw @ k + prob.Bw @ f - prob.w * prob.kd
    sigma = np.linalg.svd(G, compute_uv=False)[-1] if len(rows) >= prob.r else 0.0
    expected = sigma**2 + float((k2 * (prob.Aw.T @ res)).min())
    box = tighten(prob, alpha - 5e-9, alpha + 5e-9)
    assert box is not None
    lo, hi, f_lo, f_hi = box
    ranges = [law.derivative_ranges(a, b) for law, a, b in zip(prob.laws, f_lo, f_hi, strict=True)]
    floor = hessian_floor(prob, lo, hi, f_lo, f_hi, ranges)
    assert floor == pytest.approx(expected, rel=1e-6)
    assert floor <= np.linalg.eigvalsh(prob.derivatives(alpha)[2])[0] + 1e-12


#: min 0.5 |x|^2 - 2 (x0 + x1) on [0, 1.5]^2 with x0 + x1 <= 2: x = (1, 1), multiplier 1
QP = (np.eye(2), np.array([-2.0, -2.0]), np.zeros(2), np.full(2, 1.5), np.ones((1, 2)))
QP_ROWS = (np.array([-10.0]), np.array([2.0]))


def test_daqps_optimal_answers_are_taken(monkeypatch):
    """DAQP's exit flags 1 (optimal) and 2 (soft optimal) are answers: Clarabel is not asked."""
    monkeypatch.setattr(dense.clarabel, "DefaultSolver", None)
    x, lam = dense.dense_qp(*QP, *QP_ROWS)
    np.testing.assert_allclose(x, [1.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(lam, [1.0], atol=1e-12)
    soft = (np.array([0.5, 0.25]), 0.0, 2, {"lam": np.array([0.0, 0.0, 3.0])})
    monkeypatch.setattr(dense.daqp, "solve", lambda *a: soft)
    x, lam = dense.dense_qp(*QP, *QP_ROWS)
    np.testing.assert_array_equal(x, [0.5, 0.25])
    np.testing.assert_array_equal(lam, [3.0])


def test_clarabels_almost_solved_is_an_answer(monkeypatch):
    """Where DAQP fails, Clarabel's 'AlmostSolved' is taken like 'Solved' (x, and the rows'
    multipliers as upper minus lower side); anything else is no answer."""
    monkeypatch.setattr(dense.daqp, "solve", lambda *a: (None, 0.0, -1, {}))
    z = np.array([4.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    for status, expected in (("AlmostSolved", True), ("Solved", True), ("MaxIterations", False)):
        answer = SimpleNamespace(status=status, x=[0.5, 0.25], z=z)
        fake = SimpleNamespace(solve=lambda answer=answer: answer)
        monkeypatch.setattr(dense.clarabel, "DefaultSolver", lambda *a, fake=fake: fake)
        out = dense.dense_qp(*QP, *QP_ROWS)
        assert (out is not None) == expected, status
        if expected:
            np.testing.assert_array_equal(out[0], [0.5, 0.25])
            np.testing.assert_array_equal(out[1], [3.0])
