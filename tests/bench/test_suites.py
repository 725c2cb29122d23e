"""The benchmark suites: seeded, reproducible, labelled by the feasibility LP."""

import numpy as np
import pytest

from forcedist.bench.config import load_config
from forcedist.bench.harness import profiles
from forcedist.bench.reference import global_optimum, model_key
from forcedist.bench.suites import closure, make_suite, max_torque_along
from forcedist.errors import FieldError
from forcedist.feasibility import closest_torque_forces
from forcedist.problem import Status


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def _params(cfg, name, **over):
    return {**cfg.suite(name), **over}


def test_random_suite_is_seeded_and_prefix_stable(index, cfg):
    a = make_suite("random", index, _params(cfg, "random", n=40), 0)
    b = make_suite("random", index, _params(cfg, "random", n=20), 0)
    c = make_suite("random", index, _params(cfg, "random", n=20), 1)
    assert [x.fingerprint for x in a.cases[:20]] == [x.fingerprint for x in b.cases]
    assert [x.fingerprint for x in b.cases] != [x.fingerprint for x in c.cases]
    assert {x.kind for x in a.cases} == {"diag", "full", "scaled"}


def test_random_suite_infeasible_share(index, cfg):
    suite = make_suite("random", index, _params(cfg, "random", n=60, infeasible_share=0.5), 3)
    flagged = [c for c in suite.cases if c.request.id.endswith("-infeasible")]
    assert 15 <= len(flagged) <= 45
    for c in suite.cases:
        expect = Status.INFEASIBLE_TORQUE if c in flagged else Status.SOLVED
        assert c.expected == expect, c.request.id


def test_max_torque_along_is_the_feasibility_boundary(index):
    d = np.array([0.3, -0.5, 0.7, 0.4])
    d /= np.linalg.norm(d)
    t = max_torque_along(index, None, d)
    assert t > 0
    assert closest_torque_forces(index, index.P(), 0.999 * t * d)[1] < 1e-9
    assert closest_torque_forces(index, index.P(), 1.01 * t * d)[1] > 1e-6


def test_closure_profile():
    knots = [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]]
    s = closure(np.array([0.0, 0.5, 1.0, 1.5, 2.0, 3.0]), knots)
    np.testing.assert_allclose(s, [0.0, 0.5, 1.0, 0.5, 0.0, 0.0], atol=1e-15)
    with pytest.raises(FieldError):
        closure(np.array([0.0]), [[1.0, 0.0], [0.5, 1.0]])


def test_trajectory_is_smooth_and_moves_the_thumb(thumb, cfg):
    suite = make_suite("trajectory", thumb, _params(cfg, "trajectory", rate_hz=100), 0)
    assert suite.chained and suite.rate_hz == 100
    assert len(suite.cases) == round(cfg.suite("trajectory")["duration_s"] * 100)
    tau = np.array([c.request.tau_des for c in suite.cases])
    q = np.array([c.request.q for c in suite.cases])
    assert np.ptp(q, axis=0).min() > 0.3  # the closure moves every joint
    # smooth: the torque changes by a small fraction of its range per tick
    assert np.abs(np.diff(tau, axis=0)).max() < 0.05 * np.ptp(tau, axis=0).max()
    assert all(c.feasible for c in suite.cases)


def test_tiny_torques_are_feasible(thumb):
    """Regression: with HiGHS's default tolerance the feasibility LP left 6e-8 Nm of torque
    error on this thumb tick (closure 6e-8) and the request was labelled infeasible."""
    q = np.full(4, 6.22658594e-08)
    tau = np.array([-8.01234916e-08, -1.43190636e-07, -1.66134869e-08, -5.73752425e-09])
    assert closest_torque_forces(thumb, thumb.P(q), tau)[1] < 1e-12


def test_stress_kinds(index, cfg):
    suite = make_suite("stress", index, _params(cfg, "stress", n=30), 0)
    assert {c.kind for c in suite.cases} == {"torque_limit", "unreachable", "active_bounds"}
    for c in suite.cases:
        assert c.feasible, c.request.id  # near the limit, but inside it
    # active_bounds: K_des = K_q(f), tau = P^T f for forces within the margin of a bound, so
    # the best-known (7.6) optimum is zero
    active = [c for c in suite.cases if c.kind == "active_bounds"][:2]
    for c in active:
        opt = global_optimum(model_key(index), c.request)
        assert opt.objective < 1e-9 * np.sum(c.request.K_des**2)
        f = np.asarray(opt.f)
        assert np.min(np.minimum(f - index.f_min, index.f_max - f)) < 0.1


def test_every_profile_of_the_default_run_has_its_solver(cfg):
    """A profile names a registered solver (not an alias), or the bench skips it with a note."""
    _, notes = profiles(cfg)
    assert [n for n in notes if n.startswith("profile")] == []
    assert {"realtime[single-start]", "active-set[single-start]"} <= {
        p.label for p in profiles(cfg)[0]
    }
