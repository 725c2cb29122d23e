"""Certified optima of (7.6): the global solver (:mod:`forcedist.solvers.branch_bound`),
cached in ``benchmarks/reference/``.

For each feasible request, ``global`` on (7.6) (exact torque, hard bounds, unit weight W)
returns the global optimum J* with a proven lower bound and the gap J* - lower bound
(certified when the gap is at most max(1e-6 J*, 1e-9)), and the objective values of the
distinct local minima its local searches met (each checked by second-order conditions): a
request with more than one is multimodal. It runs the tree (``linearized`` off), whose local
searches meet the minima a proof at the root would not look for. "At optimum" in the reports
means within ``subopt_tol`` of this certified J*.

The cache file ``<model>-<suite>.json`` maps request ids to ``{hash, objective, f,
lower_bound, gap, certified, minima}``; an entry is used only when its hash matches the request
(so a changed suite is never compared with stale optima). ``forcedist bench --make-reference``
rewrites the cache; other runs compute missing entries in memory. Both compute on Dask
(:func:`compute_optima`): a ``LocalCluster`` by default, or the ``dask.distributed`` scheduler
at ``--scheduler ADDRESS``; the reference is not a latency measurement, so where it runs does
not matter.
"""

from __future__ import annotations

import json
import math
import urllib.parse
from dataclasses import dataclass
from pathlib import Path

from forcedist.bench.suites import Case
from forcedist.errors import UsageError
from forcedist.model import HandModel
from forcedist.models import get_model
from forcedist.problem import Request
from forcedist.solve import BoundSolver, make_solver
from forcedist.validate import slug

#: at most this many missing entries are computed in this process (no cluster started)
LOCAL_LIMIT = 8
#: seconds to reach a scheduler, and to wait for its first worker
CONNECT_TIMEOUT_S, WORKER_WAIT_S = 10, 60


def check_scheduler(address: str) -> str:
    """``address`` if it is a scheduler address forcedist can use, ``tcp://HOST:PORT``; else a
    :class:`UsageError` that never repeats it (it can hold a user and password). tls:// needs
    certificates, which forcedist does not pass."""
    refused = UsageError(
        "--scheduler: expected tcp://HOST:PORT (a dask.distributed scheduler; no user, "
        "password, path or other protocol)"
    )
    try:
        parts = urllib.parse.urlsplit(address)
        port = parts.port
    except ValueError:
        raise refused from None
    if (
        parts.scheme != "tcp"
        or "@" in parts.netloc
        or not parts.hostname
        or not port
        or parts.path
        or parts.query
        or parts.fragment
    ):
        raise refused
    return address


@dataclass(frozen=True)
class Optimum:
    objective: float
    f: tuple[float, ...]
    lower_bound: float
    gap: float
    certified: bool
    #: objective values of the distinct local minima found (the global one first)
    minima: tuple[float, ...]

    @property
    def multimodal(self) -> bool:
        return len(self.minima) > 1


_FAILED = Optimum(math.nan, (), math.nan, math.nan, False, ())


def cache_path(directory: Path, model: HandModel, suite: str) -> Path:
    return directory / f"{slug(model.name)}-{suite}.json"


def load_cache(path: Path) -> dict[str, dict]:
    """The cached entries by request id ({} when there is no cache file)."""
    if not path.is_file():
        return {}
    return json.loads(path.read_text())["entries"]


def model_key(model: HandModel) -> str:
    """What a worker passes to :func:`forcedist.models.get_model` to build the same model."""
    return model.name if model.source == "built-in" else model.source


_SOLVERS: dict[str, BoundSolver] = {}


def global_optimum(key: str, request: Request) -> Optimum:
    """The certified optimum of one request (the solver is built once per worker process)."""
    if key not in _SOLVERS:
        # the tree, not the linearised bound at the root: the minima its local searches meet
        # make the multimodality table, and the bench's `global` row (the default) is then
        # checked against a second proof
        _SOLVERS[key] = make_solver("global", get_model(key), "7.6", {"linearized": False})
    result = _SOLVERS[key].run(request)
    if not result.success or result.metrics is None:
        return _FAILED
    info = result.info
    return Optimum(
        objective=result.metrics.objective,
        f=tuple(float(x) for x in result.f),
        lower_bound=float(info["lower_bound"]),
        gap=float(info["gap"]),
        certified=bool(info["certified"]),
        minima=tuple(float(v) for v in info["minima"]),
    )


def compute_optima(
    model: HandModel, requests: list[Request], scheduler: str | None = None, progress=None
) -> list[Optimum]:
    """:func:`global_optimum` of every request: in this process for a few requests without a
    scheduler, else on Dask (the scheduler at ``scheduler``, or a ``LocalCluster`` of one
    single-threaded worker process per core)."""
    key = model_key(model)
    if scheduler is None and len(requests) <= LOCAL_LIMIT:
        out = []
        for req in requests:
            out.append(global_optimum(key, req))
            if progress is not None:
                progress.update(1)
        return out
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(threads_per_worker=1, processes=True, dashboard_address=":0")
        scheduler = cluster.scheduler_address
    else:
        check_scheduler(scheduler)
    try:
        try:
            client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
        except (OSError, TimeoutError) as e:
            raise UsageError(f"cannot reach the Dask scheduler at {scheduler}: {e}") from e
        with client:
            try:
                client.wait_for_workers(1, timeout=WORKER_WAIT_S)
            except TimeoutError:
                raise UsageError(
                    f"the Dask scheduler at {scheduler} has no worker after {WORKER_WAIT_S} s"
                ) from None
            futures = client.map(global_optimum, [key] * len(requests), requests, pure=False)
            index = {f.key: i for i, f in enumerate(futures)}
            out: list[Optimum] = [_FAILED] * len(requests)
            for future in as_completed(futures):
                out[index[future.key]] = future.result()
                if progress is not None:
                    progress.update(1)
            return out
    finally:
        if cluster is not None:
            cluster.close()


def _entry(opt: Optimum, case: Case) -> dict:
    def num(x: float) -> float | None:
        return None if math.isnan(x) else x

    return {
        "hash": case.fingerprint,
        "objective": num(opt.objective),
        "f": list(opt.f),
        "lower_bound": num(opt.lower_bound),
        "gap": num(opt.gap),
        "certified": opt.certified,
        "minima": list(opt.minima),
    }


def _from_entry(entry: dict) -> Optimum | None:
    if "lower_bound" not in entry:  # a cache of the earlier multi-start reference
        return None

    def num(x: float | None) -> float:
        return math.nan if x is None else float(x)

    return Optimum(
        objective=num(entry["objective"]),
        f=tuple(entry["f"]),
        lower_bound=num(entry["lower_bound"]),
        gap=num(entry["gap"]),
        certified=bool(entry["certified"]),
        minima=tuple(entry["minima"]),
    )


def best_known(
    model: HandModel,
    suite: str,
    cases: list[Case],
    *,
    directory: Path,
    write: bool = False,
    scheduler: str | None = None,
    progress=None,
) -> dict[int, Optimum]:
    """J* for every feasible case (by index), from the cache where its hash matches, else
    computed (:func:`compute_optima`); ``write`` recomputes these cases and stores them in the
    cache (``--make-reference``; entries of other cases are kept)."""
    path = cache_path(directory, model, suite)
    cached = load_cache(path)
    out: dict[int, Optimum] = {}
    todo: list[Case] = []
    for case in (c for c in cases if c.feasible):
        entry = cached.get(case.request.id)
        opt = None
        if not write and entry is not None and entry["hash"] == case.fingerprint:
            opt = _from_entry(entry)
        if opt is None:
            todo.append(case)
        else:
            out[case.index] = opt
            if progress is not None:
                progress.update(1)
    computed = compute_optima(model, [c.request for c in todo], scheduler, progress)
    out.update({c.index: o for c, o in zip(todo, computed, strict=True)})
    if write:
        entries = dict(cached)  # entries of other cases are kept
        entries.update({c.request.id: _entry(out[c.index], c) for c in cases if c.feasible})
        directory.mkdir(parents=True, exist_ok=True)
        document = {
            "model": model.name,
            "suite": suite,
            "method": "certified global optimum of (7.6), unit weight: forcedist.solvers."
            "branch_bound (lower bound, gap, local minima found)",
            "made_by": f"forcedist bench --make-reference --suite {suite} --model {model.name}",
            "entries": entries,
        }
        path.write_text(json.dumps(document, indent=1, sort_keys=True) + "\n")
    return dict(sorted(out.items()))


__all__ = [
    "LOCAL_LIMIT",
    "Optimum",
    "best_known",
    "cache_path",
    "compute_optima",
    "global_optimum",
    "load_cache",
    "model_key",
]
