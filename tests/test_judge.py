"""The one judge, on hand-made cases with known answers."""

import numpy as np
import pytest

from forcedist import Request, get_model, judge
from forcedist.models.awiwi import INDEX_COUPLING


def test_known_metrics(index):
    f = np.full(8, 50.0)
    f[0], f[1] = 130.0, 2.0  # 10 N above f_max, 3 N below f_min
    k = np.sqrt(1000.0**2 + 16e6 * f)
    K = INDEX_COUPLING.T @ np.diag(k) @ INDEX_COUPLING
    tau = INDEX_COUPLING.T @ f
    E = np.zeros((4, 4))
    E[1, 2] = E[2, 1] = 0.3
    E[3, 3] = -0.4
    req = Request(tau_des=tau + np.array([0.0, 0.02, 0.0, -0.05]), K_des=K - E)
    m = judge(index, req.validated(4), f)
    assert np.isclose(m.tau_error, 0.05, atol=1e-15)
    assert m.bound_violation == 10.0
    assert np.isclose(m.stiffness_error, np.sqrt(0.3**2 * 2 + 0.4**2))
    assert np.isclose(m.stiffness_error_max, 0.4)
    assert np.isclose(m.stiffness_error_rel, m.stiffness_error / np.linalg.norm(K - E))
    assert np.isclose(m.objective, 0.5 * (0.3**2 * 2 + 0.4**2))
    assert not m.feasible()
    W = np.ones((4, 4))
    W[3, 3] = 2.0
    assert np.isclose(judge(index, req.validated(4), f, W).objective, 0.5 * (0.18 + 0.64))


def test_feasible_exact_answer(index):
    f = np.linspace(5.0, 120.0, 8)  # both limits touched, none passed
    _, tau, K = index.evaluate(f)
    m = judge(index, Request(tau, K).validated(4), f)
    assert m.bound_violation == 0.0 and m.tau_error < 1e-15 and m.stiffness_error < 1e-12
    assert m.feasible(0.0)


def test_non_finite_forces_are_never_feasible(index):
    f = np.full(8, 50.0)
    f[3] = np.nan
    m = judge(index, Request(np.zeros(4), np.eye(4)).validated(4), f)
    assert not m.feasible(1e300) and m.stiffness_error == np.inf


def test_forces_inside_the_bounds_have_no_violation_and_below_counts_alone(index):
    """Strictly inside: violation 0, not the (negative) distance to the nearest bound; below
    f_min only: the shortfall (the tests above have a violation above f_max too)."""
    f = np.full(8, 50.0)
    req = Request(np.zeros(4), np.eye(4)).validated(4)
    assert judge(index, req, f).bound_violation == 0.0
    f[1] = index.f_min[1] - 3.0
    assert judge(index, req, f).bound_violation == 3.0


def test_metrics_are_taken_at_the_requests_joint_position(thumb):
    """The thumb's coupling depends on q: the torque and the stiffness of a request are those
    at its q, not at q_nominal."""
    f = np.linspace(20.0, 90.0, thumb.m)
    q = thumb.q_nominal + 0.3
    _, tau, K = thumb.evaluate(f, q)
    _, tau0, _ = thumb.evaluate(f)
    assert np.max(np.abs(tau - tau0)) > 1e-3
    m = judge(thumb, Request(tau, K, q=q).validated(thumb.n), f)
    assert m.tau_error < 1e-12 and m.stiffness_error < 1e-9


def test_relative_stiffness_error_of_small_and_zero_targets(tmp_path):
    """||K_des|| below 1 still divides; K_des = 0 gives inf, also when ||K|| is below 1 (a
    hand of 1 mm moment arms: any positive error counts, not only errors above 1)."""
    (tmp_path / "hand.toml").write_text(
        'name = "small"\njoints = ["a"]\ntendons = ["p", "q"]\n'
        "coupling = [[0.001], [-0.001]]\nf_min = 5.0\nf_max = 100.0\n"
        '[springs.default]\nlaw = "quadratic"\nk0 = 1000.0\nc = 4.0e6\n'
    )
    hand = get_model(str(tmp_path / "hand.toml"))
    f = np.full(hand.m, 50.0)
    _, tau, K = hand.evaluate(f)
    fro = float(np.linalg.norm(K))
    assert 0.0 < fro < 1.0
    half = judge(hand, Request(tau, 0.5 * K).validated(hand.n), f)
    assert half.stiffness_error_rel == pytest.approx(1.0)
    zero = judge(hand, Request(tau, np.zeros_like(K)).validated(hand.n), f)
    assert zero.stiffness_error == pytest.approx(fro) and zero.stiffness_error_rel == np.inf


def test_integer_forces_are_judged_as_numbers(index):
    """Forces given as Python integers (also ones too large for int64) are the same floats."""
    req = Request(np.zeros(4), np.eye(4)).validated(4)
    as_ints = judge(index, req, [50] * 8)
    assert as_ints == judge(index, req, np.full(8, 50.0))
    huge = judge(index, req, [2**70] + [50] * 7)
    assert huge.bound_violation == pytest.approx(2.0**70 - index.f_max[0])
