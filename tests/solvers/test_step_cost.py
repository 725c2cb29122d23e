"""The arithmetic of the exported local step (issue 22, "a faster step"): the sparse kernel
frame it computes in, the spring law's branches below f_min decided away, and the same steps
as in the orthonormal basis."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from forcedist.backend import CASADI
from forcedist.bench.config import load_config
from forcedist.bench.suites import make_suite
from forcedist.exported import resolve_export
from forcedist.exported.interior_point import SETTLE_STEP, STEP_TOL
from forcedist.exported.realtime import METHODS as METHOD_CLASSES
from forcedist.exported.realtime import RealtimeFunctions, stiffness_residual
from forcedist.exported.request import RequestData
from forcedist.exported.sx import at_least, decide_above, kernel_frame
from forcedist.formulations import get_formulation
from forcedist.models import get_model
from forcedist.solve import make_solver
from forcedist.springs import PiecewiseSpring, QuadraticSpring

METHODS = ("realtime", "active-set")


def test_the_index_finger_frame_is_sparse_and_spans_the_kernel():
    model = get_model("awiwi-index")
    G = model.torque_basis()[1]
    frame = kernel_frame(ca.DM(G))
    B = np.asarray(ca.DM(frame.B))
    # one tendon pair or quadruple per column, entries +-1: the products with B are additions
    assert np.count_nonzero(B) == 8
    assert set(np.abs(B[B != 0])) == {1.0}
    to_x, from_x = np.asarray(ca.DM(frame.to_x)), np.asarray(ca.DM(frame.from_x))
    np.testing.assert_allclose(G @ to_x, B, atol=1e-14)
    np.testing.assert_allclose(from_x @ to_x, np.eye(4), atol=1e-14)
    np.testing.assert_allclose(np.asarray(ca.DM(frame.metric)), np.linalg.inv(B.T @ B))
    np.testing.assert_allclose(model.P(model.q_nominal).T @ B, 0.0, atol=1e-15)


@pytest.mark.parametrize("model_name", ["awiwi-index", "awiwi-thumb"])
def test_the_frame_gives_the_products_of_the_orthonormal_basis(model_name):
    """G x, G^T v, G^T diag(d) G and G G^T v through the sparse frame equal the dense
    products to rounding (the certificates' linear algebra uses them)."""
    G = kernel_frame(ca.DM(get_model(model_name).torque_basis()[1]))
    Gd = np.asarray(get_model(model_name).torque_basis()[1])
    m, r = Gd.shape
    rng = np.random.default_rng(5)
    x, v, d = rng.normal(size=r), rng.normal(size=m), rng.uniform(0, 1, m)
    for got, want in (
        (G.g(ca.DM(x)), Gd @ x),
        (G.g_t(ca.DM(v)), Gd.T @ v),
        (G.gram(ca.DM(d)), Gd.T @ np.diag(d) @ Gd),
        (G.project(ca.DM(v)), Gd @ (Gd.T @ v)),
    ):
        np.testing.assert_allclose(np.asarray(ca.DM(got)).reshape(np.shape(want)), want, atol=1e-13)


def test_a_symbolic_basis_keeps_its_coordinates():
    G = ca.SX.sym("G", 8, 4)
    frame = kernel_frame(G)
    assert frame.B is G and frame.to_x is None and frame.from_x is None


def test_the_quadratic_law_above_f_min_is_its_square_root_branch():
    law = QuadraticSpring(k0=1000.0, c=4.0e6)
    u = ca.SX.sym("u", 3)
    jet = ca.vertcat(*law.jet(CASADI, u))
    decided = decide_above(jet, u, ca.DM([5.0, 5.0, 5.0]))
    ops = ca.Function("f", [u], [decided])
    assert ca.OP_EXP not in {ops.instruction_id(k) for k in range(ops.n_instructions())}
    f = np.array([5.0, 40.0, 120.0])
    np.testing.assert_array_equal(ops(f), ca.Function("g", [u], [jet])(f))


def test_a_sparse_expression_keeps_its_entries_in_place():
    """Structural zeros before a decided entry (the relaxation's terms: a rho_i that is 0 by
    structure) leave every entry where it was (the nonzeros were once written densely,
    shifting them up)."""
    law = QuadraticSpring(k0=1000.0, c=4.0e6)
    u, v = ca.SX.sym("u", 2), ca.SX.sym("v")
    expr = ca.vertcat(ca.SX(1, 1), law.jet(CASADI, u)[0], ca.SX(1, 1), v * u[0], ca.SX(1, 1))
    decided = decide_above(expr, u, ca.DM([5.0, 5.0]))
    assert decided.sparsity() == expr.sparsity()
    args = ([7.0, 60.0], 3.0)
    np.testing.assert_array_equal(
        ca.Function("f", [u, v], [decided])(*args), ca.Function("g", [u, v], [expr])(*args)
    )


def test_a_bound_below_the_branch_point_decides_nothing():
    law = QuadraticSpring(k0=1000.0, c=4.0e6)
    u = ca.SX.sym("u")
    jet = ca.vertcat(*law.jet(CASADI, u))
    decided = ca.Function("f", [u], [decide_above(jet, u, ca.DM(-1.0))])
    assert ca.OP_EXP in {decided.instruction_id(k) for k in range(decided.n_instructions())}
    np.testing.assert_allclose(decided(-0.5), ca.Function("g", [u], [jet])(-0.5), rtol=1e-15)


def test_a_table_law_is_left_as_it_is():
    law = PiecewiseSpring.from_table(np.array([0.0, 1e-3, 2e-3, 3e-3]), np.array([0, 5, 15, 40]))
    u = ca.SX.sym("u")
    jet = ca.vertcat(*law.jet(CASADI, u))
    assert decide_above(jet, u, ca.DM(5.0)) is jet


def test_at_least_is_exact_in_range():
    x = ca.SX.sym("x", 3)
    f = ca.Function("f", [x], [at_least(x, ca.DM([1.0, 1.0, 1.0]))])
    np.testing.assert_array_equal(np.asarray(f([0.3, 1.0, 7.1])).ravel(), [1.0, 1.0, 7.1])


def _step(model, method: str, symbolic_basis: bool) -> ca.Function:
    """The step of ``method`` on (7.6), with the model's constant basis (so in the sparse
    frame) or with the same basis as a symbol (the orthonormal coordinates)."""
    r = resolve_export("realtime", {"multistart": "false"})
    rd = RequestData(model, "fd")
    iteration = METHOD_CLASSES[method](model.kernel_dim, model.m, r.options)
    form = get_formulation("7.6")
    residual, local = stiffness_residual(model, form, r.formulation_options, rd.params)
    state = ca.SX.sym("state", iteration.size)
    G = ca.SX.sym("G", model.m, model.kernel_dim) if symbolic_basis else rd.params.basis
    out = iteration.step(state, rd.params.f0, G, rd.lo, rd.hi, residual, local)
    return ca.Function("step", [state, rd.d, ca.vec(G) if symbolic_basis else ca.SX(0, 1)], [*out])


@pytest.mark.parametrize("method", METHODS)
def test_the_frame_takes_the_steps_of_the_orthonormal_basis(method):
    """Steps from five warm starts (the previous forces random in bounds): the same next
    state and flag in both coordinates, to rounding."""
    model = get_model("awiwi-index")
    G = np.ravel(model.torque_basis()[1], order="F")
    in_frame, plain = _step(model, method, False), _step(model, method, True)
    r = resolve_export("realtime", {"multistart": "false"})
    fns = RealtimeFunctions(
        model, get_formulation("7.6"), r.formulation_options, r.options, method=method
    )
    # the active set's penalty rho ~ 1e10 on a held tendon amplifies rounding: once one is
    # held its steps agree in any two bases only to about 1e-3 (its answers to about 1e-4 N),
    # so only its first step (nothing held yet) is compared
    steps = 3 if method == "realtime" else 1
    rng = np.random.default_rng(3)
    for _ in range(5):
        f = rng.uniform(20.0, 100.0, model.m)
        A = rng.normal(size=(4, 4))
        tau = model.P(model.q_nominal).T @ rng.uniform(20.0, 100.0, model.m)
        data = fns.setup(tau, np.ravel(A @ A.T), np.zeros(4), f, 1)[0]
        state = np.asarray(fns.start(data, f, 1, 0)).ravel()
        for _ in range(steps):
            (a, flag_a, _), (b, flag_b, _) = in_frame(state, data, []), plain(state, data, G)
            np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-9, atol=1e-9)
            assert float(flag_a) == float(flag_b)
            state = np.asarray(a).ravel()


@pytest.mark.parametrize("method", METHODS)
def test_the_index_finger_step_evaluates_no_law_branch_below_f_min(method):
    """The quadratic law's exponential continuation for f < 0 (before: 16 exp a step, at the
    forces and at the trial point) is not in the generated step."""
    model = get_model("awiwi-index")
    r = resolve_export("realtime", {})
    step = RealtimeFunctions(
        model, get_formulation("7.6"), r.formulation_options, r.options, method=method
    ).step
    assert ca.OP_EXP not in {step.instruction_id(k) for k in range(step.n_instructions())}


def test_a_step_within_settle_step_ends_the_start():
    """On 60 warm awiwi-index trajectory ticks (the first start, from the previous answer)
    a start ends by a call that only finds the convergence (flag 1) only after a step that
    moved the forces by more than SETTLE_STEP; steps between STEP_TOL and SETTLE_STEP occur
    and settle (flag 3: the next state is the answer)."""
    model = get_model("awiwi-index")
    cfg = load_config()
    fns = make_solver("realtime", model).impl.functions
    r = model.kernel_dim
    ticks = make_suite("trajectory", model, cfg.suite("trajectory"), cfg.seed).cases[:60]
    prev, settled_between = None, 0
    for case in ticks:
        req = case.request
        q = model.q_nominal if req.q is None else req.q
        fp, have = (np.zeros(model.m), 0.0) if prev is None else (prev, 1.0)
        data = np.asarray(fns.setup(req.tau_des, np.ravel(req.K_des, order="F"), q, fp, have)[0])
        state, moved = np.asarray(fns.start_first(data, fp, have)).ravel(), None
        while True:
            nxt, raw, _ = (np.asarray(a).ravel() for a in fns.step(state, data))
            step = float(np.linalg.norm(nxt[:r] - state[:r]))
            if raw[0] == 1:
                assert moved is None or moved > SETTLE_STEP
                break
            if raw[0] == 3:
                settled_between += STEP_TOL < step <= SETTLE_STEP
                break
            assert raw[0] == 0
            state, moved = nxt, step
        prev = fns.run(req.tau_des, req.K_des, q, prev).f
    assert settled_between > 0
