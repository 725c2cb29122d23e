"""Per-row metrics and their aggregation, qpbenchmark style.

A row is one request x solver x formulation. Its metrics come from the one judge
(:func:`forcedist.judge`, through :meth:`BoundSolver.run`), never from the solver:

- ``success``: status solved, tau_error <= tau_tol (1e-6 Nm) and bound_violation <= bound_tol
  (1e-6 N). Success rates are taken over the requests whose torque is feasible; the infeasible
  ones count in their own column (flagged as infeasible_torque with in-bounds forces).
- ``suboptimality``: (J - J*) / max(J*, floor), J the (7.6) objective 0.5 ||K_q(f) - K_des||_F^2
  of the returned forces and J* the certified global optimum (:mod:`forcedist.bench.reference`).
  Negative values mean a lower stiffness error bought by leaving the constraints of (7.6)
  (torque error or bound violation), as (7.5) and the soft bounds of (7.7) may.

Aggregates: the shifted geometric mean of solve times, exp(mean(log(t + shift))) - shift, with
a failed solve counted as ``failure_time_us`` (or its own time when larger), normalised so that
the best configuration of the model scores 1.0.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from forcedist.bench.config import BenchConfig, Profile
from forcedist.bench.suites import Case
from forcedist.problem import Result

#: the long-format table, one row per request x solver x formulation (CSV column order)
COLUMNS: tuple[str, ...] = (
    "suite",
    "model",
    "index",
    "request",
    "kind",
    "expected",
    "achievable",
    "solver",
    "formulation",
    "status",
    "success",
    "tau_error",
    "bound_violation",
    "stiffness_error",
    "stiffness_error_max",
    "stiffness_error_rel",
    "objective",
    "best_objective",
    "suboptimality",
    "iterations",
    "solve_time_us",
    "build_time_us",
    "request_hash",
    "f",
)


def is_success(status: str, tau_error: float, bound_violation: float, cfg: BenchConfig) -> bool:
    """Solved, and the judge confirms exact torque and forces in bounds."""
    return status == "solved" and tau_error <= cfg.tau_tol and bound_violation <= cfg.bound_tol


def suboptimality(objective: float, best: float, floor: float) -> float:
    """(J - J*) / max(J*, floor); NaN where J* is unknown."""
    if not (math.isfinite(best) and math.isfinite(objective)):
        return float("nan")
    return (objective - best) / max(best, floor)


def shifted_geomean(values: Iterable[float], shift: float) -> float:
    """exp(mean(log(v + shift))) - shift: a mean of ratios that small values do not dominate."""
    v = np.asarray(list(values), float)
    if v.size == 0:
        return float("nan")
    return float(np.exp(np.mean(np.log(v + shift))) - shift)


def penalised_times(rows: Sequence[dict[str, Any]], failure_time_us: float) -> list[float]:
    """Solve times with each failure counted as ``failure_time_us`` (or its own, if larger)."""
    return [
        r["solve_time_us"] if r["success"] else max(r["solve_time_us"], failure_time_us)
        for r in rows
    ]


def normalise(values: dict[str, float]) -> dict[str, float]:
    """Each value divided by the smallest finite one (so the best scores 1.0)."""
    finite = [v for v in values.values() if math.isfinite(v)]
    best = min(finite) if finite else float("nan")
    return {k: v / best if best > 0 else float("nan") for k, v in values.items()}


def max_step(forces: Sequence[Sequence[float]]) -> float:
    """max_k max_i |f_k,i - f_(k-1),i|: the largest force jump between consecutive ticks."""
    F = np.asarray(forces, float)
    return float(np.max(np.abs(np.diff(F, axis=0)))) if len(F) > 1 else 0.0


def _q(values: Sequence[float], p: float) -> float:
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    return float(np.percentile(v, p)) if v.size else float("nan")


def aggregate(
    rows: Sequence[dict[str, Any]], cfg: BenchConfig, chained: bool = False
) -> list[dict[str, Any]]:
    """One summary per (model, solver, formulation), in a stable order; ``sgm_norm`` is
    normalised within each model."""
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["model"], r["solver"], r["formulation"]), []).append(r)
    out = [
        summarise(key, sorted(group, key=lambda r: r["index"]), cfg, chained)
        for key, group in sorted(groups.items())
    ]
    for model in {s["model"] for s in out}:
        mine = [s for s in out if s["model"] == model]
        norm = normalise({f"{s['solver']}:{s['formulation']}": s["sgm_us"] for s in mine})
        for s in mine:
            s["sgm_norm"] = norm[f"{s['solver']}:{s['formulation']}"]
    return out


def summarise(
    key: tuple[str, str, str], group: list[dict[str, Any]], cfg: BenchConfig, chained: bool
) -> dict[str, Any]:
    """The summary of one configuration's rows (sorted by case index): counts, success,
    latency, accuracy, per request kind, on the achievable requests and, along a trajectory
    (``chained``), every tick and the force continuity."""
    model, solver, form = key
    feas = [r for r in group if r["expected"] == "solved"]
    infeas = [r for r in group if r["expected"] != "solved"]
    times = [r["solve_time_us"] for r in group]
    s: dict[str, Any] = {
        "model": model,
        "solver": solver,
        "formulation": form,
        "n": len(group),
        "n_feasible": len(feas),
        "success_rate": _rate(r["success"] for r in feas),
        "infeasible_flagged": _rate(
            r["status"] == "infeasible_torque" and r["bound_violation"] <= cfg.bound_tol
            for r in infeas
        ),
        **_latency(group, feas, cfg),
        **_accuracy(group, feas, cfg),
        **{
            f"within_{name}": _rate(t <= budget for t in times)
            for name, budget in cfg.budgets_us.items()
        },
        "by_kind": _by_kind(feas),
        **_achievable(feas),
    }
    if chained:
        s.update(_trajectory(group, feas, cfg))
    return s


def _by_kind(feas: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Success rate and median suboptimality per request kind."""
    return {
        kind: {
            "success_rate": _rate(r["success"] for r in feas if r["kind"] == kind),
            "subopt_median": _q([r["suboptimality"] for r in feas if r["kind"] == kind], 50),
        }
        for kind in sorted({r["kind"] for r in feas})
    }


def _trajectory(
    group: list[dict[str, Any]], feas: list[dict[str, Any]], cfg: BenchConfig
) -> dict[str, Any]:
    """Along a trajectory: every tick within each budget, every tick solved, and the largest
    force step between ticks."""
    times = [r["solve_time_us"] for r in group]
    out: dict[str, Any] = {
        f"every_tick_{name}": all(t <= budget for t in times)
        for name, budget in cfg.budgets_us.items()
    }
    out["all_ticks_success"] = all(r["success"] for r in feas)
    out["max_force_step"] = max_step([r["f"] for r in group])
    return out


def _latency(
    group: list[dict[str, Any]], feas: list[dict[str, Any]], cfg: BenchConfig
) -> dict[str, float]:
    times = [r["solve_time_us"] for r in group]
    return {
        "median_us": _q(times, 50),
        "p99_us": _q(times, 99),
        "max_us": _q(times, 100),
        "build_ms": _q([r["build_time_us"] for r in group], 50) / 1e3,
        "sgm_us": shifted_geomean(penalised_times(feas, cfg.failure_time_us), cfg.shift_us),
    }


def _accuracy(
    group: list[dict[str, Any]], feas: list[dict[str, Any]], cfg: BenchConfig
) -> dict[str, float]:
    subopt = [r["suboptimality"] for r in feas]
    return {
        "tau_error_max": _q([r["tau_error"] for r in group], 100),
        "bound_violation_max": _q([r["bound_violation"] for r in group], 100),
        "stiffness_rel_median": _q([r["stiffness_error_rel"] for r in feas], 50),
        "stiffness_rel_p95": _q([r["stiffness_error_rel"] for r in feas], 95),
        "stiffness_fro_median": _q([r["stiffness_error"] for r in feas], 50),
        "stiffness_max_median": _q([r["stiffness_error_max"] for r in feas], 50),
        "subopt_median": _q(subopt, 50),
        "subopt_p95": _q(subopt, 95),
        "subopt_max": _q(subopt, 100),
        "at_optimum": _rate(r["success"] and r["suboptimality"] <= cfg.subopt_tol for r in feas),
        "iterations_median": _q([r["iterations"] for r in group], 50),
        "iterations_max": _q([r["iterations"] for r in group], 100),
    }


def _achievable(feas: list[dict[str, Any]]) -> dict[str, Any]:
    """Success and stiffness error on the requests the atlas labels achievable (nothing when
    the rows carry no labels)."""
    labelled = [r for r in feas if r["achievable"] is not None]
    if not labelled:
        return {}
    reach = [r for r in labelled if r["achievable"]]
    return {
        "n_achievable": len(reach),
        "success_rate_achievable": _rate(r["success"] for r in reach),
        "stiffness_rel_median_achievable": _q([r["stiffness_error_rel"] for r in reach], 50),
    }


def _rate(flags: Iterable[bool]) -> float:
    flags = list(flags)
    return float(np.mean(flags)) if flags else float("nan")


def recommend(
    rows: Sequence[dict[str, Any]], cfg: BenchConfig, model: str
) -> tuple[dict[str, Any] | None, list[dict[str, Any]]]:
    """The chosen solver of ``model``: among the configurations whose latency at the configured
    quantile meets the budget, the largest share of requests solved to the certified (7.6)
    optimum (success and suboptimality <= subopt_tol: a torque-only baseline "succeeds" but
    ignores K_des), then the best success rate, then the lowest median relative stiffness
    error, then the lowest median latency. Returns (chosen or None, the full ranking)."""
    budget = cfg.budget_us(cfg.recommend_budget)
    ranking = []
    for s in aggregate([r for r in rows if r["model"] == model], cfg):
        mine = [r for r in rows if (r["model"], r["solver"], r["formulation"]) == _key(s)]
        latency = _q([r["solve_time_us"] for r in mine], 100 * cfg.recommend_quantile)
        ranking.append(
            {
                "solver": s["solver"],
                "formulation": s["formulation"],
                "latency_us": latency,
                "meets_budget": latency <= budget,
                "at_optimum": s["at_optimum"],
                "success_rate": s["success_rate"],
                "stiffness_rel_median": s["stiffness_rel_median"],
                "median_us": s["median_us"],
            }
        )

    def order(e: dict[str, Any]) -> tuple:
        return (
            not e["meets_budget"],
            -_or(e["at_optimum"], -1.0),
            -_or(e["success_rate"], -1.0),
            _or(e["stiffness_rel_median"], math.inf),
            e["median_us"],
        )

    ranking.sort(key=order)
    chosen = ranking[0] if ranking and ranking[0]["meets_budget"] else None
    return chosen, ranking


def _key(s: dict[str, Any]) -> tuple[str, str, str]:
    return s["model"], s["solver"], s["formulation"]


def _or(value: float, default: float) -> float:
    return value if math.isfinite(value) else default


def make_row(
    suite: str,
    model: str,
    case: Case,
    profile: Profile,
    result: Result,
    best: float,
    build_time_us: float,
    achievable: bool | None,
    cfg: BenchConfig,
) -> dict[str, Any]:
    """The long-format row of one solve (``result`` from :meth:`BoundSolver.run`)."""
    m = result.metrics
    status = str(result.status)
    tau_error = m.tau_error if m else math.inf
    bound_violation = m.bound_violation if m else math.inf
    objective = m.objective if m else math.inf
    return {
        "suite": suite,
        "model": model,
        "index": case.index,
        "request": case.request.id,
        "kind": case.kind,
        "expected": str(case.expected),
        "achievable": achievable,
        "solver": profile.label,
        "formulation": profile.formulation,
        "status": status,
        "success": is_success(status, tau_error, bound_violation, cfg),
        "tau_error": tau_error,
        "bound_violation": bound_violation,
        "stiffness_error": m.stiffness_error if m else math.inf,
        "stiffness_error_max": m.stiffness_error_max if m else math.inf,
        "stiffness_error_rel": m.stiffness_error_rel if m else math.inf,
        "objective": objective,
        "best_objective": best,
        "suboptimality": suboptimality(objective, best, cfg.subopt_floor),
        "iterations": int(result.iterations),
        "solve_time_us": float(result.solve_time_us),
        "build_time_us": float(build_time_us),
        "request_hash": case.fingerprint,
        "f": [float(x) for x in result.f],
    }


def multimodality(
    rows: list[dict[str, Any]], best: dict[int, Any], cfg: BenchConfig, model: str
) -> dict[str, Any]:
    """Per configuration, on the requests where the certified reference found more than one
    local minimum: the share at the certified global optimum (success and suboptimality <=
    subopt_tol) and the share that ends in one of the other minima the reference found (its
    objective within subopt_tol of that minimum's)."""
    multi = {i: o for i, o in best.items() if o.multimodal}
    configs: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rows:
        if r["model"] == model and int(r["index"]) in multi:
            configs.setdefault((r["solver"], r["formulation"]), []).append(r)
    out = []
    for (solver, formulation), rs in sorted(configs.items()):

        def other(r: dict[str, Any]) -> bool:
            J = float(r["objective"])
            return any(
                abs(J - v) <= cfg.subopt_tol * max(v, cfg.subopt_floor)
                for v in multi[int(r["index"])].minima[1:]
            )

        ok = [r for r in rs if _truthy(r["success"])]
        at = [r for r in ok if float(r["suboptimality"]) <= cfg.subopt_tol]
        out.append(
            {
                "solver": solver,
                "formulation": formulation,
                "n": len(rs),
                "at_global": len(at) / len(rs),
                "in_other_minimum": sum(other(r) and r not in at for r in ok) / len(rs),
            }
        )
    return {
        "feasible": len(best),
        "certified": sum(o.certified for o in best.values()),
        "multimodal": len(multi),
        "configs": out,
    }


def _truthy(value: Any) -> bool:
    return value is True or value == "true" or value == "True"


__all__ = [
    "COLUMNS",
    "aggregate",
    "is_success",
    "make_row",
    "max_step",
    "multimodality",
    "normalise",
    "penalised_times",
    "recommend",
    "shifted_geomean",
    "suboptimality",
    "summarise",
]
