"""The Markdown report and the JSON summary of one suite folder.

The report diffs cleanly (qpbenchmark): a header with the date, CPU, Python and every backend's
version; one table per metric, each under a stable one-line title; rows sorted by solver and
formulation; numbers at fixed precision.
"""

from __future__ import annotations

import datetime
import importlib.metadata
import math
import os
import platform
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from forcedist.bench.config import BenchConfig
from forcedist.machine import cpu_name
from forcedist.solvers import REGISTRY

#: distributions named in the header besides each solver's own backends
_PACKAGES = (
    "numpy",
    "scipy",
    "casadi",
    "jax",
    "jaxlib",
    "cvxpy",
    "clarabel",
    "proxsuite",
    "qpsolvers",
    "daqp",
    "quadprog",
    "osqp",
    "piqp",
    "highspy",
    "scs",
    "matplotlib",
)


def ipopt_version() -> str:
    """IPOPT's version, from the library CasADi bundles (``libipopt.so.X.Y.Z``)."""
    import casadi

    libs = sorted(Path(casadi.__file__).parent.glob("libipopt.so.*.*.*"))
    return libs[-1].name.removeprefix("libipopt.so.") if libs else "unknown"


def backend_versions() -> dict[str, str]:
    """Versions of the numeric backends and of every registered solver's required modules."""
    modules = {m for spec in REGISTRY.values() for m in spec.requires}
    dists = importlib.metadata.packages_distributions()
    names = set(_PACKAGES) | {d for m in modules for d in dists.get(m, [m])}
    out = {}
    for name in sorted(names, key=str.lower):
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            continue
    if "casadi" in out:
        out["ipopt (via casadi)"] = ipopt_version()
    return out


def machine() -> dict[str, Any]:
    """Where a measurement was made: CPU, Python, platform and every backend's version."""
    return {
        "cpu": f"{cpu_name()} ({os.cpu_count()} logical cores)",
        "python": platform.python_version(),
        "platform": f"{platform.system()} {platform.machine()}",
        "versions": backend_versions(),
    }


def environment() -> dict[str, Any]:
    """:func:`machine` and today's date, for report headers."""
    return {"date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d"), **machine()}


# -- formatting ---------------------------------------------------------------------------


def _us(x: float) -> str:
    if not math.isfinite(x):
        return "—"
    return f"{x:.0f}" if x >= 100 else f"{x:.3g}"


def _pct(x: float) -> str:
    return "—" if not math.isfinite(x) else f"{100 * x:.1f}%"


def _sci(x: float) -> str:
    return "—" if not math.isfinite(x) else "0" if x == 0 else f"{x:.2e}"


def _num(x: float) -> str:
    return "—" if not math.isfinite(x) else f"{x:.3g}"


def _yes(x: bool) -> str:
    return "yes" if x else "no"


def table(title: str, headers: Sequence[str], rows: Sequence[Sequence[str]], note: str = "") -> str:
    lines = [f"### {title}", ""]
    if note:
        lines += [note, ""]
    lines.append("| " + " | ".join(headers) + " |")
    lines.append("|" + "|".join("---" if i < 2 else "---:" for i in range(len(headers))) + "|")
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def _cfg_cells(s: dict[str, Any]) -> list[str]:
    return [f"`{s['solver']}`", f"({s['formulation']})"]


# -- the report ---------------------------------------------------------------------------


def metric_tables(
    aggregates: list[dict[str, Any]],
    cfg: BenchConfig,
    model: str,
    reference_step: float = math.nan,
) -> list[str]:
    """The per-metric tables of one model (``reference_step``: the largest force step of the
    best-known optima along a trajectory)."""
    aggs = [s for s in aggregates if s["model"] == model]
    budgets = list(cfg.budgets_us)
    head = ["solver", "formulation"]
    out = [
        table(
            f"Summary ({model})",
            [
                *head,
                "success",
                "at optimum",
                "stiffness rel median",
                "median us",
                "p99 us",
                *(f"within {b}" for b in budgets),
                "shifted geomean (normalised)",
            ],
            [
                [
                    *_cfg_cells(s),
                    _pct(s["success_rate"]),
                    _pct(s["at_optimum"]),
                    _num(s["stiffness_rel_median"]),
                    _us(s["median_us"]),
                    _us(s["p99_us"]),
                    *(_pct(s[f"within_{b}"]) for b in budgets),
                    _num(s["sgm_norm"]),
                ]
                for s in aggs
            ],
            "Python call latencies (see above); the tables below give each metric in full.",
        ),
        table(
            f"Success rate ({model})",
            [*head, "requests", "feasible", "success", "at optimum", "infeasible flagged"],
            [
                [
                    *_cfg_cells(s),
                    str(s["n"]),
                    str(s["n_feasible"]),
                    _pct(s["success_rate"]),
                    _pct(s["at_optimum"]),
                    _pct(s["infeasible_flagged"]),
                ]
                for s in aggs
            ],
            "Success: status solved, torque error <= "
            f"{cfg.tau_tol:g} Nm and bound violation <= {cfg.bound_tol:g} N (the judge's "
            "figures), over the feasible requests. At optimum: success and suboptimality <= "
            f"{cfg.subopt_tol:g}. Infeasible flagged: infeasible torques answered "
            "`infeasible_torque` with in-bounds forces.",
        ),
        table(
            f"Solve latency, Python call ({model})",
            [*head, "median us", "p99 us", "max us", "build ms"],
            [
                [
                    *_cfg_cells(s),
                    _us(s["median_us"]),
                    _us(s["p99_us"]),
                    _us(s["max_us"]),
                    _num(s["build_ms"]),
                ]
                for s in aggs
            ],
        ),
        table(
            f"Real-time budget ({model})",
            [*head, *(f"within {b} ({cfg.budgets_us[b]:g} us)" for b in budgets)],
            [[*_cfg_cells(s), *(_pct(s[f"within_{b}"]) for b in budgets)] for s in aggs],
        ),
        table(
            f"Shifted geometric mean of solve time ({model})",
            [*head, "shifted geomean us", "normalised"],
            [[*_cfg_cells(s), _us(s["sgm_us"]), _num(s["sgm_norm"])] for s in aggs],
            f"Shift {cfg.shift_us:g} us; a failure counts as {cfg.failure_time_us:g} us (or its "
            "own time when larger); feasible requests; 1.0 is the best configuration.",
        ),
        table(
            f"Stiffness error ({model})",
            [*head, "rel median", "rel p95", "Frobenius median (Nm/rad)", "max-abs median"],
            [
                [
                    *_cfg_cells(s),
                    _num(s["stiffness_rel_median"]),
                    _num(s["stiffness_rel_p95"]),
                    _num(s["stiffness_fro_median"]),
                    _num(s["stiffness_max_median"]),
                ]
                for s in aggs
            ],
            "||K_q(f) - K_des||_F / ||K_des||_F (rel), (7.9) and (7.10), feasible requests.",
        ),
        table(
            f"Suboptimality against the best-known (7.6) optimum ({model})",
            [*head, "median", "p95", "max"],
            [
                [
                    *_cfg_cells(s),
                    _sci(s["subopt_median"]),
                    _sci(s["subopt_p95"]),
                    _sci(s["subopt_max"]),
                ]
                for s in aggs
            ],
            f"(J - J*) / max(J*, {cfg.subopt_floor:g}), J = 0.5 ||K_q(f) - K_des||_F^2; negative: "
            "a lower stiffness error bought by leaving the torque or the bounds of (7.6).",
        ),
        table(
            f"Torque and bounds ({model})",
            [*head, "max torque error (Nm)", "max bound violation (N)"],
            [
                [*_cfg_cells(s), _sci(s["tau_error_max"]), _sci(s["bound_violation_max"])]
                for s in aggs
            ],
        ),
        table(
            f"Iterations ({model})",
            [*head, "median", "max"],
            [
                [*_cfg_cells(s), _num(s["iterations_median"]), _num(s["iterations_max"])]
                for s in aggs
            ],
        ),
    ]
    kinds = sorted({k for s in aggs for k in s["by_kind"]})
    if len(kinds) > 1:
        nan = {"success_rate": math.nan, "subopt_median": math.nan}
        out.append(
            table(
                f"By request kind: success / median suboptimality ({model})",
                [*head, *kinds],
                [
                    [
                        *_cfg_cells(s),
                        *(
                            f"{_pct(k['success_rate'])} / {_sci(k['subopt_median'])}"
                            for k in (s["by_kind"].get(kind, nan) for kind in kinds)
                        ),
                    ]
                    for s in aggs
                ],
            )
        )
    if any("n_achievable" in s for s in aggs):
        out.append(
            table(
                f"Achievable requests ({model})",
                [*head, "achievable", "success", "stiffness rel median"],
                [
                    [
                        *_cfg_cells(s),
                        str(s.get("n_achievable", "—")),
                        _pct(s.get("success_rate_achievable", math.nan)),
                        _num(s.get("stiffness_rel_median_achievable", math.nan)),
                    ]
                    for s in aggs
                ],
                "Requests whose K_des the atlas labels achievable at their torque.",
            )
        )
    if any("max_force_step" in s for s in aggs):
        out.append(
            table(
                f"Trajectory: every tick and force continuity ({model})",
                [
                    *head,
                    "ticks",
                    *(f"every tick within {b}" for b in budgets),
                    "every tick success",
                    "max force step (N)",
                ],
                [
                    [
                        *_cfg_cells(s),
                        str(s["n"]),
                        *(_yes(s[f"every_tick_{b}"]) for b in budgets),
                        _yes(s["all_ticks_success"]),
                        _num(s["max_force_step"]),
                    ]
                    for s in aggs
                ],
                "Max force step: max over ticks k and tendons i of |f_k,i - f_(k-1),i| (force "
                "jumps excite the tendon controllers); the sequence of best-known (7.6) optima "
                f"has {_num(reference_step)} N (over all ticks).",
            )
        )
    return out


def compiled_table(
    timings: dict[str, dict[str, Any]],
    aggregates: list[dict[str, Any]],
    cfg: BenchConfig,
    model: str,
) -> str:
    rows = [
        [
            f"`{name}`",
            _us(t["median_us"]),
            _us(t["p99_us"]),
            _us(t["max_us"]),
            _num(t.get("instructions_max", math.nan)),
            _num(t.get("instructions_worst_case", math.nan)),
            str(t.get("cpu", "")),
        ]
        for name, t in sorted(timings.items())
    ]
    text = table(
        f"Compiled C latency ({model})",
        [
            "solver",
            "median us",
            "p99 us",
            "max us",
            "instructions max",
            "instructions worst case",
            "cpu",
        ],
        rows,
        "Measured in C (clock_gettime) by the generated package's timing program: no "
        "interpreter overhead. These are the real-time figures.",
    )
    exact = timings.get(cfg.compiled["exact"])
    if exact is None:
        return text
    aggs = [s for s in aggregates if s["model"] == model]
    ipopt = [s for s in aggs if s["solver"] == "ipopt" and s["formulation"] == "7.6"]
    qps = [s for s in aggs if any(s["solver"].startswith(p) for p in cfg.compiled["qp_prefixes"])]
    lines = []
    if ipopt:
        ratio = ipopt[0]["median_us"] / exact["median_us"]
        lines.append(
            f"- IPOPT (7.6), Python call, median / compiled `{cfg.compiled['exact']}` "
            f"median: {ratio:.0f}x"
        )
    if qps:
        best = min(qps, key=lambda s: s["median_us"])
        ratio = best["median_us"] / exact["median_us"]
        lines.append(
            f"- fastest QP backend `{best['solver']}` ({best['formulation']}), Python call, "
            f"median / compiled median: {ratio:.0f}x"
        )
    return text + ("\n" + "\n".join(lines) + "\n" if lines else "")


def throughput_table(entries: list[dict[str, Any]], model: str) -> str:
    return table(
        f"Batched throughput ({model})",
        [
            "path",
            "requests/s (batched call)",
            "requests/s (with checks)",
            "max abs diff vs single (N)",
        ],
        [
            [
                f"`{e['path']}`",
                f"{e['requests_per_s']:.0f}",
                f"{e['requests_per_s_checked']:.0f}",
                _sci(e["max_abs_diff_vs_single"]),
            ]
            for e in entries
        ],
        note="The batched call times the solver's batch entry point on validated requests; "
        "with checks adds Python validation of every request and the judge's torque and bound "
        "checks of every row (forcedist.batch.throughput).",
    )


def convergence_table(conv: dict[str, Any], model: str) -> str:
    n = conv["iterations"]
    marks = [k for k in (10, 100, 1000, n) if k <= n]
    marks = sorted(set(marks))
    rows = []
    for variant, gaps in sorted(conv["gaps"].items()):
        cells = []
        for k in marks:
            vals = sorted(g[k - 1] for g in gaps)
            cells.append(_sci(vals[len(vals) // 2]))
        rows.append([f"`{variant}`", "(7.7)", *cells])
    return table(
        f"Algorithm 2 convergence, printed vs corrected ({model})",
        ["variant", "formulation", *(f"gap after {k}" for k in marks)],
        rows,
        f"Median over {len(conv['requests'])} requests of (C_best - C*) / |C*|, C* from IPOPT "
        "on the same (7.7) cost (errata 7: the printed variant overwrites g at a rejected trial "
        "and only halves the step).",
    )


def recommendation_text(chosen: dict[str, Any] | None, cfg: BenchConfig, model: str) -> str:
    budget = cfg.recommend_budget
    q = f"p{100 * cfg.recommend_quantile:g}"
    lines = [f"### Recommendation ({model})", ""]
    if chosen is None:
        lines.append(
            f"No configuration meets the {budget} budget ({cfg.budget_us(budget):g} us) at its "
            f"{q} Python-call latency."
        )
    else:
        lines.append(
            f"The chosen solver: `{chosen['solver']}` ({chosen['formulation']}): {q} latency "
            f"{_us(chosen['latency_us'])} us within the {budget} budget, success "
            f"{_pct(chosen['success_rate'])}, median relative stiffness error "
            f"{_num(chosen['stiffness_rel_median'])}, at the best-known optimum on "
            f"{_pct(chosen['at_optimum'])} of the requests (among the configurations that meet "
            "the budget: the most requests at the optimum, then success, then stiffness error)."
        )
    return "\n".join(lines) + "\n"


def header(suite: str, env: dict[str, Any], command: str, suite_params: dict[str, Any]) -> str:
    versions = ", ".join(f"{k} {v}" for k, v in env["versions"].items())
    params = ", ".join(f"{k} = {v}" for k, v in sorted(suite_params.items()))
    return (
        f"# Benchmark: {suite} suite\n\n"
        f"Generated by `{command}`; do not edit by hand.\n\n"
        f"- Date: {env['date']} (UTC)\n"
        f"- CPU: {env['cpu']}\n"
        f"- Python: {env['python']} ({env['platform']})\n"
        f"- Backends: {versions}\n"
        f"- Suite parameters: {params}\n\n"
        "Latencies are Python call latencies: `time.perf_counter_ns` around the solver's "
        "`solve` call only, after warm-up, with the garbage collector paused. They include "
        "the interpreter overhead, which for problems this small is many times the "
        "arithmetic; they are not controller timings. The real-time figures are the compiled "
        "C latencies (their own table, when the code generator is in this build).\n"
    )


def write_report(path: Path, parts: list[str]) -> None:
    path.write_text("\n".join(p.rstrip() + "\n" for p in parts))
