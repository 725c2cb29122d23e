"""The tree search where its boxes shrink to points: with the envelope bound alone (the
convexity bound switched off) and a zero gap tolerance, the box at the minimiser is bisected
down to a numerical point, bounded there by J at its centre less its first and second order
over the box; the bound stays below the minimum and within rounding of it."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import forcedist.solvers.branch_bound as bb
from forcedist.models import get_model
from forcedist.sampling import random_requests
from forcedist.solve import make_solver
from forcedist.solvers.branch_bound import GlobalOptions

FINGER = str(Path(__file__).resolve().parents[2] / "examples" / "finger-3t" / "hand.toml")


def test_a_box_bisected_to_a_point_is_bounded_there(monkeypatch):
    model = get_model(FINGER)
    req = random_requests(model, 4, seed=0)[3].validated(model.n)
    prob = make_solver("global", model).impl.problem(req)
    monkeypatch.setattr(bb, "hessian_floor", lambda *a: -np.inf)
    opts = GlobalOptions(rel_gap=0.0, abs_gap=1e-300, max_nodes=400)
    inc, info = bb.search(prob, opts, [])
    assert info["stopped"] is False and info["nodes"] < 400
    assert info["point_boxes"] == 1
    assert info["lower_bound"] <= inc.value
    assert inc.value - info["lower_bound"] <= 1e-12 * inc.value
    assert info["gap"] == inc.value - info["lower_bound"]
