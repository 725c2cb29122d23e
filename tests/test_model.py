"""Models, the stiffness map (7.1) and the spring laws."""

import casadi as ca
import numpy as np
import pytest

from forcedist.backend import CASADI
from forcedist.models.awiwi import AWIWI_SPRING, INDEX_COUPLING, thumb_lengths
from forcedist.springs import PiecewiseSpring, QuadraticSpring


def test_index_is_the_reference_model(index):
    assert index.joints == ("abd", "mcp", "pip", "dip")
    assert index.m == 8 and index.n == 4 and index.kernel_dim == 4
    np.testing.assert_array_equal(index.P(), INDEX_COUPLING)
    f = np.full(8, 50.0)
    _P, tau, K = index.evaluate(f)
    k = np.sqrt(1000.0**2 + 4 * 4.0e6 * 50.0)
    np.testing.assert_allclose(K, k * INDEX_COUPLING.T @ INDEX_COUPLING, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(tau, INDEX_COUPLING.T @ f, atol=1e-15)


@pytest.mark.parametrize("model_name", ["awiwi-index", "awiwi-thumb"])
def test_torque_basis(model_name):
    from forcedist import get_model

    model = get_model(model_name)
    q = np.array([0.3, -0.2, 0.4, 0.1])
    pinv, W = model.torque_basis(q)
    P = model.P(q)
    assert W.shape == (model.m, model.m - np.linalg.matrix_rank(P))  # errata 2
    np.testing.assert_allclose(P.T @ W, 0.0, atol=1e-15)
    np.testing.assert_allclose(W.T @ W, np.eye(W.shape[1]), atol=1e-12)
    tau = np.array([0.1, -0.2, 0.05, 0.02])
    np.testing.assert_allclose(P.T @ (pinv @ tau + W @ np.ones(W.shape[1])), tau, atol=1e-14)


def test_thumb_coupling_is_block_diagonal_and_position_dependent(thumb):
    P0, P1 = thumb.P(np.zeros(4)), thumb.P(np.array([0.3, -0.2, 0.5, 0.4]))
    for P in (P0, P1):
        np.testing.assert_array_equal(P[:4, 2:], 0.0)
        np.testing.assert_array_equal(P[4:, :2], 0.0)
    assert np.max(np.abs(P1[:4, :2] - P0[:4, :2])) > 1e-4
    np.testing.assert_array_equal(P1[4:, 2:], P0[4:, 2:])


def test_thumb_stiffness_matches_finite_differences_of_torque(thumb):
    """K_q of (7.1), with its derivative term, is d tau / dq for tau(q) = P(q)^T f(q), where
    the tendons are springs between fixed motors and the moving joints."""
    spring = AWIWI_SPRING
    q0 = np.array([0.25, -0.15, 0.3, 0.2])
    f0 = np.array([20.0, 60.0, 35.0, 90.0, 40.0, 55.0, 25.0, 70.0])
    h_fn = ca.Function("h", [q := ca.SX.sym("q", 4)], [thumb_lengths(CASADI, q)])
    h0 = np.asarray(h_fn(q0)).ravel()
    x0 = spring.elongation(f0)

    def tau(q):
        f = spring.force(x0 + np.asarray(h_fn(q)).ravel() - h0)
        return thumb.P(q).T @ f

    eps = 1e-6
    fd = np.column_stack([(tau(q0 + eps * e) - tau(q0 - eps * e)) / (2 * eps) for e in np.eye(4)])
    K = thumb.evaluate(f0, q0)[2]
    np.testing.assert_allclose(K, fd, rtol=1e-6, atol=1e-8)
    P = thumb.P(q0)
    k = np.sqrt(1000.0**2 + 4 * 4.0e6 * f0)
    derivative_term = K - P.T @ np.diag(k) @ P
    assert np.max(np.abs(derivative_term)) > 1e-3  # the term is really there


def _stiffness(law, f):
    fn = ca.Function("k", [x := ca.SX.sym("f")], [law.stiffness(CASADI, x)])
    dfn = ca.Function("dk", [x], [ca.gradient(law.stiffness(CASADI, x), x)])
    return np.array([float(fn(v)) for v in f]), np.array([float(dfn(v)) for v in f])


def test_quadratic_spring_is_c1_and_finite_everywhere():
    law = QuadraticSpring(1000.0, 4.0e6)
    f = np.array([-1e6, -100.0, -1e-9, 0.0, 1e-9, 50.0, 1e6])
    k, dk = _stiffness(law, f)
    assert np.all(np.isfinite(k)) and np.all(k >= 0) and np.all(np.isfinite(dk))
    np.testing.assert_allclose(k[2:5], 1000.0, rtol=1e-7)
    np.testing.assert_allclose(dk[2:5], 2 * 4.0e6 / 1000.0, rtol=1e-6)  # slope continuous at 0
    assert k[5] == pytest.approx(np.sqrt(1e6 + 16e6 * 50.0))


def test_polynomial_spring_reproduces_the_analytic_law():
    poly = PiecewiseSpring.from_polynomial([0.0, 1000.0, 4.0e6], h_max=0.006)
    f = np.linspace(0.0, 140.0, 57)
    k_poly, _ = _stiffness(poly, f)
    np.testing.assert_allclose(k_poly, np.sqrt(1000.0**2 + 16e6 * f), rtol=2e-6)


def test_table_spring_is_monotone_positive_and_c1_outside_the_table():
    h = np.linspace(0.0, 0.006, 25)
    table = PiecewiseSpring.from_table(h, 1000.0 * h + 4.0e6 * h**2)
    lo, hi = table.breaks[0], table.breaks[-1]
    f = np.array([lo - 1e-9, lo + 1e-9, hi - 1e-9, hi + 1e-9, -1e5, 1e5])
    k, dk = _stiffness(table, f)
    assert np.all(np.isfinite(k)) and np.all(k >= 0) and np.all(np.isfinite(dk))
    assert np.all(k[:4] > 0)
    np.testing.assert_allclose(k[0], k[1], rtol=1e-7)
    np.testing.assert_allclose(k[2], k[3], rtol=1e-7)
    np.testing.assert_allclose(dk[0], dk[1], rtol=1e-4)
    inside = np.linspace(lo, hi, 200)
    k_in, _ = _stiffness(table, inside)
    assert np.all(np.diff(k_in) >= -1e-9)  # progressive data -> monotone stiffness
    calibrated = inside >= 5.0  # the table resolves the law well above a few newtons
    np.testing.assert_allclose(
        k_in[calibrated], np.sqrt(1000.0**2 + 16e6 * inside[calibrated]), rtol=0.02
    )


@pytest.mark.parametrize(
    ("h", "f", "message"),
    [([0.0, 0.001], [0.0, 1.0], "at least 3"), ([0.0, 0.002, 0.001], [0, 1, 2], "increasing")],
)
def test_table_spring_rejects_bad_points(h, f, message):
    with pytest.raises(ValueError, match=message):
        PiecewiseSpring.from_table(np.array(h), np.array(f))
