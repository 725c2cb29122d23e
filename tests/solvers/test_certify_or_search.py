"""Certify or search (issue 22): the real-time solver's certificate of its first answer (the
bound of :mod:`forcedist.kernel.certificate`, generated with the solver's functions) ends the
search where it proves the answer optimal; elsewhere the further starts run and the answer is
``local`` with the best bound reached. Checked against the certified ``global`` on the
two-minimum 3-tendon finger and awiwi-index.
Measured: 10 s in the full suite (CI, 2026-12-18: 2 cores, two xdist workers, builds cached
by the files before it in its worker)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from forcedist.kernel import KernelForm
from forcedist.kernel.certificate import certify, gap_tolerance
from forcedist.models import get_model
from forcedist.problem import Optimality, Status
from forcedist.sampling import random_requests
from forcedist.solve import make_solver

FINGER = str(Path(__file__).resolve().parents[2] / "examples" / "finger-3t" / "hand.toml")


@pytest.mark.parametrize(
    ("name", "count", "q_range", "boxes", "labels_seen"),
    [
        (FINGER, 24, 0.4, 16, {Optimality.CERTIFIED, Optimality.LOCAL}),
        ("awiwi-index", 8, 0, 0, {Optimality.CERTIFIED, Optimality.LOCAL}),
        # the box search certifies the answers the Lagrangian bound leaves local
        ("awiwi-index", 8, 0, 16, {Optimality.CERTIFIED}),
    ],
)
@pytest.mark.parametrize("method", ["realtime", "active-set"])
def test_certified_answers_are_optimal_and_end_the_search(
    name, count, q_range, boxes, labels_seen, method
):
    """A certified answer is the single start's (no further start ran), within its gap of the
    certified optimum J*, with lower_bound <= J*; a local one carries a bound <= J* too, and
    its further starts ran (more iterations than the single start). The labels seen are
    those expected: both on the finger (two minima) and on awiwi-index with the Lagrangian
    bound alone; with the box search every awiwi-index answer is certified."""
    model = get_model(name)
    multi, single = (
        make_solver(method, model, options={"boxes": boxes}),
        make_solver(method, model, options={"multistart": False, "boxes": boxes}),
    )
    best = make_solver("global", model)
    labels = set()
    for request in random_requests(model, count, seed=5, q_range=q_range):
        a, b = multi.run(request), single.run(request)
        assert a.status == Status.SOLVED and a.metrics is not None
        assert a.lower_bound is not None and a.gap is not None
        J_star = best.run(request).metrics.objective  # type: ignore[union-attr]
        assert a.lower_bound <= J_star + 1e-9 * (1 + J_star)
        assert a.gap == pytest.approx(a.metrics.objective - a.lower_bound, rel=1e-9, abs=1e-12)
        labels.add(a.optimality)
        if a.optimality == Optimality.CERTIFIED:
            assert a.metrics.objective - J_star <= gap_tolerance(a.metrics.objective) + 1e-12
            assert a.iterations == b.iterations
            np.testing.assert_array_equal(a.f, b.f)
        else:
            assert a.optimality == Optimality.LOCAL and a.iterations > b.iterations
    assert labels == labels_seen


@pytest.mark.parametrize("name", ["awiwi-thumb", FINGER])
def test_the_generated_bound_is_the_kernel_bound(name):
    """The bound the exported finish computes (CasADi, in the driver and in C) equals the
    kernel's NumPy bound at the same forces (LawBounds.band's minima, the same least-squares
    multipliers), request by request: one formula, two evaluations (the finger has a law of
    126 pieces)."""
    model = get_model(name)
    rt = make_solver("realtime", model, options={"multistart": False})
    fns = rt.impl.functions
    form = KernelForm(model, rt.formulation_options)
    m = model.m
    for request in random_requests(model, 10, seed=7, q_range=0.4):
        q = request.q
        data = fns.setup(request.tau_des, np.ravel(request.K_des, order="F"), q, np.zeros(m), 0)[0]
        state = np.asarray(fns.start(data, np.zeros(m), 0, 0)).ravel()
        for _ in range(60):
            nxt, flag = fns.step(state, data)[:2]
            if flag == 1:
                break
            state = np.asarray(nxt).ravel()
        f, _, _, objective, bound = (np.asarray(x).ravel() for x in fns.finish(state, data))
        prob = form.problem(request.validated(model.n))
        ours = certify(prob, f, float(objective[0]))
        assert float(bound[0]) == pytest.approx(ours.lower_bound, rel=1e-9, abs=1e-9)


def test_batch_certificates_equal_one_at_a_time():
    """The batch's certificates are those of the loop, with the box search (which certifies
    the requests the Lagrangian bound alone leaves local) and without it."""
    model = get_model("awiwi-index")
    requests = random_requests(model, 10, seed=9)
    tau = np.stack([r.tau_des for r in requests])
    K = np.stack([r.K_des for r in requests])
    q = np.tile(model.q_nominal, (len(requests), 1))
    shares = {}
    for boxes in (0, 16):
        fns = make_solver("realtime", model, options={"boxes": boxes}).impl.functions
        F, codes, ks, low, gap, certified = fns.run_batch(tau, K, q)
        for i, req in enumerate(requests):
            a = fns.run(req.tau_des, req.K_des, model.q_nominal, None)
            np.testing.assert_allclose(F[i], a.f, atol=1e-9)
            assert (codes[i], ks[i], certified[i]) == (a.code, a.iterations, a.certified)
            assert low[i] == pytest.approx(a.lower_bound, rel=1e-12)
            assert gap[i] == pytest.approx(a.gap, rel=1e-9, abs=1e-12)
        shares[boxes] = certified.tolist()
    assert set(shares[0]) == {True, False}
    assert all(shares[16])
