"""Tendon models as MyoSuite publishes them (tests/data/published/myosuite, unmodified files of
the ``myo-sim`` package): a 4-joint finger whose 5 tendons wrap a sphere and two cylinders with
the extensor branching through pulleys, and a 2-joint arm whose 6 tendons wrap cylinders with
side sites, including files whose root is ``<mujocoinclude>`` and one resolved against the
including file's folder (as MuJoCo does). Each loads, ``models --check`` exits 0, h(q) and P(q)
equal MuJoCo's own at random postures, and the certified global solver's forces give the
desired torque by MuJoCo's tendon Jacobian. (The shares over many requests are measured by
``benchmarks/tools/published_models.py``.)
"""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import mujoco
import numpy as np
import pytest
from mujoco_tendons import MuJoCo

from forcedist.backend import CASADI
from forcedist.cli import main
from forcedist.models import get_model
from forcedist.models.mjcf_source import clean_mjcf
from forcedist.problem import Request
from forcedist.solve import make_solver

DATA = Path(__file__).parent / "data" / "published" / "myosuite"
MODELS = {
    "finger": "legacy/finger/myofinger_v0.xml",
    "elbow": "legacy/elbow/myoelbow_2dof6muscles.xml",
}


def _reference(name: str) -> MuJoCo:
    """MuJoCo compiling the file (meshes replaced by placeholders: the elbow's are not
    shipped, and they do not move a tendon)."""
    return MuJoCo(xml=clean_mjcf(DATA / MODELS[name], folder=DATA).xml)


def _dofs(model, mj: MuJoCo) -> list[int]:
    names = [mujoco.mj_id2name(mj.m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(mj.m.njnt)]
    return [names.index(j) for j in model.joints]


@pytest.mark.parametrize("name", list(MODELS))
def test_published_model_passes_the_check(name, capsys):
    assert main(["models", "--check", str(DATA / f"{name}.toml")]) == 0
    out = capsys.readouterr().out
    assert "kernel dimension" in out and "torque box" in out


@pytest.mark.parametrize("name", list(MODELS))
def test_published_geometry_equals_mujoco(name):
    """h and P at 300 random postures over the joint ranges to 1e-9 relative."""
    model, mj = get_model(str(DATA / f"{name}.toml")), _reference(name)
    dofs = _dofs(model, mj)
    assert model.q_range is not None
    q = ca.SX.sym("q", model.n)
    geometry = ca.Function(
        "g", [q], [model.coupling.lengths(CASADI, q), model.coupling_matrix(CASADI, q)]
    )
    rng = np.random.default_rng(3)
    for posture in rng.uniform(model.q_range[:, 0], model.q_range[:, 1], (300, model.n)):
        full = np.array(mj.m.qpos0)
        full[dofs] = posture
        L, J = mj.at(full)
        h, P = (np.asarray(v) for v in geometry(posture))
        assert np.abs(h.ravel() - L).max() <= 1e-9 * np.abs(L).max()
        assert np.abs(P - J[:, dofs]).max() <= 1e-9 * np.abs(J).max()


@pytest.mark.parametrize("name", list(MODELS))
def test_global_forces_give_the_torque_by_mujocos_jacobian(name):
    """Random requests at random postures (the finger's stiffness 20 % above what the forces
    give, the arm's reachable: its kernel of dimension 4 takes the search minutes where the
    optimum is not 0, see the tool above): certified, in bounds, torque exact (1e-9 N m) by
    MuJoCo's Jacobian."""
    model, mj = get_model(str(DATA / f"{name}.toml")), _reference(name)
    dofs = _dofs(model, mj)
    assert model.q_range is not None
    solver = make_solver("global", model)
    rng = np.random.default_rng(11)
    scale = 1.2 if name == "finger" else 1.0
    for i in range(6):
        q = rng.uniform(model.q_range[:, 0], model.q_range[:, 1])
        _, tau, K = model.evaluate(rng.uniform(model.f_min + 1, model.f_max - 1), q)
        result = solver.run(Request(tau_des=tau, K_des=scale * K, q=q, id=f"{name}-{i}"))
        assert result.success and result.info["certified"], (result.status, result.error)
        full = np.array(mj.m.qpos0)
        full[dofs] = q
        J = mj.at(full)[1][:, dofs]
        assert np.abs(J.T @ result.f - tau).max() <= 1e-9
        assert (result.f >= model.f_min).all() and (result.f <= model.f_max).all()
