"""Best-known optima of (7.6): multi-start IPOPT, cached in ``benchmarks/reference/``.

For each feasible request, IPOPT on (7.6) (exact torque, hard bounds, unit weight W) runs from
the mid-range torque-exact start and from ``starts - 1`` uniform in-bounds starts; the best
objective among the judged-successful runs is the best-known optimum J*. ``agree`` counts the
starts that reached J* (to 1e-9 relative or 1e-9 absolute), the evidence that J* is the
global optimum (the problem looked unimodal in trials, see the measurements note).

The cache file ``<model>-<suite>.json`` maps request ids to ``{hash, objective, f, starts,
agree}``; an entry is used only when its hash matches the request (so a changed suite is never
compared with stale optima). ``forcedist bench --make-reference`` rewrites the cache; other runs
compute missing entries in memory.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from forcedist.bench.suites import Case
from forcedist.model import HandModel
from forcedist.solve import make_solver
from forcedist.validate import slug

#: starts within this relative distance of the best objective "agree" with it, or within this
#: absolute one ((Nm/rad)^2) where J* is about zero (an achievable K_des)
AGREE_RTOL = 1e-9
AGREE_ATOL = 1e-9


@dataclass(frozen=True)
class Optimum:
    objective: float
    f: tuple[float, ...]
    starts: int
    agree: int


def cache_path(directory: Path, model: HandModel, suite: str) -> Path:
    return directory / f"{slug(model.name)}-{suite}.json"


def load_cache(path: Path) -> dict[str, dict]:
    """The cached entries by request id ({} when there is no cache file)."""
    if not path.is_file():
        return {}
    return json.loads(path.read_text())["entries"]


def multistart(model: HandModel, case: Case, starts: int, max_iter: int, seed: int) -> Optimum:
    """The best judged-successful IPOPT (7.6) optimum over ``starts`` starts."""
    solver = make_solver("ipopt", model, "7.6", {"max_iter": max_iter, "start": "warm"})
    rng = np.random.default_rng([seed, case.index])
    objectives, forces = [], []
    for k in range(starts):
        start = None if k == 0 else rng.uniform(model.f_min, model.f_max)
        result = solver.run(case.request, start)
        if result.success and result.metrics is not None:
            objectives.append(result.metrics.objective)
            forces.append(result.f)
    if not objectives:
        return Optimum(float("nan"), (), starts, 0)
    best = int(np.argmin(objectives))
    J = objectives[best]
    agree = sum(abs(o - J) <= max(AGREE_RTOL * abs(J), AGREE_ATOL) for o in objectives)
    return Optimum(J, tuple(float(x) for x in forces[best]), starts, agree)


def best_known(
    model: HandModel,
    suite: str,
    cases: list[Case],
    *,
    starts: int,
    max_iter: int,
    seed: int,
    directory: Path,
    write: bool = False,
    progress=None,
) -> dict[int, Optimum]:
    """J* for every feasible case (by index), from the cache where its hash matches, else
    computed; ``write`` recomputes these cases and stores them in the cache
    (``--make-reference``; entries of other cases are kept)."""
    path = cache_path(directory, model, suite)
    cached = load_cache(path)
    out: dict[int, Optimum] = {}
    entries: dict[str, dict] = dict(cached)  # --make-reference recomputes these cases only
    for case in cases:
        if not case.feasible:
            continue
        entry = cached.get(case.request.id)
        if not write and entry is not None and entry["hash"] == case.fingerprint:
            opt = Optimum(
                objective=float("nan") if entry["objective"] is None else entry["objective"],
                f=tuple(entry["f"]),
                starts=entry["starts"],
                agree=entry["agree"],
            )
        else:
            opt = multistart(model, case, starts, max_iter, seed)
        if progress is not None:
            progress.update(1)
        out[case.index] = opt
        entries[case.request.id] = {
            "hash": case.fingerprint,
            "objective": None if np.isnan(opt.objective) else opt.objective,
            "f": list(opt.f),
            "starts": opt.starts,
            "agree": opt.agree,
        }
    if write:
        directory.mkdir(parents=True, exist_ok=True)
        document = {
            "model": model.name,
            "suite": suite,
            "method": "multi-start IPOPT on (7.6), unit weight; best judged-successful run",
            "made_by": f"forcedist bench --make-reference --suite {suite} --model {model.name}",
            "entries": entries,
        }
        path.write_text(json.dumps(document, indent=1, sort_keys=True) + "\n")
    return out


__all__ = [
    "AGREE_ATOL",
    "AGREE_RTOL",
    "Optimum",
    "best_known",
    "cache_path",
    "load_cache",
    "multistart",
]
