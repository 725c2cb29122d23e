"""The achievable-stiffness atlas (forcedist.atlas) on both built-in models and a TOML model.

Measured: 4 s in the full suite (CI, 2026-12-18: 2 cores, two xdist workers, builds cached
by the files before it in its worker).
"""

from __future__ import annotations

import json

import cvxpy as cp
import numpy as np
import pytest

from forcedist import Request, get_model
from forcedist.atlas import (
    achievable_samples,
    diagonal_in_range,
    feasible_vertices,
    label_achievable,
    stiffness_ranges,
    uniform_stiffness,
)
from forcedist.cli import main
from forcedist.models.awiwi import AWIWI_SPRING
from forcedist.sampling import random_requests

TOML = """
name = "test-finger"
joints = ["mcp", "pip"]
tendons = ["flexor", "extensor", "pip_flexor"]
coupling = [[0.008, 0.006], [-0.008, -0.006], [0.0, 0.005]]
f_min = 5.0
f_max = [100.0, 100.0, 80.0]

[springs.default]
law = "quadratic"
k0 = 1000.0
c = 4.0e6

[springs.pip_flexor]
law = "table"
points = [[0.0, 0.0], [0.001, 2.0], [0.002, 6.0], [0.003, 14.0], [0.004, 30.0], [0.005, 55.0],
          [0.006, 90.0]]
"""


@pytest.fixture(scope="module")
def toml_model(tmp_path_factory):
    path = tmp_path_factory.mktemp("model") / "finger.toml"
    path.write_text(TOML)
    return get_model(str(path))


def _diag(model, f, q=None):
    return np.diag(model.evaluate(f, q)[2])


def test_index_zero_torque_is_free():
    """tau = 0 = P^T f_min = P^T f_max, and K_jj is increasing in every force: the ranges are
    exactly K(f_min) and K(f_max)."""
    model = get_model("awiwi-index")
    ranges = stiffness_ranges(model, np.zeros(4))
    np.testing.assert_allclose([r.low for r in ranges], _diag(model, model.f_min), rtol=1e-12)
    np.testing.assert_allclose([r.high for r in ranges], _diag(model, model.f_max), rtol=1e-8)
    assert {r.method_low for r in ranges} == {"vertices"}
    assert {r.method_high for r in ranges} == {"convex"}
    # the dip joint limits the uniform stiffness: every joint at most its own maximum
    u = uniform_stiffness(model, np.zeros(4))
    assert u.value == pytest.approx(min(_diag(model, model.f_max)), rel=1e-8)


def test_toml_model_extremes(toml_model):
    """The table spring has mixed curvature (a local method for pip), yet where the torque pins
    one extreme (P^T f_min or P^T f_max) monotonicity gives the exact value."""
    m = toml_model
    P = m.P()
    low = stiffness_ranges(m, P.T @ m.f_min)
    np.testing.assert_allclose([r.low for r in low], _diag(m, m.f_min), rtol=1e-9)
    high = stiffness_ranges(m, P.T @ m.f_max)
    np.testing.assert_allclose([r.high for r in high], _diag(m, m.f_max), rtol=1e-7)
    assert low[1].method_low == "local"  # pip's weights meet the mixed-curvature table law
    assert low[0].method_low == "vertices"  # mcp's do not (P[2, 0] = 0)


def _cvxpy_max(model, tau, q, j=None):
    """max K_jj (or the uniform stiffness when j is None) for the quadratic spring, written
    independently: k = sqrt(k0^2 + 4 c f) is DCP-concave; the derivative term is linear in f."""
    P = model.P(q)
    k0, c = AWIWI_SPRING.k0, AWIWI_SPRING.c
    # the linear derivative term: D(f) = K(f) - P^T diag(k(f)) P, D(e_i) per tendon
    D = np.array(
        [
            model.evaluate(e, q)[2] - P.T @ np.diag(np.sqrt(k0**2 + 4 * c * e)) @ P
            for e in np.eye(model.m)
        ]
    )
    f = cp.Variable(model.m)
    kf = k0 * cp.sqrt(1 + 4 * c / k0**2 * f)  # scaled form: clarabel fails on k0^2 = 1e6
    diag = [(P[:, i] ** 2) @ kf + D[:, i, i] @ f for i in range(model.n)]
    obj = diag[j] if j is not None else cp.min(cp.hstack(diag))
    cons = [P.T @ f == tau, f >= model.f_min, f <= model.f_max]
    prob = cp.Problem(cp.Maximize(obj), cons)
    prob.solve(solver=cp.CLARABEL)
    return prob.value


@pytest.mark.parametrize("name", ["awiwi-index", "awiwi-thumb"])
def test_ranges_against_samples_cvxpy_and_ipopt(name):
    model = get_model(name)
    for req in random_requests(model, 3, seed=11, q_range=0.3):
        q = model.q_nominal if req.q is None else req.q
        ranges = stiffness_ranges(model, req.tau_des, q)
        _, KS = achievable_samples(model, req.tau_des, q, count=1500, seed=1)
        dS = np.diagonal(KS, axis1=1, axis2=2)
        for j, r in enumerate(ranges):
            for f, value in ((r.f_low, r.low), (r.f_high, r.high)):  # attained by feasible f
                _, tau, K = model.evaluate(f, q)
                assert np.max(np.abs(tau - req.tau_des)) < 1e-9
                assert np.all(f >= model.f_min) and np.all(f <= model.f_max)
                assert K[j, j] == pytest.approx(value, rel=1e-12)
            assert dS[:, j].min() >= r.low - 1e-9 and dS[:, j].max() <= r.high + 1e-9
            assert r.high == pytest.approx(_cvxpy_max(model, req.tau_des, q, j), rel=1e-6)
        u = uniform_stiffness(model, req.tau_des, q)
        assert u.value == pytest.approx(_cvxpy_max(model, req.tau_des, q), rel=1e-6)


def test_vertex_minimum_is_global_against_ipopt_multistart():
    """The vertex minimum of the concave problem: IPOPT on (7.6)-type constraints from random
    feasible starts never finds a lower K_jj."""
    import casadi as ca

    from forcedist.backend import CASADI

    model = get_model("awiwi-index")
    req = random_requests(model, 1, seed=4)[0]
    ranges = stiffness_ranges(model, req.tau_des)
    f = ca.SX.sym("f", model.m)
    K = model.joint_stiffness(CASADI, f, model.q_nominal)
    V = feasible_vertices(model, req.tau_des)
    rng = np.random.default_rng(0)
    opts = {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes"}}
    for j, r in enumerate(ranges):
        nlp = ca.nlpsol("s", "ipopt", {"x": f, "f": K[j, j], "g": model.P().T @ f}, opts)
        found = []
        for _ in range(4):
            x0 = rng.dirichlet(np.ones(len(V))) @ V
            sol = nlp(x0=x0, lbx=model.f_min, ubx=model.f_max, lbg=req.tau_des, ubg=req.tau_des)
            found.append(float(sol["f"]))
        assert min(found) >= r.low - 1e-7
        assert min(found) == pytest.approx(r.low, rel=1e-6)  # and it is reached


def test_label_achievable():
    model = get_model("awiwi-index")
    f = np.linspace(20.0, 90.0, 8)
    _, tau, K = model.evaluate(f)
    _, _, K_max = model.evaluate(model.f_max)
    requests = [
        Request(tau, K),  # reached by f itself
        Request(tau, 3.0 * K_max),  # above every diagonal maximum
        Request(np.array([50.0, 0, 0, 0]), K),  # infeasible torque
        Request(tau, K[:2, :2]),  # invalid
    ]
    assert label_achievable(model, requests) == [True, False, False, False]


def test_label_scaled_requests_match_ranges():
    """eps K_q(f) with eps = 1.5 leaves the diagonal ranges on some joints: such requests fail
    the necessary condition and must be labelled unreachable."""
    model = get_model("awiwi-index")
    reqs = random_requests(model, 6, seed=2, kinds=("scaled",))
    labels = label_achievable(model, reqs)
    inside = diagonal_in_range(model, reqs)
    for req, label, ok in zip(reqs, labels, inside, strict=True):
        ranges = stiffness_ranges(model, req.tau_des)
        assert ok == all(r.low <= req.K_des[j, j] <= r.high for j, r in enumerate(ranges))
        assert ok or not label
    assert not all(inside)
    f = np.linspace(20.0, 90.0, 8)
    _, tau, K = model.evaluate(f)
    assert diagonal_in_range(model, [Request(tau, K), Request(tau, 0.5 * K)]) == [True, False]


@pytest.mark.parametrize("which", ["awiwi-index", "awiwi-thumb", "toml"])
def test_cli_writes_atlas(which, toml_model, tmp_path):
    model = toml_model if which == "toml" else get_model(which)
    arg = model.source if which == "toml" else which
    out = tmp_path / "atlas"
    assert main(["atlas", "--model", arg, "--out", str(out), "--points", "3"]) == 0
    for name in ("ranges.png", "pairs.png", "grid.png", "atlas.md", "atlas.json"):
        assert (out / name).stat().st_size > 0
    data = json.loads((out / "atlas.json").read_text())
    ranges = stiffness_ranges(model, np.array(data["tau"]))
    assert [r["low"] for r in data["ranges"]] == pytest.approx([r.low for r in ranges])
    assert [r["high"] for r in data["ranges"]] == pytest.approx([r.high for r in ranges])
    assert len(data["grid"]) == 9 and any(g["feasible"] for g in data["grid"])
    assert "| " + model.joints[0] + " |" in (out / "atlas.md").read_text()


def test_cli_usage_errors(capsys):
    assert main(["atlas", "--model", "awiwi-index", "--tau", "1,2"]) == 2
    assert main(["atlas", "--model", "awiwi-index", "--tau", "10,0,0,0"]) == 2
    err = capsys.readouterr().err
    assert "--tau: must have 4 entries" in err and "outside what the force limits allow" in err
