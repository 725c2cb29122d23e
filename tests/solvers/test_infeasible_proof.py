"""The setup's proof that a torque is infeasible (``forcedist.exported.request``, issue 22):
sound (never on a torque that in-bounds forces meet, on the boundary of the force box
included), and on awiwi-index the real-time iteration stops at once on the torques it proves,
the answer the closest-torque fallback's."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from forcedist.exported import exported
from forcedist.exported.driver import INFEASIBLE
from forcedist.exported.request import proves_infeasible
from forcedist.models import get_model
from forcedist.sampling import random_requests

#: the forces f with f_1 - f_2 = c: f0 + W x, in the box [0, 1]^2 exactly when |c| <= 1
W = ca.DM([[1.0], [1.0]]) / np.sqrt(2.0)
LO, HI = ca.DM([0.0, 0.0]), ca.DM([1.0, 1.0])


def proves(y: list[float], c: float, tol: float = 0.0) -> bool:
    f0 = ca.DM([c / 2, -c / 2])
    return bool(ca.DM(proves_infeasible(ca.DM(y), f0, W, LO, HI, tol)))


def test_a_farkas_direction_proves_what_lies_beyond_the_box() -> None:
    # y = (-1, 1) is in ker W^T: y^T f = -c on the line, >= -1 on the box
    assert proves([-1.0, 1.0], 1.5) and proves([1.0, -1.0], -1.5)
    assert not proves([-1.0, 1.0], 1.0)  # the corner (1, 0) is on the line
    # the tolerance widens the box: the line of c = 1 + tol passes within tol of (1, 0)
    assert proves([-1.0, 1.0], 1.0 + 1e-6) and not proves([-1.0, 1.0], 1.0 + 1e-6, 1e-6)
    assert not proves([1.0, -1.0], 1.5)  # the other direction proves nothing here


@pytest.mark.parametrize("y", [[-1.0, 0.5], [-1.0, 0.9], [0.5, -1.0], [0.0, 1.0], [1.0, 1.0]])
def test_no_proof_on_a_torque_the_box_meets(y: list[float]) -> None:
    """Off ker W^T the bound ||W^T y|| R is what keeps the test sound: a feasible line is
    never proven, whatever y (at c = 1, f0 = (0.5, -0.5) is outside the box, and y = (0, 1)
    without that bound would prove it)."""
    assert not any(proves(y, c) for c in np.linspace(-1.0, 1.0, 41))


@pytest.mark.parametrize(("y", "c"), [([-1.0, 0.5], 60.0), ([0.5, -1.0], -60.0)])
def test_off_the_kernel_a_direction_proves_far_beyond(y: list[float], c: float) -> None:
    assert proves(y, c) and not proves(y, -c)


@pytest.fixture(scope="module")
def index():
    model = get_model("awiwi-index")
    return model, exported(model, "realtime")


def infeasible_entry(fns, model, tau, K) -> float:
    m = model.m
    data = fns.setup(tau, np.ravel(K, order="F"), model.q_nominal, np.zeros(m), 0.0)[0]
    return float(np.asarray(data)[-1, 0])


def test_no_proof_on_feasible_torques_boundary_ones_included(index) -> None:
    model, fns = index
    rng = np.random.default_rng(3)
    K = random_requests(model, 1, seed=0)[0].K_des
    torques = [r.tau_des for r in random_requests(model, 20, seed=1)]
    for _ in range(20):  # torques of a corner of the force box, and of a face
        f = np.where(rng.random(model.m) < 0.5, model.f_min, model.f_max)
        torques.append(model.P(model.q_nominal).T @ f)
        g = model.f_min + rng.random(model.m) * (model.f_max - model.f_min)
        i = rng.integers(model.m)
        g[i] = model.f_max[i] if rng.random() < 0.5 else model.f_min[i]
        torques.append(model.P(model.q_nominal).T @ g)
    assert all(infeasible_entry(fns, model, tau, K) == 0.0 for tau in torques)


def test_a_proven_torque_stops_at_once_with_the_fallbacks_answer(index) -> None:
    model, fns = index
    r = random_requests(model, 1, seed=0)[0]
    tau = 100.0 * r.tau_des  # far beyond what the force limits allow
    assert infeasible_entry(fns, model, tau, r.K_des) == 1.0
    answer = fns.run(tau, r.K_des, model.q_nominal, None)
    assert (answer.code, answer.iterations, answer.certified) == (INFEASIBLE, 0, False)
    data = fns.setup(tau, np.ravel(r.K_des, order="F"), model.q_nominal, np.zeros(model.m), 0)[0]
    f_fallback = np.asarray(fns.fallback.run(data)[0]).ravel()
    np.testing.assert_array_equal(answer.f, f_fallback)
