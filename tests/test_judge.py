"""The one judge, on hand-made cases with known answers."""

import numpy as np

from forcedist import Request, judge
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
