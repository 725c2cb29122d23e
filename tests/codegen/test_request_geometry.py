"""The exported solvers read a position-dependent coupling from the per-call data (issue 21,
item 5): ``setup`` computes P(q) and the derivative term of (7.1) once per request, and the
functions of the iteration use those numbers, so their generated code holds no tendon geometry
(on the wrapped finger that geometry was most of each step).
Measured: 2 s in the full suite (CI, 2026-12-18: 2 cores, two xdist workers, builds cached
by the files before it in its worker)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from forcedist.exported import exported
from forcedist.models import get_model
from forcedist.sampling import random_requests

WRAPPED = Path(__file__).resolve().parents[2] / "examples" / "mjcf-wrapped-finger" / "finger.toml"


def same(a, b) -> bool:
    return np.array_equal(np.asarray(a).ravel(), np.asarray(b).ravel())


@pytest.mark.parametrize(
    ("model_name", "solver"),
    [(str(WRAPPED), "realtime"), (str(WRAPPED), "gradient"), ("awiwi-thumb", "active-set")],
)
def test_iteration_reads_the_geometry_from_the_data(model_name, solver):
    """Moving q in a request's data, the geometry computed at the request's q kept, changes
    nothing the start, step, finish and fallback compute: they do not evaluate h(q)."""
    model = get_model(model_name)
    fns = exported(model, solver)
    fb = fns.fallback
    n, no_prev = model.n, np.zeros(model.m)
    req = random_requests(model, 1, seed=3, q_range=0.4)[0]
    assert req.q is not None  # a posture away from q_nominal
    data = np.asarray(
        fns.setup(req.tau_des, np.ravel(req.K_des, order="F"), req.q, no_prev, 0)[0]
    ).ravel()
    moved = data.copy()
    moved[n + n * n : 2 * n + n * n] += 0.3  # [tau, vec K_des, q, ...]: q
    state, aug = fns.start(data, no_prev, 0, 0), fb.start(data)
    assert same(fns.start(moved, no_prev, 0, 0), state) and same(fb.start(moved), aug)
    for _ in range(3):  # a few iterates, away from the start
        state_next, aug_next = fns.step(state, data)[0], fb.step(aug, data)
        assert same(fns.step(state, moved)[0], state_next) and same(fb.step(aug, moved), aug_next)
        state, aug = state_next, aug_next
    for a, b in zip(fns.finish(state, data), fns.finish(state, moved), strict=True):
        assert same(a, b)
    for a, b in zip(fb.post(aug, data), fb.post(aug, moved), strict=True):
        assert same(a, b)
