"""The formulations are written once; CasADi and JAX must build the same functions."""

import casadi as ca
import numpy as np
import pytest

from forcedist import _jax, get_model
from forcedist.backend import CASADI, JAX
from forcedist.formulations import FORMULATIONS, objective
from forcedist.formulations.base import Params, numeric_params
from forcedist.formulations.kernel import POTENTIALS
from forcedist.symbolic import casadi_params, pack_params

jax, jnp = _jax.jax, _jax.jnp

CASES = [
    ("7.5", {}),
    ("7.5", {"norm": "max"}),
    ("7.6", {}),
    ("7.6", {"weight": tuple(tuple(1.0 + i + j for j in range(4)) for i in range(4))}),
    *[("7.7", {"potential": p}) for p in POTENTIALS],
    ("7.7", {"norm": "max", "width": 3.0}),
]


def _points(model, rng, count):
    for _ in range(count):
        q = model.q_nominal + rng.uniform(-0.4, 0.4, model.n) * (not model.constant_coupling)
        f = rng.uniform(-10.0, 140.0, model.m)  # also outside the force range (errata 9)
        _, tau, K = model.evaluate(rng.uniform(15, 100, model.m), q)
        yield f, numeric_params(model, tau, 1.3 * K, q)


@pytest.mark.parametrize("model_name", ["awiwi-index", "awiwi-thumb"])
@pytest.mark.parametrize(("key", "values"), CASES)
@_jax.float64
def test_casadi_and_jax_agree(model_name, key, values):
    model = get_model(model_name)
    form = FORMULATIONS[key]
    opts = form.make_options(values)
    sym, p = casadi_params(model)
    x = ca.SX.sym("x", form.variable_size(model))
    C = objective(CASADI, form.terms(CASADI, model, x, sym, opts), opts.norm)
    casadi_fn = ca.Function("c", [x, p], [C, ca.gradient(C, x)])

    def jax_cost(xv, tau, K, q, f0, basis):
        prm = Params(tau_des=tau, K_des=K, q=q, f0=f0, basis=basis)
        return objective(JAX, form.terms(JAX, model, xv, prm, opts), opts.norm)

    jax_fn = jax.jit(jax.value_and_grad(jax_cost))
    rng = np.random.default_rng(7)
    for f, prm in _points(model, rng, 5):
        xv = f if form.variable == "f" else prm.basis.T @ (f - prm.f0)
        c_ca, g_ca = casadi_fn(xv, pack_params(prm))
        c_jx, g_jx = jax_fn(xv, prm.tau_des, prm.K_des, prm.q, prm.f0, prm.basis)
        c_ca, g_ca = float(c_ca), np.asarray(g_ca).ravel()
        assert np.isfinite(c_ca) and np.all(np.isfinite(g_ca))
        assert abs(c_ca - float(c_jx)) <= 1e-10 * abs(c_ca)
        assert np.linalg.norm(g_ca - np.asarray(g_jx)) <= 1e-10 * np.linalg.norm(g_ca)


@pytest.mark.parametrize("model_name", ["awiwi-index", "awiwi-thumb"])
@_jax.float64
def test_joint_stiffness_agrees_across_backends(model_name):
    model = get_model(model_name)
    rng = np.random.default_rng(3)
    f = rng.uniform(5, 120, model.m)
    q = rng.uniform(-0.3, 0.3, model.n)
    K_jax = np.asarray(model.joint_stiffness(JAX, jnp.asarray(f), jnp.asarray(q)))
    K_ca = model.evaluate(f, q)[2]
    np.testing.assert_allclose(K_jax, K_ca, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(K_ca, K_ca.T, atol=1e-14)
