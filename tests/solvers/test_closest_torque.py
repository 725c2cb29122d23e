"""The closest-torque fallback (:mod:`forcedist.exported.closest_torque`) against SciPy's
bounded least squares: in bounds always, torque-exact on feasible torques, the smallest 2-norm
torque error on infeasible ones, and the iteration cap.
Measured: 1 s in the full suite (CI, 2026-12-18: 2 cores, two xdist workers, builds cached
by the files before it in its worker)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from forcedist.bench.config import load_config
from forcedist.bench.suites import make_suite
from forcedist.codegen.timing import adversarial_requests
from forcedist.exported.closest_torque import ClosestTorque
from forcedist.exported.options import RealtimeOptions
from forcedist.exported.request import RequestData
from forcedist.feasibility import TORQUE_TOL, closest_torque_forces
from forcedist.models import get_model
from forcedist.problem import Request

MODELS = ("awiwi-index", "awiwi-thumb")


@pytest.fixture(scope="module", params=MODELS)
def fallback(request):
    model = get_model(request.param)
    rd = RequestData(model, "fd")
    return model, rd, ClosestTorque(model, rd.params, rd.d, RealtimeOptions(), "fd")


def _data(model, rd, req):
    q = model.q_nominal if req.q is None else req.q
    data, valid, _ = rd.setup(req.tau_des, req.K_des.ravel(order="F"), q, np.zeros(model.m), 0)
    assert valid
    return data, q


def _requests(model, n: int, share: float, seed: int):
    """The bench's random requests, a share of them with an infeasible torque (1.05-1.5 times
    the largest feasible torque along a random direction)."""
    params = {**load_config().suite("random"), "n": n, "infeasible_share": share}
    return [c.request for c in make_suite("random", model, params, seed).cases]


def _closest(model, P, tau):
    """SciPy's bounded least squares on the same (scaled) problem: the reference 2-norm error."""
    scale = 1.0 / np.abs(P).max()
    ref = lsq_linear(scale * P.T, scale * tau, (model.f_min, model.f_max), method="bvls", tol=1e-15)
    return np.linalg.norm(P.T @ ref.x - tau)


def _solve(model, rd, fb, req, full=False):
    data, q = _data(model, rd, req)
    f, infeasible, failed = (np.asarray(a).ravel() for a in fb.run(data, full))
    assert not failed[0]
    assert np.all((f >= model.f_min) & (f <= model.f_max)), req.id
    return f, bool(infeasible[0]), model.P(q)


def test_infeasible_torques_get_the_closest_torque(fallback):
    model, rd, fb = fallback
    requests = _requests(model, 40, 1.0, seed=40)
    assert len(requests) == 40
    for req in requests:
        f, infeasible, P = _solve(model, rd, fb, req)
        assert infeasible, req.id
        ours, best = np.linalg.norm(P.T @ f - req.tau_des), _closest(model, P, req.tau_des)
        assert best > 1e-3  # the torques are well outside what the box allows
        assert best * (1 - 1e-9) <= ours <= best * (1 + 1e-8), req.id


def test_feasible_torques_are_met_exactly(fallback):
    """Random feasible torques, the boundary ones of :func:`adversarial_requests` (faces and
    corners of the force box), and 30 torques that only a corner of the box reaches (every
    tendon at a limit: the interior iterates meet them only in the limit, the answer's polish
    does)."""
    model, rd, fb = fallback
    rng = np.random.default_rng(43)
    boundary = [r for r in adversarial_requests(model, 64, 41) if np.abs(r.tau_des).max() < 1e6]
    corners = []
    for _ in range(30):
        q = model.q_nominal if model.constant_coupling else rng.uniform(-1.0, 1.0, model.n)
        f = np.where(rng.random(model.m) < 0.5, model.f_min, model.f_max)
        corners.append(Request(model.P(q).T @ f, np.eye(model.n), q))
    for req in _requests(model, 30, 0.0, seed=41) + boundary + corners:
        _, err_lp = closest_torque_forces(model, model.P(req.q), req.tau_des)
        if err_lp > TORQUE_TOL:
            assert req not in corners
            continue
        f, infeasible, P = _solve(model, rd, fb, req)
        assert not infeasible, req.id
        assert np.abs(P.T @ f - req.tau_des).max() <= TORQUE_TOL, req.id


def test_the_cap_bounds_the_iterations(fallback):
    """With a cap of 2 the answer is the post-processing of the second iterate (in bounds,
    flagged, no better than the optimum); with the default cap every iteration loop on these
    requests ends by its own test before the cap, and ``full`` (every iteration run, as in the
    worst-case build) changes the answer by rounding only."""
    model, rd, fb = fallback
    capped = ClosestTorque(model, rd.params, rd.d, RealtimeOptions(fallback_iter=2), "fd")
    for req in _requests(model, 8, 1.0, seed=42):
        data, _ = _data(model, rd, req)
        aug = fb.start(data)
        for _ in range(2):
            aug = fb.step(aug, data)
        f2 = np.asarray(fb.post(aug, data)[0]).ravel()
        f, infeasible, P = _solve(model, rd, capped, req)
        np.testing.assert_allclose(f, f2, rtol=0, atol=1e-12)
        assert infeasible
        assert np.linalg.norm(P.T @ f - req.tau_des) >= _closest(model, P, req.tau_des) * (1 - 1e-9)
        aug, k = fb.start(data), 0
        while not float(aug[-1]):
            aug, k = fb.step(aug, data), k + 1
        assert 1 < k < RealtimeOptions().fallback_iter
        np.testing.assert_allclose(
            _solve(model, rd, fb, req, full=True)[0], _solve(model, rd, fb, req)[0], atol=1e-6
        )
