"""The box certificate of the real-time solvers (issue 22, :mod:`.exported.box_certificate`): the
symbolic box minimum against a dense grid, the search's bound against the certified optimum
from arbitrary linearisation points, the verdict that stops it, its fixed worst case, and what
it certifies on awiwi-index where the Lagrangian bound alone does not."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from forcedist.exported import box_certificate
from forcedist.exported.box_certificate import BELOW
from forcedist.exported.law_minima import box_minimum
from forcedist.kernel.certificate import ABS_GAP, REL_GAP
from forcedist.models import get_model
from forcedist.sampling import random_requests
from forcedist.solve import make_solver
from forcedist.spring_bounds import law_bounds

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SHEATH = str(EXAMPLES / "sheath-hand" / "hand.toml")
FINGER = str(EXAMPLES / "finger-3t" / "hand.toml")


def _data(fns, request, q):
    """The request's data vector (``setup``, cold) as a NumPy array, as the drivers pass it."""
    out = fns.setup(request.tau_des, np.ravel(request.K_des, order="F"), q, fns.model.f_min, 0)
    return np.asarray(out[0], float).ravel()


@pytest.mark.parametrize("name", ["awiwi-index", SHEATH, FINGER])
def test_box_minimum_is_the_minimum_over_the_box(name):
    """For random sub-intervals of the force range and random terms a k(x) + b x (either sign),
    the generated minimum is at most the smallest value on a grid of 20001 points, and within
    the grid's resolution of it (a quadratic spring, and table laws of 10 and 126 pieces)."""
    model = get_model(name)
    rng = np.random.default_rng(4)
    lo_s, hi_s, a_s, b_s = (ca.SX.sym(n) for n in ("lo", "hi", "a", "b"))
    for i in sorted({0, model.m - 1}):
        law, span = law_bounds(model.springs[i]), (model.f_min[i], model.f_max[i])
        fn = ca.Function(
            "m", [lo_s, hi_s, a_s, b_s], [box_minimum(law, span, lo_s, hi_s, a_s, b_s)]
        )
        for _ in range(25):
            lo, hi = np.sort(rng.uniform(*span, 2))
            x = np.linspace(lo, hi, 20001)
            k = np.array([law.at(v)[0] for v in x])
            k_scale, f_scale = np.ptp(k) + 1e-9, hi - lo + 1e-9
            a = rng.normal() / k_scale
            b = rng.normal() / f_scale * (1.0 if rng.uniform() < 0.5 else 0.0)
            grid = float(np.min(a * k + b * x))
            low = float(fn(lo, hi, a, b))
            assert low <= grid + 1e-12 * (1 + abs(grid))
            assert low >= grid - 1e-6 * (1 + abs(grid))


@pytest.mark.parametrize("name", ["awiwi-index", "awiwi-thumb", SHEATH])
def test_the_search_bounds_the_optimum_from_any_forces(name):
    """The search's bound, from forces that are no answer (random in bounds) as from the
    solver's own answers, is at most the certified optimum J* of ``global``: weak duality
    holds for any linearisation point (module docstring)."""
    model = get_model(name)
    fns = make_solver("realtime", model).impl.functions
    best = make_solver("global", model)
    rng = np.random.default_rng(6)
    q_range = 0.0 if model.constant_coupling else 0.4
    for request in random_requests(model, 4, seed=8, q_range=q_range):
        q = model.q_nominal if request.q is None else request.q
        data = _data(fns, request, q)
        J_star = best.run(request).metrics.objective  # type: ignore[union-attr]
        answer = fns.run(request.tau_des, request.K_des, q, None).f
        for f in (answer, rng.uniform(model.f_min, model.f_max)):
            bound, count = fns.certificate.run(f, data)
            assert 0 <= count <= fns.certificate.boxes
            assert bound <= J_star + 1e-9 * (1 + J_star)


def test_a_point_below_the_target_stops_the_search():
    """From forces far from the optimum the first box finds a feasible point whose phi lies
    below the target (BELOW): the search stops after that box, and its bound stays below J*."""
    model = get_model("awiwi-index")
    fns = make_solver("realtime", model).impl.functions
    cert = fns.certificate
    request = random_requests(model, 1, seed=8)[0]
    q = model.q_nominal
    data = _data(fns, request, q)
    answer = fns.run(request.tau_des, request.K_des, q, None)
    far = np.where(answer.f > 0.5 * (model.f_min + model.f_max), model.f_min, model.f_max)
    terms = cert.evaluators["relax"](far, data)[0]
    verdict = cert.evaluators["box"](terms, data, model.f_min, model.f_max, far)[1]
    assert verdict == BELOW
    bound, count = cert.run(far, data)
    assert count == 1 and bound < answer.lower_bound


def test_the_worst_case_takes_every_box():
    """``full`` (the worst-case build's count) evaluates the whole budget, each box split."""
    model = get_model("awiwi-index")
    fns = make_solver("realtime", model, options={"boxes": 5}).impl.functions
    request = random_requests(model, 1, seed=8)[0]
    data = _data(fns, request, model.q_nominal)
    f = fns.run(request.tau_des, request.K_des, model.q_nominal, None).f
    assert fns.certificate.run(f, data, full=True)[1] == 5


def test_the_search_certifies_what_the_lagrangian_bound_leaves_local():
    """On 40 awiwi-index requests the single start's answer is certified on all of them with
    the search and on fewer than half with the Lagrangian bound alone (``boxes`` 0), by the
    same labels the bench reports."""
    model = get_model("awiwi-index")
    requests = random_requests(model, 40, seed=12)
    shares = {}
    for boxes in (0, 16):
        solver = make_solver("realtime", model, options={"multistart": False, "boxes": boxes})
        shares[boxes] = sum(solver.run(r).optimality == "certified" for r in requests)
    assert shares[16] == 40
    assert shares[0] < 20


def test_the_corner_bounds_close_the_first_boxes_on_the_index_finger():
    """On awiwi-index the first boxes (split at the answer's forces) all close by their corner
    bounds: the search certifies with no interior-point box, on requests where the Lagrangian
    bound alone does not (measured on its random and stress suites too)."""
    model = get_model("awiwi-index")
    fns = make_solver("realtime", model, options={"multistart": False}).impl.functions
    lagrangian = make_solver("realtime", model, options={"multistart": False, "boxes": 0})
    searched = 0
    for request in random_requests(model, 12, seed=12):
        q = model.q_nominal
        answer = fns.run(request.tau_des, request.K_des, q, None)
        data = _data(fns, request, q)
        bound, count = fns.certificate.run(answer.f, data)
        objective = answer.lower_bound + answer.gap
        assert answer.certified and count == 0
        assert bound <= objective and objective - bound <= 1e-6 * objective
        searched += lagrangian.run(request).optimality != "certified"
    assert searched > 0


def test_the_whole_range_box_ends_searches_that_cannot_certify(monkeypatch):
    """On awiwi-thumb's random requests, where the relaxation is often too weak, the whole
    range's box (after ``WHOLE_AFTER`` open first boxes) ends searches before the rest of
    their corner bounds: on every request the search certifies what it certifies without that
    box, with fewer corner bounds and no more interior-point boxes in all; the whole range's box
    runs exactly when the ``WHOLE_AFTER``-th first box stays open."""
    model = get_model("awiwi-thumb")
    fns = make_solver("realtime", model, options={"multistart": False}).impl.functions
    evaluators, corners, opened, wholes = fns.certificate.evaluators, [], [], []
    corner, box = evaluators["corner"], evaluators["box"]

    def counted_corner(*args):
        out = corner(*args)
        corners.append(1)
        opened.append(not out[1])
        return out

    def whole_box(*args):
        lo, hi = args[2], args[3]
        if np.array_equal(lo, model.f_min) and np.array_equal(hi, model.f_max):
            wholes.append(sum(opened))  # the open first boxes so far in this search
        return box(*args)

    monkeypatch.setitem(evaluators, "corner", counted_corner)
    monkeypatch.setitem(evaluators, "box", whole_box)
    runs, default = {}, box_certificate.WHOLE_AFTER
    for after in (default, 2**model.m):  # the second: never
        monkeypatch.setattr(box_certificate, "WHOLE_AFTER", after)
        corners.clear()
        outcome, wholes_seen = [], []
        for request in random_requests(model, 24, seed=3):
            q = model.q_nominal
            answer = fns.run(request.tau_des, request.K_des, q, None)
            data = _data(fns, request, q)
            objective = answer.lower_bound + answer.gap
            opened.clear()
            wholes.clear()
            bound, count = fns.certificate.run(answer.f, data)
            outcome.append((bound >= objective - max(REL_GAP * objective, ABS_GAP), count))
            wholes_seen += wholes
        runs[after] = outcome, len(corners)
        assert wholes_seen == ([after] * len(wholes_seen))
        assert bool(wholes_seen) == (after == default)
    (early, early_corners), (never, never_corners) = runs.values()
    assert [c for c, _ in early] == [c for c, _ in never]
    assert 0 < sum(not c for c, _ in early) < len(early)  # both kinds of request
    assert early_corners < never_corners
    assert sum(n for _, n in early) <= sum(m for _, m in never)
