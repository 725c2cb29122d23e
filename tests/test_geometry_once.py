"""A wrapped hand's geometry at its nominal posture is evaluated once per model, not at every
request without q (a closed loop's every tick): P, the torque basis, and the planning model of
the closed loop with its numeric functions."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from forcedist.control.cascade import planning_model
from forcedist.models import get_model

WRAPPED = str(Path(__file__).parents[1] / "examples" / "mjcf-wrapped-finger" / "finger.toml")


def test_the_coupling_at_q_nominal_is_computed_once() -> None:
    model = get_model(WRAPPED)
    P = model.P()
    assert model.P() is P and not P.flags.writeable  # shared: nobody may change it
    np.testing.assert_array_equal(P, model.P(np.array(model.q_nominal)))
    pinv, W = model.torque_basis()
    assert model.torque_basis()[0] is pinv
    pinv_q, W_q = model.torque_basis(np.array(model.q_nominal))
    np.testing.assert_array_equal(pinv, pinv_q)
    np.testing.assert_array_equal(W, W_q)


def test_p_at_another_posture_is_the_jacobian_of_h() -> None:
    """P(q) alone (without the derivative term) is the coupling of the full evaluation."""
    model = get_model(WRAPPED)
    q = np.array(model.q_nominal) + 0.1
    np.testing.assert_array_equal(model.P(q), model.evaluate(np.ones(model.m), q)[0])
    with pytest.raises(ValueError):
        model.P()[0, 0] = 1.0


def test_the_planning_model_is_one_object_per_model_and_margin() -> None:
    planned = planning_model(WRAPPED, 0.25)
    assert planning_model(WRAPPED, 0.25) is planned
    assert planning_model(get_model(WRAPPED), 0.25) is planned
    other = planning_model(WRAPPED, 0.5)
    assert other is not planned
    np.testing.assert_allclose(other.f_min, planned.f_min + 0.25)
