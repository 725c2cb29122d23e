"""The formulations are written once; CasADi and JAX must build the same functions; the
numeric evaluation of CasADi functions (:class:`Evaluator`) returns what CasADi computes."""

import pickle
from concurrent.futures import ThreadPoolExecutor

import casadi as ca
import numpy as np
import pytest

from forcedist import _jax, get_model
from forcedist.backend import CASADI, JAX, Evaluator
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


def _evaluated_function() -> ca.Function:
    """A function with every kind of output :class:`Evaluator` converts: a scalar, a column,
    a dense matrix and a sparse (lower triangular) one, and a call node inside."""
    x, y = ca.SX.sym("x", 3), ca.SX.sym("y", 2, 2)
    inner = ca.Function("inner", [x], [ca.sin(x) * x])
    lower = ca.tril(x @ x.T)
    return ca.Function(
        "f", [x, y], [ca.sum1(x) * y[0, 1], inner(x) + y[1, 0], y @ x[:2] @ x[:2].T, lower]
    )


def test_evaluator_returns_what_casadi_computes():
    """Every output equals CasADi's own evaluation, bit for bit, in shape and value; the inputs
    of a call do not leak into the next; a matrix input is read column by column."""
    fn = _evaluated_function()
    ev = Evaluator(fn)
    rng = np.random.default_rng(3)
    for _ in range(3):
        x, y = rng.normal(size=3), rng.normal(size=(2, 2))
        got, ref = ev(x, y), fn(x, y)
        assert isinstance(got[0], float) and got[0] == float(ref[0])
        assert got[1].shape == (3,) and np.array_equal(got[1], np.asarray(ref[1]).ravel())
        for g, r in zip(got[2:], ref[2:], strict=True):
            assert g.shape == r.shape and np.array_equal(g, np.asarray(r))
    assert np.count_nonzero(np.triu(got[3], 1)) == 0  # the sparse output's zeros stay zeros


def test_evaluator_outputs_are_copies_and_threads_do_not_share_buffers():
    """A returned array is not overwritten by the next call, and two threads evaluating at once
    get their own answers; a pickled evaluator evaluates the same."""
    fn = _evaluated_function()
    ev = Evaluator(fn)
    y = np.eye(2)
    first = ev(np.ones(3), y)[1]
    kept = first.copy()
    ev(np.full(3, 2.0), y)
    assert np.array_equal(first, kept)
    xs = [np.full(3, float(i)) for i in range(40)]
    with ThreadPoolExecutor(2) as pool:
        got = list(pool.map(lambda x: ev(x, y)[1], xs))
    for x, g in zip(xs, got, strict=True):
        assert np.array_equal(g, np.asarray(fn(x, y)[1]).ravel())
    again = pickle.loads(pickle.dumps(ev))
    assert np.array_equal(again(np.ones(3), y)[2], ev(np.ones(3), y)[2])


def test_evaluator_refuses_a_sparse_input():
    x = ca.SX.sym("x", ca.Sparsity.lower(2))
    with pytest.raises(ValueError, match="input i0 is not dense"):
        Evaluator(ca.Function("g", [x], [ca.sum1(ca.sum2(x))]))
