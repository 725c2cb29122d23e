"""MJCF tendon geometry against MuJoCo itself: for random q, forcedist's h(q) and P(q) (CasADi
and JAX) equal MuJoCo's ``ten_length`` and tendon Jacobian (``ten_moment``; ``ten_J`` in MuJoCo
>= 3.3, stored sparse) to 1e-10, on the two example hands and on a general chain; refused
elements are named."""

from __future__ import annotations

import re
from pathlib import Path

import casadi as ca
import mujoco
import numpy as np
import pytest

from forcedist import _jax
from forcedist.backend import CASADI, JAX
from forcedist.errors import FieldError
from forcedist.models import get_model
from forcedist.models.awiwi import awiwi_thumb
from forcedist.models.mjcf import load_mjcf
from forcedist.models.table import model_from_dict

EXAMPLES = Path(__file__).parents[1] / "examples"

#: a chain with what the examples lack: rotated bodies (quat and euler), joint anchors off the
#: body origin, non-zero reference angles, via sites on three links, a tendon over two joints
#: with a fixed part, and a joint the model does not list (held at its reference)
CHAIN = """
<mujoco model="chain">
  <compiler angle="degree"/>
  <worldbody>
    <site name="w0" pos="0.01 -0.004 -0.02"/>
    <site name="w1" pos="-0.012 0.003 -0.025"/>
    <body name="l1" pos="0.002 0.001 0.003" euler="10 -20 30">
      <joint name="j1" type="hinge" axis="1 0.2 0" pos="0.001 0 0.002" ref="5"/>
      <joint name="j2" type="hinge" axis="0 1 0.3" pos="0 0.002 0"/>
      <geom size="0.005"/>
      <site name="s1" pos="0.006 0.002 0.015"/>
      <site name="s1b" pos="-0.007 -0.001 0.012"/>
      <body name="l2" pos="0 0 0.03" quat="0.9 0.1 -0.2 0.3">
        <joint name="j3" type="hinge" axis="0 0 1" pos="0.003 0 -0.001" ref="-10"/>
        <joint name="held" type="hinge" axis="0 1 0" ref="3"/>
        <geom size="0.004"/>
        <site name="s2" pos="0.005 0.001 0.01"/>
        <site name="s2b" pos="-0.004 0.002 0.011"/>
        <body name="l3" pos="0.001 0 0.02">
          <joint name="j4" type="hinge" axis="0.3 1 0" pos="0 0 0.001"/>
          <geom size="0.003"/>
          <site name="s3" pos="0.004 -0.001 0.008"/>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <spatial name="a"><site site="w0"/><site site="s1"/><site site="s2"/><site site="s3"/></spatial>
    <spatial name="b"><site site="w1"/><site site="s1b"/><site site="s2b"/></spatial>
    <spatial name="c"><site site="w0"/><site site="s1b"/></spatial>
    <fixed name="d"><joint joint="j3" coef="0.004"/><joint joint="j4" coef="-0.006"/></fixed>
    <spatial name="e"><site site="w1"/><site site="s1"/><site site="s3"/></spatial>
    <spatial name="f"><site site="s1"/><site site="s3"/></spatial>
  </tendon>
</mujoco>
"""


def _chain_file(tmp_path: Path) -> Path:
    path = tmp_path / "chain.xml"
    path.write_text(CHAIN)
    return path


def _mujoco_reference(xml: Path, joints, tendons, q: np.ndarray):
    """(ten_length, dense tendon Jacobian) of the chosen tendons and joints at q, the other
    joints at qpos0."""
    mj = mujoco.MjModel.from_xml_path(str(xml))
    d = mujoco.MjData(mj)
    d.qpos[:] = mj.qpos0
    jid = [mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joints]
    tid = [mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_TENDON, t) for t in tendons]
    for k, j in enumerate(jid):
        d.qpos[mj.jnt_qposadr[j]] = q[k]
    mujoco.mj_forward(mj, d)
    if hasattr(d, "ten_moment"):
        J = np.array(d.ten_moment).reshape(mj.ntendon, mj.nv)
    else:  # sparse rows (MuJoCo >= 3.3)
        J = np.zeros((mj.ntendon, mj.nv))
        for t in range(mj.ntendon):
            a, k = mj.ten_J_rowadr[t], mj.ten_J_rownnz[t]
            J[t, mj.ten_J_colind[a : a + k]] = d.ten_J[a : a + k]
    dofs = [mj.jnt_dofadr[j] for j in jid]
    return np.array(d.ten_length)[tid], J[np.ix_(tid, dofs)]


CASES = {
    "finger": (EXAMPLES / "mjcf-finger" / "finger.xml", None, None),
    "thumb": (EXAMPLES / "mjcf-thumb" / "thumb.xml", ("cmc_abd", "cmc_flex", "mcp", "ip"), None),
    "chain": (None, ("j4", "j1", "j3", "j2"), ("a", "b", "c", "d", "e", "f")),
}


@pytest.mark.parametrize("case", list(CASES))
def test_lengths_and_coupling_equal_mujoco(case, tmp_path):
    xml, joints, tendons = CASES[case]
    xml = xml or _chain_file(tmp_path)
    hand = load_mjcf(xml, joints, tendons)
    coupling = hand.coupling
    rng = np.random.default_rng(7)
    if hasattr(coupling, "lengths"):  # spatial tendons: h(q) and P(q) = dh/dq, both backends
        qs = ca.SX.sym("q", len(hand.joints))
        casadi_fn = ca.Function(
            "g", [qs], [coupling.lengths(CASADI, qs), coupling.matrix(CASADI, qs)]
        )
        backends = {
            "casadi": lambda q: [np.asarray(v) for v in casadi_fn(q)],
            "jax": _jax.float64(
                lambda q: [
                    np.asarray(fn(JAX, _jax.jnp.asarray(q)))
                    for fn in (coupling.lengths, coupling.matrix)
                ]
            ),
        }
    else:  # fixed tendons: a constant P, and h = P q
        backends = {"constant": lambda q: [coupling.P @ q, coupling.P]}
    for _ in range(20):
        q = hand.q_ref + rng.uniform(-0.8, 0.8, len(hand.joints))
        L_mj, J_mj = _mujoco_reference(xml, hand.joints, hand.tendons, q)
        for name, fn in backends.items():
            L, P = fn(q)
            np.testing.assert_allclose(L.ravel(), L_mj, rtol=0, atol=1e-10, err_msg=name)
            np.testing.assert_allclose(P, J_mj, rtol=0, atol=1e-10, err_msg=name)
    assert np.abs(J_mj).max() > 1e-3  # a real coupling, not zeros


def test_mjcf_thumb_is_the_builtin_thumb():
    """Same P(q) and K_q(f, q), derivative term of (7.1) included, as awiwi-thumb."""
    builtin, mjcf = awiwi_thumb(), get_model(str(EXAMPLES / "mjcf-thumb" / "thumb.toml"))
    assert mjcf.coupling.block_structure == builtin.coupling.block_structure
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, f = rng.uniform(-0.5, 0.5, 4), rng.uniform(5.0, 120.0, 8)
        for a, b in zip(builtin.evaluate(f, q), mjcf.evaluate(f, q), strict=True):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_finger_example_is_a_constant_coupling():
    model = get_model(str(EXAMPLES / "mjcf-finger" / "finger.toml"))
    assert model.constant_coupling and model.joints == ("mcp", "pip", "dip")
    assert model.P()[3].tolist() == [-0.008, -0.011, -0.005]


@pytest.mark.parametrize(
    ("body", "tendon", "message"),
    [
        ('<joint name="j" type="ball"/>', "", "joint 'j' is a ball joint"),
        ('<joint name="j" type="slide"/>', "", "joint 'j' is a slide joint"),
        ('<freejoint name="j"/>', "", "joint 'j' is a free joint"),
        (
            '<joint name="j"/><geom name="knuckle" type="cylinder" size="0.01 0.01"/>'
            '<site name="in" pos="0.002 0 0.003"/>',
            '<spatial name="t"><site site="w"/><geom geom="knuckle" sidesite="in"/>'
            '<site site="s"/></spatial>',
            "tendon 't': side site 'in' of geom 'knuckle' is inside the geom",
        ),
        (
            '<joint name="j" axis="0 1 0"/>'
            '<geom name="knuckle" type="cylinder" size="0.004 0.01" pos="0.01 0 0.005"/>',
            '<spatial name="t"><site site="w"/><geom geom="knuckle" sidesite="w"/>'
            '<site site="s"/></spatial>',
            "tendon 't': side site 'w' of geom 'knuckle' moves relative to the geom",
        ),
        ('<joint name="j"/>', '<spatial><site site="w"/><site site="s"/></spatial>', "no name"),
        ("<joint/>", '<spatial name="t"><site site="w"/><site site="s"/></spatial>', "no name"),
    ],
)
def test_unsupported_elements_are_refused_by_name(body, tendon, message, tmp_path):
    tendon = tendon or '<spatial name="t"><site site="w"/><site site="s"/></spatial>'
    xml = tmp_path / "bad.xml"
    xml.write_text(
        f'<mujoco><worldbody><site name="w" pos="0 0 -0.01"/><body pos="0 0 0.01">{body}'
        f'<geom size="0.01"/><site name="s" pos="0.01 0 0"/></body></worldbody>'
        f"<tendon>{tendon}</tendon></mujoco>"
    )
    with pytest.raises(FieldError, match=re.escape(message)):
        load_mjcf(xml)


def _toml(tmp_path: Path, **extra) -> dict:
    (tmp_path / "finger.xml").write_text((EXAMPLES / "mjcf-finger" / "finger.xml").read_text())
    data = {
        "mjcf": "finger.xml",
        "f_min": 5.0,
        "f_max": 100.0,
        "springs": {"default": {"law": "quadratic", "k0": 1000.0, "c": 4e6}},
    }
    data.update(extra)
    return data


@pytest.mark.parametrize(
    ("extra", "field", "message"),
    [
        ({"coupling": [[1.0]]}, "coupling", "either 'coupling' or 'mjcf'"),
        ({"mjcf": "../etc/passwd"}, "mjcf", "an .xml file"),
        ({"mjcf": "missing.xml"}, "mjcf", "no such file"),
        ({"joints": ["mcp", "knuckle"]}, "joints", "'knuckle' is not in finger.xml"),
        ({"tendons": ["fds", "interosseus", "mcp_extensor"]}, "mjcf", "rank of P"),
        (
            {"springs": {"flexor": {"law": "quadratic", "k0": 1.0, "c": 0.0}}},
            "springs.flexor",
            "neither",
        ),
    ],
)
def test_toml_with_mjcf_errors_name_the_field(extra, field, message, tmp_path):
    with pytest.raises(FieldError, match=message) as err:
        model_from_dict(_toml(tmp_path, **extra), "hand.toml", tmp_path)
    assert err.value.field == field


def test_toml_with_mjcf_chooses_and_orders_tendons(tmp_path):
    data = _toml(tmp_path, tendons=["extensor", "fdp", "fds", "interosseus"])
    model = model_from_dict(data, "hand.toml", tmp_path)
    assert model.tendons == ("extensor", "fdp", "fds", "interosseus")
    np.testing.assert_allclose(model.P()[0], [-0.008, -0.011, -0.005])
    assert model.q_range is not None and model.q_range[1].tolist() == [0.0, 1.8]
