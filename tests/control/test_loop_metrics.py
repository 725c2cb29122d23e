"""The closed-loop metrics on runs whose answers are known."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from forcedist.control.loop import LoopRun
from forcedist.control.loop_metrics import loop_metrics, measured_stiffness

# the links couple the joints: a full inertia, as a chain of massive bodies has
M = np.array([[5e-4, 2.5e-4], [2.5e-4, 3e-4]])
D = np.array([0.05, 0.02])
K_TRUE = np.array([[0.6, 0.1], [0.1, 0.3]])


def _run(n: int = 3000, T: float = 1e-3) -> LoopRun:
    """Links M q'' + D q' + K q = tau_ext integrated finely, sampled at T: the stiffness the
    fit must find is K_TRUE. Forces and torques are made up so that the other metrics are
    known: tendon 1 dips below 5 N twice, tendon 2 goes slack once."""
    t = np.arange(n) * T
    tau_ext = np.column_stack(
        [0.05 * np.sin(2 * np.pi * 1.1 * t), 0.02 * np.sin(2 * np.pi * 1.7 * t)]
    )
    q, qd = np.zeros(2), np.zeros(2)
    Q, QD = [], []
    sub = 20
    for k in range(n):
        Q.append(q.copy())
        QD.append(qd.copy())
        for _ in range(sub):
            qd = qd + (T / sub) * np.linalg.solve(M, tau_ext[k] - D * qd - K_TRUE @ q)
            q = q + (T / sub) * qd
    f = np.full((n, 2), 10.0)
    f[100:110, 0] = 4.0
    f[500:520, 0] = 4.5
    f[900:905, 1] = 0.0
    tau_des = np.column_stack([np.linspace(0, 0.1, n), np.linspace(0, -0.2, n)])
    tau = tau_des.copy()
    tau[7, 1] += 0.004  # the largest error: 4 mN m on a 0.2 N m range
    eye = np.broadcast_to(np.eye(2), (n, 2, 2))
    return LoopRun(
        t=t,
        q=np.array(Q),
        qd=np.array(QD),
        tau_ext=tau_ext,
        tau_des=tau_des,
        tau=tau,
        f_des=f,
        f=f,
        K_imp=eye,
        K_mech_est=eye,
        K_mech=eye,
        K_eff_est=eye,
        K_eff=np.broadcast_to(K_TRUE, (n, 2, 2)),
        projected=np.zeros(n),
        M=np.broadcast_to(M, (n, 2, 2)),
        tau_bias=D * np.array(QD),
    )


@pytest.fixture(scope="module")
def run() -> LoopRun:
    return _run()


def test_the_fit_finds_the_stiffness_of_the_simulated_deflection(run) -> None:
    # 1 ms central differences of the sampled velocity: within 0.002 N m/rad
    np.testing.assert_allclose(measured_stiffness(run, start=0.0), K_TRUE, atol=2e-3)
    # without removing the links' inertia and damping the fit is biased (what it guards against)
    biased = measured_stiffness(replace(run, M=0 * run.M, tau_bias=0 * run.tau_bias), start=0.0)
    assert np.abs(biased - K_TRUE).max() > 0.01
    # and so it is with the diagonal of the inertia only
    diagonal = replace(run, M=np.broadcast_to(np.diag(np.diag(M)), run.M.shape))
    assert np.abs(measured_stiffness(diagonal, start=0.0) - K_TRUE).max() > 0.01


def test_metrics_of_a_known_run(run) -> None:
    m = loop_metrics(run, K_TRUE, f_min=5.0, f_max=120.0, start=0.0)
    assert m["torque_error_max_mNm"] == pytest.approx(4.0)
    assert m["torque_error_max_share_pct"] == pytest.approx(2.0, rel=1e-3)
    assert m["f_true_min_N"] == 0.0 and m["f_true_max_N"] == 10.0
    assert m["below_f_min_ms"] == pytest.approx(35.0)  # 10 + 20 + 5 samples of 1 ms
    assert m["below_f_min_events"] == 3 and m["slack_events"] == 1
    assert m["above_f_max_ms"] == 0.0
    assert m["peak_force_rate_N_per_s"] == pytest.approx(10_000.0)  # 10 N in one ms
    assert m["K_eff_8_1_error_pct"] == pytest.approx(0.0, abs=1e-9)
    assert m["K_eff_measured_error_pct"] < 0.5  # the fit above, relative (Frobenius)
