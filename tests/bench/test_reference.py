"""The certified reference (solver ``global``) computed on a Dask ``LocalCluster`` with two
workers, cached, and checked against a dense scan of the one kernel coordinate of the example
finger; the multimodal suite.
Measured: 18 s in the full suite (CI, 2026-12-18: 2 cores, two xdist workers, builds cached
by the files before it in its worker)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from forcedist.bench.config import load_config
from forcedist.bench.reference import best_known, cache_path, global_optimum, model_key
from forcedist.bench.suites import make_suite
from forcedist.formulations.base import StiffnessOptions
from forcedist.kernel import KernelForm, local_minima, root_box
from forcedist.models import get_model

FINGER = str(Path(__file__).resolve().parents[2] / "examples" / "finger-3t" / "hand.toml")


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def test_reference_on_a_local_cluster_with_two_workers(tmp_path, cfg):
    from dask.distributed import LocalCluster

    model = get_model(FINGER)
    params = {**cfg.suites["random"], "n": 10}
    suite = make_suite("random", model, params, 0)
    feasible = [c for c in suite.cases if c.feasible]
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        best = best_known(
            model,
            "random",
            suite.cases,
            directory=tmp_path,
            write=True,
            scheduler=cluster.scheduler_address,
        )
    assert sorted(best) == [c.index for c in feasible]
    # the same answers as in this process
    for c in feasible[:3]:
        assert best[c.index] == global_optimum(model_key(model), c.request)
    # the cache records the certificate, and is read back without a cluster
    entries = json.loads(cache_path(tmp_path, model, "random").read_text())["entries"]
    for c in feasible:
        e = entries[c.request.id]
        assert e["certified"] and e["lower_bound"] <= e["objective"] + 1e-12
        assert e["gap"] <= max(1e-6 * e["objective"], 1e-9)
    assert best_known(model, "random", suite.cases, directory=tmp_path) == best
    # kernel dimension 1: the certified optima are the minima of a dense scan
    form = KernelForm(model, StiffnessOptions())
    for c in feasible:
        prob = form.problem(c.request.validated(model.n))
        lo, hi, _ = root_box(prob)
        J = [prob.objective(np.array([a])) for a in np.linspace(lo[0], hi[0], 20001)]
        assert best[c.index].objective <= min(J) + 1e-9
        assert min(J) - best[c.index].objective <= 1e-6 * best[c.index].objective
    assert any(o.multimodal for o in best.values())


def test_multimodal_suite_keeps_only_multimodal_requests(cfg):
    model = get_model(FINGER)
    params = {**cfg.suites["multimodal"], "n": 4, "pool": 40}
    suite = make_suite("multimodal", model, params, 0)
    assert len(suite.cases) == 4 and [c.index for c in suite.cases] == [0, 1, 2, 3]
    form = KernelForm(model, StiffnessOptions())
    for c in suite.cases:
        assert len(local_minima(form.problem(c.request.validated(model.n)))) >= 2
    # seeded: the same suite again
    again = make_suite("multimodal", model, params, 0)
    assert [c.fingerprint for c in again.cases] == [c.fingerprint for c in suite.cases]


def test_scheduler_errors_are_clear(capsys):
    from forcedist.cli import main

    assert main(["bench", "--scheduler", "tcp://127.0.0.1:9"]) == 2
    assert "--scheduler ADDRESS goes with --make-reference" in capsys.readouterr().err
    args = ["bench", "--make-reference", "--suite", "stress", "--n", "9"]
    assert main([*args, "--model", FINGER, "--scheduler", "tcp://127.0.0.1:9"]) == 2
    assert "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in capsys.readouterr().err
