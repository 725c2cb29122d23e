"""The (7.6) solvers on tendon models as MyoSuite publishes them (tests/data/published/myosuite,
issue 21): random postures over the joint ranges, random forces in bounds giving the torque, the
stiffness they give times ``--scale`` as K_des (1.2: unreachable, so the optimum is not 0).
Per model: the share the certified global solver certifies, the share of `realtime` answers at
the certified optimum (within its gap) and its answers' optimality labels, the requests the
global solver did not certify (its node count and remaining gap), and the largest torque error
of the global answers by MuJoCo's own tendon Jacobian (MuJoCo compiling the same file, meshes
replaced by placeholders).

    .venv/bin/python benchmarks/tools/published_models.py [--model finger|elbow]
        [--requests 100] [--scale 1.2] [--seed 7]

One JSON object per model on stdout.
"""

from __future__ import annotations

import argparse
import json
import time
from collections import Counter
from pathlib import Path
from typing import Any

import mujoco as mujoco_module
import numpy as np

from forcedist.models import get_model
from forcedist.models.mjcf_source import clean_mjcf
from forcedist.problem import Request
from forcedist.solve import make_solver

# the bindings ship no stubs for their functions: typed as what it is, a module
mujoco: Any = mujoco_module

DATA = Path(__file__).resolve().parents[2] / "tests" / "data" / "published" / "myosuite"
MODELS = {
    "finger": "legacy/finger/myofinger_v0.xml",
    "elbow": "legacy/elbow/myoelbow_2dof6muscles.xml",
}


def measure(name: str, requests: int, scale: float, seed: int) -> dict:
    model = get_model(str(DATA / f"{name}.toml"))
    assert model.q_range is not None
    mj = mujoco.MjModel.from_xml_string(clean_mjcf(DATA / MODELS[name], folder=DATA).xml)
    data = mujoco.MjData(mj)
    names = [mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(mj.njnt)]
    dofs = [names.index(j) for j in model.joints]
    glob, realtime = make_solver("global", model), make_solver("realtime", model)
    rng = np.random.default_rng(seed)
    certified = at_optimum = 0
    torque_error = 0.0
    labels: Counter[str] = Counter()
    wrongly_certified = 0
    uncertified: list[dict[str, Any]] = []
    start = time.perf_counter()
    for i in range(requests):
        q = rng.uniform(model.q_range[:, 0], model.q_range[:, 1])
        _, tau, K = model.evaluate(rng.uniform(model.f_min + 1, model.f_max - 1), q)
        request = Request(tau_des=tau, K_des=scale * K, q=q, id=f"{name}-{i}")
        t0 = time.perf_counter()
        ref = glob.run(request)
        seconds = time.perf_counter() - t0
        data.qpos[:] = mj.qpos0
        data.qpos[dofs] = q
        mujoco.mj_fwdPosition(mj, data)
        J = np.zeros((mj.ntendon, mj.nv))
        mujoco.mju_sparse2dense(J, data.ten_J, mj.ten_J_rownnz, mj.ten_J_rowadr, mj.ten_J_colind)
        torque_error = max(torque_error, float(np.abs(J[:, dofs].T @ ref.f - tau).max()))
        answer = realtime.run(request)
        labels[str(answer.optimality)] += 1
        if not (ref.success and ref.info.get("certified")):
            # why the certified solver stopped short: its tree and the gap it had left
            uncertified.append(
                {
                    "id": request.id,
                    "status": str(ref.status),
                    "seconds": round(seconds, 1),
                    **{k: ref.info.get(k) for k in ("nodes", "gap", "rel_gap")},
                    "realtime": str(answer.optimality),
                }
            )
            continue
        certified += 1
        assert ref.metrics is not None  # a certified answer is judged
        J_ref = ref.metrics.objective  # the global solver's certificate tolerance
        optimal = (
            answer.success
            and answer.metrics is not None
            and answer.metrics.objective <= J_ref + max(1e-6 * J_ref, 1e-9)
        )
        at_optimum += optimal
        wrongly_certified += not optimal and str(answer.optimality) == "certified"
    return {
        "model": name,
        "requests": requests,
        "scale": scale,
        "certified": certified,
        "realtime_at_optimum": at_optimum,
        # over every request; a realtime answer off the optimum must not be labelled certified
        "realtime_labels": dict(labels),
        "realtime_certified_off_optimum": wrongly_certified,
        "uncertified": uncertified,
        "max_torque_error_by_mujoco": torque_error,
        "seconds": round(time.perf_counter() - start, 1),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--model", choices=list(MODELS), action="append")
    parser.add_argument("--requests", type=int, default=100)
    parser.add_argument("--scale", type=float, default=1.2)
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args()
    for name in args.model or list(MODELS):
        print(json.dumps(measure(name, args.requests, args.scale, args.seed)), flush=True)


if __name__ == "__main__":
    main()
