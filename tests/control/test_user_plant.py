"""The closed loop on the user's own hand: the MuJoCo plant is the model's MJCF file (its
inertia, damping and ranges), the tendon forces act through MuJoCo's tendon Jacobian, the
stiffness fit removes the full inertia, and ``simulate --model`` runs on a TOML model."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest

from forcedist.cli import main
from forcedist.control.cascade import CascadeParams, finger_of, posture
from forcedist.control.closed_loop import ClosedLoopParams, best_stiffness_error
from forcedist.control.finger import make_plant
from forcedist.control.loop import LoopRun
from forcedist.control.loop_metrics import measured_stiffness
from forcedist.control.mujoco_finger import MujocoFinger
from forcedist.control.report import report_command
from forcedist.control.stiffness import ImpedanceGuard, impedance_gain
from forcedist.errors import UsageError
from forcedist.models import get_model

THUMB = "examples/mjcf-thumb/thumb.toml"

# two massive links (their inertia couples the joints), joint springs and a tendon spring (a
# full stiffness K = diag(k_j) + k_s c c^T), damping; three fixed tendons drive it
CHAIN_XML = """<mujoco model="chain">
  <compiler angle="radian"/>
  <worldbody>
    <body name="upper">
      <joint name="a" type="hinge" axis="0 1 0" range="-1 1" stiffness="0.4" damping="0.02"/>
      <geom type="capsule" fromto="0 0 0 0.06 0 0" size="0.01" mass="0.1"/>
      <body name="lower" pos="0.06 0 0">
        <joint name="b" type="hinge" axis="0 1 0" range="-1 1" stiffness="0.2" damping="0.01"/>
        <geom type="capsule" fromto="0 0 0 0.05 0 0" size="0.01" mass="0.08"/>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="spring" stiffness="500">
      <joint joint="a" coef="0.01"/><joint joint="b" coef="0.01"/>
    </fixed>
    <fixed name="t1"><joint joint="a" coef="0.01"/></fixed>
    <fixed name="t2"><joint joint="b" coef="0.008"/></fixed>
    <fixed name="t3"><joint joint="a" coef="-0.01"/><joint joint="b" coef="-0.008"/></fixed>
  </tendon>
</mujoco>
"""
CHAIN_TOML = """name = "chain"
mjcf = "chain.xml"
tendons = ["t1", "t2", "t3"]
f_min = 5.0
f_max = 100.0

[springs.default]
law = "quadratic"
k0 = 1000.0
c = 4.0e6
"""
K_CHAIN = np.diag([0.4, 0.2]) + 500 * np.outer([0.01, 0.01], [0.01, 0.01])


@pytest.fixture(scope="module")
def chain(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("chain")
    (folder / "chain.xml").write_text(CHAIN_XML)
    (folder / "chain.toml").write_text(CHAIN_TOML)
    return folder / "chain.toml"


def _plant(model: str, q0=None, theta0=None, finger=None) -> MujocoFinger:
    finger = finger or finger_of(CascadeParams.for_model(model))
    n, m = len(finger.joint_names), len(finger.tendon_names)
    q0 = np.zeros(n) if q0 is None else q0
    theta0 = np.full(m, 2.0) if theta0 is None else theta0
    plant = make_plant("mujoco", finger, q0, theta0, 1e-4)
    assert isinstance(plant, MujocoFinger)
    return plant


def _reference(path: Path, qpos: np.ndarray):
    """The user's file compiled on its own by MuJoCo, at ``qpos``."""
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    return model, data


def test_the_plant_is_the_users_file(chain) -> None:
    """Mass matrix, damping, armature and ranges are the file's, at the plant's posture."""
    plant = _plant(str(chain), q0=np.array([0.1, -0.2]))
    ref, data = _reference(chain.parent / "chain.xml", plant.data.qpos)
    M = np.zeros((ref.nv, ref.nv))
    mujoco.mj_fullM(ref, data, M)
    assert abs(M[0, 1]) > 0.1 * M[1, 1]  # the links couple the joints
    np.testing.assert_allclose(plant.mass_matrix(), M, rtol=1e-12)
    np.testing.assert_allclose(plant.model.dof_damping, [0.02, 0.01])
    np.testing.assert_allclose(plant.model.jnt_range, ref.jnt_range)
    np.testing.assert_allclose(plant.q, [0.1, -0.2], atol=1e-15)
    np.testing.assert_allclose(plant.data.qpos, [-0.1, 0.2], atol=1e-15)  # the file's sense
    thumb = _plant(THUMB)
    np.testing.assert_allclose(thumb.model.dof_armature, 5e-4)  # the example's own default
    # the joints are held mid-range: the model's order, the file's ranges
    model = get_model(THUMB)
    np.testing.assert_allclose(thumb.data.qpos[thumb.qpos], posture(model))
    np.testing.assert_allclose(posture(model), [0.0, 0.0, 0.5, 0.6])


def test_the_loops_stiffness_is_the_models_at_the_posture() -> None:
    """K_mech of the loop (the K_imp correction, the (8.1) figures) is K_q of (7.1) with the
    derivative term of the thumb's spatial tendons, which its plant has too."""
    finger = finger_of(CascadeParams.for_model(THUMB))
    model = get_model(THUMB)
    f = np.random.default_rng(1).uniform(5.0, 120.0, model.m)
    K_q = model.evaluate(f, posture(model))[2]
    assert np.abs(K_q - finger.elastic_stiffness(f)).max() > 0.1  # the derivative term
    np.testing.assert_allclose(finger.joint_stiffness(f), K_q, atol=1e-12)


def test_the_plants_geometric_stiffness_is_the_derivative_term_of_7_1() -> None:
    """Tendons pulling with constant forces on the thumb's base: the joint stiffness the plant's
    geometry gives, -d(tau)/dq in the loop's coordinates, is the derivative term of (7.1) that
    the distribution plans with (negative here: pulled down from below, the base buckles)."""
    finger = finger_of(CascadeParams.for_model(THUMB))
    plant = _plant(THUMB, finger=finger)
    f = np.array([30.0, 25.0, 35.0, 20.0, 30.0, 30.0, 30.0, 30.0])

    def state(step: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The plant's q and the tendon torque P(q)^T f (the loop's tau) at qpos + step."""
        plant.data.qpos[plant.qpos] = np.asarray(finger.posture) + step
        mujoco.mj_fwdPosition(plant.model, plant.data)
        return plant.q, plant.tendon_jacobian().T @ f

    eps = 1e-6
    K = np.zeros((4, 4))
    for j, e in enumerate(np.eye(4)):
        (q_a, tau_a), (q_b, tau_b) = state(eps * e), state(-eps * e)
        K[:, j] = -(tau_a - tau_b) / (q_a[j] - q_b[j])  # -d tau / dq in the plant's own q
    G = np.einsum("i,ijk->jk", f, np.asarray(finger.geometric))
    assert G[0, 0] < -1.0
    np.testing.assert_allclose(K, G, atol=1e-6)


def test_tendon_forces_act_through_mujocos_tendon_jacobian() -> None:
    """The generalized force on the plant is MuJoCo's of pulling tendons, -ten_J^T f, with
    ten_J MuJoCo's (here by finite differences of its tendon lengths), whatever coupling
    forcedist's finger carries."""
    finger = finger_of(CascadeParams.for_model(THUMB))
    wrong = replace(finger, coupling=tuple((0.0,) * 4 for _ in range(8)))
    plant = _plant(THUMB, q0=np.array([0.2, -0.3, 0.1, 0.0]), finger=wrong)
    tau_ext = np.array([0.01, -0.02, 0.03, 0.0])
    # the force of the one MuJoCo step below, from the state it starts in
    qpos, f = plant.data.qpos.copy(), wrong.tendon.force(plant.theta, plant.path())
    plant.advance(np.zeros(8), tau_ext, 1e-4)
    ref, data = _reference(Path("examples/mjcf-thumb/thumb.xml"), qpos)
    J = np.zeros((8, 4))
    eps = 1e-7
    for j in range(4):
        for sign in (1.0, -1.0):
            data.qpos[:] = qpos
            data.qpos[plant.dof[j]] += sign * eps
            mujoco.mj_fwdPosition(ref, data)
            J[:, j] += sign * data.ten_length[plant.tendon_ids] / (2 * eps)
    # in the file's coordinates, which run opposite to the loop's: a pulling tendon shortens
    applied = plant.data.qfrc_applied[plant.dof] + tau_ext
    assert np.abs(applied).max() > 0.05  # the tendons pull
    np.testing.assert_allclose(applied, -J.T @ f, rtol=1e-6, atol=1e-9)


def test_the_stiffness_fit_removes_the_full_inertia(chain) -> None:
    """On the chain (full M(q)) under a sinusoidal load, the drives slack: the fit finds the
    file's K = diag(k_j) + k_s c c^T; with the diagonal of M only it does not."""
    plant = _plant(str(chain), theta0=np.full(3, -1e3))  # theta far back: every tendon slack
    T, n = 1e-3, 2000
    t = np.arange(n) * T
    tau_ext = np.column_stack(
        [0.02 * np.sin(2 * np.pi * 2.3 * t), 0.01 * np.sin(2 * np.pi * 3.1 * t)]
    )
    rec: dict[str, list] = {"q": [], "qd": [], "M": [], "tau_bias": []}
    for k in range(n):
        rec["q"].append(plant.q)
        rec["qd"].append(plant.qd.copy())
        rec["M"].append(plant.mass_matrix())
        rec["tau_bias"].append(plant.bias_torque())
        plant.advance(np.zeros(3), tau_ext[k], T)
    zeros = np.zeros((n, 2, 2))
    run = LoopRun(
        t=t,
        tau_ext=tau_ext,
        tau_des=tau_ext,
        tau=tau_ext,
        f_des=np.zeros((n, 3)),
        f=np.zeros((n, 3)),
        K_imp=zeros,
        K_mech_est=zeros,
        K_mech=zeros,
        K_eff_est=zeros,
        K_eff=zeros,
        projected=np.zeros(n),
        **{k: np.array(v) for k, v in rec.items()},
    )
    assert run.M[0, 0, 1] > 0.1 * run.M[0, 1, 1]  # the links couple the joints
    K = measured_stiffness(run, start=0.0)
    np.testing.assert_allclose(K, K_CHAIN, atol=0.01 * np.abs(K_CHAIN).max())
    diagonal = replace(run, M=np.einsum("kii->ki", run.M)[:, :, None] * np.eye(2))
    assert np.abs(measured_stiffness(diagonal, start=0.0) - K_CHAIN).max() > 0.05 * 0.45


def test_the_unreachable_target_is_out_of_reach(chain) -> None:
    reachable = ClosedLoopParams.for_model(str(chain))
    assert best_stiffness_error(reachable) < 1e-3
    assert best_stiffness_error(replace(reachable, stiffness="unreachable")) > 10.0


def test_the_report_names_the_model_it_ran_on() -> None:
    """The report's "generated by" line is the command that rewrites it."""
    for name, params in (("closed-loop", ClosedLoopParams), ("cascade", CascadeParams)):
        assert report_command(name, params()) == f"forcedist simulate {name}"
        on_model = params(model="examples/mjcf-finger/finger.toml")
        assert report_command(name, on_model) == (
            f"forcedist simulate {name} --model examples/mjcf-finger/finger.toml"
        )


TOML_ONLY = """name = "two-joint"
joints = ["mcp", "pip"]
tendons = ["f1", "f2", "e1", "e2"]
coupling = [[0.010, 0.006], [0.0, 0.007], [-0.010, -0.006], [0.0, -0.007]]
f_min = 5.0
f_max = 100.0

[springs.default]
law = "quadratic"
k0 = 1000.0
c = 4.0e6
"""


def test_simulate_cascade_on_a_toml_model_without_mjcf(tmp_path, monkeypatch, capsys) -> None:
    """The generated plant, the report in results/simulations/cascade/<model name>/."""
    (tmp_path / "hand.toml").write_text(TOML_ONLY)
    for_model = CascadeParams.for_model.__func__  # pyright: ignore[reportFunctionMemberAccess]

    def short(cls, name):
        params = for_model(cls, name)
        return replace(params, loop=replace(params.loop, duration=0.3))

    monkeypatch.setattr(CascadeParams, "for_model", classmethod(short))
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "cascade", "--model", "hand.toml"]) == 0
    out = tmp_path / "results" / "simulations" / "cascade" / "two-joint"
    report = json.loads((out / "metrics.json").read_text())
    assert report["parameters"]["loop"]["plant"] == "in-house"
    written = ("metrics.json", "metrics.md", "cascade.png")
    rows = report["tables"]["Runs"]
    assert [r["solver_statuses"] for r in rows] == ["solved: 301"] * 3
    assert all(r["f_true_min_N"] > 4.0 for r in rows)
    printed = capsys.readouterr().out.split()
    assert printed == [str(Path("results/simulations/cascade/two-joint") / f) for f in written]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["closed-loop", "--model", "no-such-hand.toml"], "no-such-hand.toml"),
        (["cascade", "--model", "no-such-model"], "no-such-model"),
        (["stiffness", "--model", "awiwi-index"], "--model: applies to cascade and closed-loop"),
    ],
)
def test_a_bad_model_is_one_line_exit_2(args, message, tmp_path, capsys) -> None:
    assert main(["simulate", *args, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "out").exists()


def test_tendons_that_buckle_the_joint_are_a_clear_error() -> None:
    """At f_max the thumb's base tendons' derivative term outweighs their springs: K_mech is
    indefinite and (8.1) has nothing to correct; one line says so, not a LinAlgError."""
    finger = finger_of(CascadeParams.for_model(THUMB))
    K_mech = finger.joint_stiffness(np.full(8, 120.0))
    assert np.linalg.eigvalsh(K_mech)[0] < 0.0
    with pytest.raises(UsageError, match=r"derivative term of \(7.1\)") as error:
        impedance_gain(np.eye(4), K_mech, ImpedanceGuard(loop_gain_max=3.0))
    assert "\n" not in str(error.value)
