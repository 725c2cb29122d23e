"""Wrapping geoms and pulleys in MJCF tendons against MuJoCo itself.

For each test model (tests/data/wrapping: a sphere, a cylinder, each with and without side
sites, a pulley with divisors, several wraps in one tendon; and the example finger that wraps at
every joint), forcedist's h(q) and P(q) = dh/dq, in CasADi and in JAX, equal MuJoCo's
``ten_length`` and dense tendon Jacobian to 1e-9 relative at 1000 random postures over the joint
ranges and at postures within 1e-6 rad of a wrap/unwrap switch (found by bisection on MuJoCo's
own wrapped/straight state), and d2h/dq2 (CasADi's, as in IPOPT and the generated C; JAX's
compile of the second derivative costs a minute per model) equals central differences of
MuJoCo's Jacobian. The (7.6) solvers return forces whose torque is exact by MuJoCo's Jacobian
on the wrapped finger, also on either side of a switch.
"""

from __future__ import annotations

import functools
import itertools
from pathlib import Path

import casadi as ca
import mujoco
import numpy as np
import pytest
from mujoco_tendons import MuJoCo

from forcedist import _jax
from forcedist.backend import CASADI, JAX
from forcedist.errors import FieldError
from forcedist.models import get_model
from forcedist.models.mjcf import MjcfHand, load_mjcf
from forcedist.problem import Request
from forcedist.solve import make_solver

DATA = Path(__file__).parent / "data" / "wrapping"
FINGER = Path(__file__).parents[1] / "examples" / "mjcf-wrapped-finger"
MODELS = {
    **{m: DATA / f"{m}.xml" for m in ("sphere", "sphere_side", "cylinder", "cylinder_side")},
    "pulley": DATA / "pulley.xml",
    "multi": DATA / "multi.xml",
    "finger": FINGER / "finger.xml",
}
RANDOM = 1000
#: distances from a switch (rad, along the bisection line)
NEAR = (1e-6, -1e-6, 1e-8, -1e-8, 1e-10, -1e-10)
SWITCHES = 12
STEP = 1e-7  # central differences of MuJoCo's Jacobian


@functools.cache
def _hand(name: str) -> MjcfHand:
    return load_mjcf(MODELS[name])


def _casadi(hand: MjcfHand):
    """Postures (rows) to h, P and d2h/dq2 (tendon x joint x joint) by one mapped CasADi
    function."""
    coupling, n = hand.coupling, len(hand.joints)
    q = ca.SX.sym("q", n)
    P = coupling.matrix(CASADI, q)
    H = ca.jacobian(ca.vec(P), q)  # entry (i + m j, k) = d2h_i / dq_j dq_k
    one = ca.Function("one", [q], [coupling.lengths(CASADI, q), ca.vec(P), ca.vec(H)])

    def batch(qs: np.ndarray) -> tuple[np.ndarray, ...]:
        h, p, hh = (np.asarray(v) for v in one.map(qs.shape[0])(qs.T))
        m = h.shape[0]
        return (
            h.T,
            p.T.reshape(-1, n, m).transpose(0, 2, 1),
            hh.T.reshape(-1, n, n, m).transpose(0, 3, 2, 1),
        )

    return batch


@_jax.float64
def _jax_batch(hand: MjcfHand, qs: np.ndarray, curvature: bool) -> tuple[np.ndarray, ...]:
    """h, P and, with ``curvature``, d2h/dq2 at postures (rows) by one jitted, vmapped JAX
    function."""
    jax, coupling = _jax.jax, hand.coupling

    def point(x):
        def matrix(y):
            return coupling.matrix(JAX, y)

        out = coupling.lengths(JAX, x), matrix(x)
        return (*out, jax.jacfwd(matrix)(x)) if curvature else out

    return tuple(np.asarray(v) for v in jax.jit(jax.vmap(point))(_jax.jnp.asarray(qs)))


#: the model whose d2h/dq2 is also checked in JAX: a sphere and cylinders, with and without a
#: side site, in one tendon (one only: JAX compiles the second derivative in about a minute)
JAX_CURVATURE = "multi"


def _near_switches(state, postures: np.ndarray, count: int, deltas) -> list[np.ndarray]:
    """Postures near ``count`` switches of ``state`` (a posture's wrap state): between
    consecutive ``postures`` whose states differ, bisection to a switch, then the points at
    ``deltas`` (rad) from it along the line."""
    near = []
    for qa, qb in itertools.pairwise(postures):
        start = state(qa)
        if len(near) == count * len(deltas) or state(qb) == start:
            continue
        low, high = 0.0, 1.0
        for _ in range(60):
            mid = 0.5 * (low + high)
            low, high = (mid, high) if state(qa + mid * (qb - qa)) == start else (low, mid)
        direction = (qb - qa) / np.linalg.norm(qb - qa)
        near += [qa + high * (qb - qa) + delta * direction for delta in deltas]
    return near


@functools.cache
def _postures(name: str) -> tuple[np.ndarray, np.ndarray, int]:
    """Random postures over the joint ranges and postures at ``NEAR`` from ``SWITCHES`` switches
    between them; also the number of switches found."""
    hand, mj = _hand(name), MuJoCo(MODELS[name])
    rng = np.random.default_rng(21)
    random = rng.uniform(hand.q_range[:, 0], hand.q_range[:, 1], (RANDOM, len(hand.joints)))
    near = _near_switches(mj.state, random, SWITCHES, NEAR)
    return random, np.array(near), len(near) // len(NEAR)


@functools.cache
def _curved(name: str) -> np.ndarray:
    """Where d2h/dq2 is compared: 100 random postures and the points 1e-6 from each switch
    (NEAR[:2]) whose difference stencil stays on one side of it."""
    hand, mj = _hand(name), MuJoCo(MODELS[name])
    random, near, _ = _postures(name)
    close = near.reshape(SWITCHES, len(NEAR), -1)[:, :2].reshape(-1, len(hand.joints))
    one_sided = [
        all(mj.state(q + s * STEP * e) == mj.state(q) for e in np.eye(len(q)) for s in (1, -1))
        for q in close
    ]
    return np.vstack([random[:100], close[one_sided]])


def _relative(ours: np.ndarray, ref: np.ndarray, scale: float | None = None) -> float:
    """Max over postures of max |ours - ref| / max |ref| (per posture, or ``scale``)."""
    axes = tuple(range(1, ref.ndim))
    size = np.abs(ref).max(axis=axes) if scale is None else scale
    return float((np.abs(ours - ref).max(axis=axes) / size).max())


def _reference(name: str, postures: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mj = MuJoCo(MODELS[name])
    reference = [mj.at(q) for q in postures]
    return np.array([r[0] for r in reference]), np.array([r[1] for r in reference])


@pytest.mark.parametrize("name", list(MODELS))
def test_casadi_lengths_coupling_and_curvature_equal_mujoco(name):
    """h and P at the random and near-switch postures (1e-9), d2h/dq2 at 100 random postures and
    1e-6 from each switch against differences of MuJoCo's Jacobian (1e-6 of the model's largest
    entry: the differences' own error)."""
    hand, mj = _hand(name), MuJoCo(MODELS[name])
    assert hand.joints == tuple(
        mujoco.mj_id2name(mj.m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(mj.m.njnt)
    )
    random, near, found = _postures(name)
    assert found == SWITCHES  # the model switches between wrapped and straight in its ranges
    # every wrapping geom of the model is wrapped at some postures and not at others
    kinds = (int(mujoco.mjtWrap.mjWRAP_SPHERE), int(mujoco.mjtWrap.mjWRAP_CYLINDER))
    geoms = {int(mj.m.wrap_objid[w]) for w in range(mj.m.nwrap) if int(mj.m.wrap_type[w]) in kinds}
    paths = [set(mj.state(q)) for q in random]
    for g in geoms:
        assert 0 < sum(g in path for path in paths) < RANDOM, g
    curved = _curved(name)
    assert len(curved) >= 100 + SWITCHES
    postures = np.vstack([random, near, curved])
    L, J = _reference(name, postures)
    H_fd = np.array([mj.hessian(q, STEP) for q in curved])
    h, P, H = _casadi(hand)(postures)
    H = H[-len(curved) :]
    errors = (
        float((np.abs(h - L) / np.abs(L)).max()),
        _relative(P, J),
        _relative(H, H_fd, float(np.abs(H_fd).max())),
    )
    print(f"\n{name} casadi: h {errors[0]:.1e} P {errors[1]:.1e} d2h {errors[2]:.1e}")
    assert np.isfinite(h).all() and np.isfinite(P).all() and np.isfinite(H).all()
    assert errors[0] <= 1e-9 and errors[1] <= 1e-9 and errors[2] <= 1e-6, errors


@pytest.mark.parametrize("name", list(MODELS))
def test_jax_lengths_and_coupling_equal_mujoco(name):
    """As in CasADi: h and P to 1e-9, and d2h/dq2 on ``JAX_CURVATURE`` (the derivative term of
    the batch and gradient solvers)."""
    random, near, _ = _postures(name)
    postures = np.vstack([random, near])
    L, J = _reference(name, postures)
    curvature = name == JAX_CURVATURE
    curved = _curved(name) if curvature else np.empty((0, len(_hand(name).joints)))
    h, P, *H = _jax_batch(_hand(name), np.vstack([postures, curved]), curvature)
    errors = [float((np.abs(h[: len(L)] - L) / np.abs(L)).max()), _relative(P[: len(J)], J)]
    if curvature:
        H_fd = np.array([MuJoCo(MODELS[name]).hessian(q, STEP) for q in curved])
        errors.append(_relative(H[0][len(L) :], H_fd, float(np.abs(H_fd).max())))
        assert np.isfinite(H[0]).all() and errors[2] <= 1e-6, errors
    print(f"\n{name} jax: " + " ".join(f"{e:.1e}" for e in errors))
    assert np.isfinite(h).all() and np.isfinite(P).all()
    assert errors[0] <= 1e-9 and errors[1] <= 1e-9, errors


@pytest.mark.parametrize("solver", ["ipopt", "global", "realtime"])
def test_solvers_give_the_torque_by_mujocos_jacobian(solver):
    """(7.6) on the wrapped finger at random postures and 1e-7 rad either side of two
    wrap/unwrap switches: forces in bounds whose torque, by MuJoCo's own tendon Jacobian at the
    request's q, is the desired one (1e-9 N m)."""
    model = get_model(str(FINGER / "finger.toml"))
    mj = MuJoCo(FINGER / "finger.xml")
    names = [mujoco.mj_id2name(mj.m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(mj.m.njnt)]
    dofs = [names.index(j) for j in model.joints]
    assert model.q_range is not None
    rng = np.random.default_rng(5)
    run = make_solver(solver, model, "7.6", {})

    def full(q: np.ndarray) -> np.ndarray:  # the MJCF posture from the model's joints
        posture = np.array(mj.m.qpos0)
        posture[dofs] = q
        return posture

    random = rng.uniform(model.q_range[:, 0], model.q_range[:, 1], (40, model.n))
    near = _near_switches(lambda q: mj.state(full(q)), random, 2, (1e-7, -1e-7))
    assert len(near) == 4  # on either side of two wrap/unwrap switches
    for i, q in enumerate([*random[:3], *near]):
        _, tau, K = model.evaluate(rng.uniform(20.0, 70.0, model.m), q)
        result = run.run(Request(tau_des=tau, K_des=K, q=q, id=f"wrapped-{i}"))
        assert result.success, (result.status, result.error)
        J = mj.at(full(q))[1][:, dofs]
        assert np.abs(J.T @ result.f - tau).max() <= 1e-9
        assert (result.f >= model.f_min).all() and (result.f <= model.f_max).all()


def test_a_refused_side_site_blocks_only_its_own_tendon(tmp_path):
    """A tendon the model does not choose is not checked: the file loads without it."""
    xml = tmp_path / "hand.xml"
    text = (DATA / "sphere.xml").read_text()
    text = text.replace('<site name="a2"', '<site name="inside" pos="0.001 0 0"/><site name="a2"')
    old, new = '<geom geom="ball"/><site site="b2"/>', '<geom geom="ball" sidesite="inside"/>'
    xml.write_text(text.replace(old, new + '<site site="b2"/>', 1))
    with pytest.raises(FieldError, match="'t2': side site 'inside' of geom 'ball' is inside"):
        load_mjcf(xml)
    assert load_mjcf(xml, tendons=("t1", "t3")).tendons == ("t1", "t3")
