"""Routing in TOML: pulleys and via points. P(q) (automatic differentiation, CasADi and JAX)
matches central finite differences of the tendon lengths and the closed-form arm; K_q's
derivative term matches finite differences of the torque; errors name the field."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from forcedist import _jax
from forcedist.backend import CASADI, JAX
from forcedist.errors import FieldError
from forcedist.models import get_model
from forcedist.models.routing import ViaPoints
from forcedist.models.table import model_from_dict

EXAMPLE = Path(__file__).parents[1] / "examples" / "routed-finger" / "finger.toml"


@pytest.fixture(scope="module")
def finger():
    return get_model(str(EXAMPLE))


def test_coupling_matches_finite_differences_of_the_lengths(finger):
    q = ca.SX.sym("q", finger.n)
    h = ca.Function("h", [q], [finger.coupling.lengths(CASADI, q)])
    P_jax = _jax.float64(lambda x: np.asarray(finger.coupling.matrix(JAX, _jax.jnp.asarray(x))))
    rng = np.random.default_rng(11)
    eps = 1e-6
    for _ in range(10):
        q0 = rng.uniform(-0.2, 1.5, finger.n)
        fd = np.column_stack(
            [
                (np.asarray(h(q0 + eps * e)) - np.asarray(h(q0 - eps * e))).ravel() / (2 * eps)
                for e in np.eye(finger.n)
            ]
        )
        np.testing.assert_allclose(finger.P(q0), fd, rtol=0, atol=1e-10)
        np.testing.assert_allclose(P_jax(q0), fd, rtol=0, atol=1e-10)


def test_via_point_arm_is_the_closed_form(finger):
    via = ViaPoints(0.009, -0.6, 0.007, 0.6)  # the flexor's pip crossing in the example
    for q_pip in (-0.2, 0.0, 0.7, 1.5):
        assert finger.P(np.array([0.3, q_pip]))[0, 1] == pytest.approx(via.arm(q_pip), rel=1e-12)
        assert finger.P(np.array([0.3, q_pip]))[0, 0] == 0.008  # the mcp pulley


def test_stiffness_derivative_term_matches_finite_differences_of_torque(finger):
    rng = np.random.default_rng(5)
    f, q0 = rng.uniform(10.0, 90.0, finger.m), np.array([0.2, 0.8])
    eps = 1e-6

    def tau(q):
        return finger.evaluate(f, q)[1]

    fd = np.column_stack([(tau(q0 + eps * e) - tau(q0 - eps * e)) / (2 * eps) for e in np.eye(2)])
    P, _, K = finger.evaluate(f, q0)
    k = np.array(
        [float(s.stiffness(CASADI, ca.DM(fi))) for s, fi in zip(finger.springs, f, strict=True)]
    )
    np.testing.assert_allclose(K - P.T @ np.diag(k) @ P, fd, rtol=1e-6, atol=1e-9)
    assert np.abs(fd).max() > 1e-3  # the term is really there


def _data(**routing) -> dict:
    return {
        "joints": ["mcp", "pip"],
        "tendons": ["a", "b", "c"],
        "f_min": 5.0,
        "f_max": 100.0,
        "routing": routing,
        "springs": {"default": {"law": "quadratic", "k0": 1000.0, "c": 4e6}},
    }


def test_pulleys_only_give_a_constant_coupling():
    model = model_from_dict(
        _data(a={"mcp": 0.008, "pip": 0.006}, b={"mcp": -0.008, "pip": -0.006}, c={"pip": 0.005})
    )
    assert model.constant_coupling
    np.testing.assert_array_equal(model.P(), [[0.008, 0.006], [-0.008, -0.006], [0.0, 0.005]])


@pytest.mark.parametrize(
    ("routing", "field", "message"),
    [
        ({"a": {"mcp": 0.01}, "b": {"mcp": -0.01}}, "routing.c", "missing"),
        ({"a": {"dip": 0.01}}, "routing.a.dip", "not a joint name"),
        ({"a": {"mcp": "big"}}, "routing.a.mcp", "moment arm"),
        ({"a": {"mcp": {"via": [[0.01, 0.0]]}}}, "routing.a.mcp.via", r"\[\[a, alpha\]"),
        ({"a": {"mcp": {"via": [[0.0, 0.0], [0.01, 1.0]]}}}, "routing.a.mcp.via", "> 0"),
        ({"a": {"mcp": {"arm": 0.01}}}, "routing.a.mcp", "via"),
        ({"x": {"mcp": 0.01}}, "routing.x", "not a tendon"),
        (
            {"a": {"mcp": 0.01}, "b": {"mcp": -0.01}, "c": {"mcp": 0.005}},
            "routing",
            "rank of P",
        ),
    ],
)
def test_routing_errors_name_the_field(routing, field, message):
    with pytest.raises(FieldError, match=message) as err:
        model_from_dict(_data(**routing))
    assert err.value.field == field
