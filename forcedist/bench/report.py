"""The Markdown report and the JSON summary of one suite folder.

The report diffs cleanly (qpbenchmark): a header with the date, CPU, Python and every backend's
version (:mod:`.environment`); one table per metric (:data:`METRIC_TABLES`), each under a stable
one-line title; rows sorted by solver and formulation; numbers at fixed precision.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from forcedist.bench.config import BenchConfig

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


Cell = Callable[[dict[str, Any]], str]
Columns = list[tuple[str, Cell]]


@dataclass(frozen=True)
class MetricTable:
    """One per-metric table: rows are configurations, the first two columns solver and
    formulation. ``columns(cfg, aggs)`` gives the other (header, cell) pairs; ``note(cfg,
    reference_step)`` the line under the title; ``shown(aggs)`` whether the table appears."""

    title: str  #: ``{model}`` is substituted
    columns: Callable[[BenchConfig, list[dict[str, Any]]], Columns]
    note: Callable[[BenchConfig, float], str] = lambda cfg, step: ""
    shown: Callable[[list[dict[str, Any]]], bool] = lambda aggs: True


def _fixed(*columns: tuple[str, Cell]) -> Callable[[BenchConfig, list[dict[str, Any]]], Columns]:
    return lambda cfg, aggs: list(columns)


def _col(header: str, key: str, fmt: Callable[[Any], str]) -> tuple[str, Cell]:
    return header, lambda s: fmt(s[key])


def _within(cfg: BenchConfig, header: Callable[[str], str]) -> Columns:
    return [(header(b), lambda s, b=b: _pct(s[f"within_{b}"])) for b in cfg.budgets_us]


def _summary_columns(cfg: BenchConfig, aggs: list[dict[str, Any]]) -> Columns:
    return [
        _col("success", "success_rate", _pct),
        _col("at optimum", "at_optimum", _pct),
        _col("stiffness rel median", "stiffness_rel_median", _num),
        _col("median us", "median_us", _us),
        _col("p99 us", "p99_us", _us),
        *_within(cfg, lambda b: f"within {b}"),
        _col("shifted geomean (normalised)", "sgm_norm", _num),
    ]


def _kind_columns(cfg: BenchConfig, aggs: list[dict[str, Any]]) -> Columns:
    nan = {"success_rate": math.nan, "subopt_median": math.nan}

    def cell(s: dict[str, Any], kind: str) -> str:
        k = s["by_kind"].get(kind, nan)
        return f"{_pct(k['success_rate'])} / {_sci(k['subopt_median'])}"

    return [(kind, lambda s, kind=kind: cell(s, kind)) for kind in _kinds(aggs)]


def _kinds(aggs: list[dict[str, Any]]) -> list[str]:
    return sorted({k for s in aggs for k in s["by_kind"]})


def _trajectory_columns(cfg: BenchConfig, aggs: list[dict[str, Any]]) -> Columns:
    return [
        ("ticks", lambda s: str(s["n"])),
        *(
            (f"every tick within {b}", lambda s, b=b: _yes(s[f"every_tick_{b}"]))
            for b in cfg.budgets_us
        ),
        _col("every tick success", "all_ticks_success", _yes),
        _col("max force step (N)", "max_force_step", _num),
    ]


#: the per-metric tables of one model, in report order
METRIC_TABLES: tuple[MetricTable, ...] = (
    MetricTable(
        "Summary ({model})",
        _summary_columns,
        lambda cfg, step: (
            "Python call latencies (see above); the tables below give each metric in full."
        ),
    ),
    MetricTable(
        "Success rate ({model})",
        _fixed(
            _col("requests", "n", str),
            _col("feasible", "n_feasible", str),
            _col("success", "success_rate", _pct),
            _col("at optimum", "at_optimum", _pct),
            _col("infeasible flagged", "infeasible_flagged", _pct),
        ),
        lambda cfg, step: (
            "Success: status solved, torque error <= "
            f"{cfg.tau_tol:g} Nm and bound violation <= {cfg.bound_tol:g} N (the judge's "
            "figures), over the feasible requests. At optimum: success and suboptimality <= "
            f"{cfg.subopt_tol:g} against the certified global optimum of (7.6) (the reference "
            "of solver `global`). Infeasible flagged: infeasible torques answered "
            "`infeasible_torque` with in-bounds forces."
        ),
    ),
    MetricTable(
        "Solve latency, Python call ({model})",
        _fixed(
            _col("median us", "median_us", _us),
            _col("p99 us", "p99_us", _us),
            _col("max us", "max_us", _us),
            _col("build ms", "build_ms", _num),
        ),
    ),
    MetricTable(
        "Real-time budget ({model})",
        lambda cfg, aggs: _within(cfg, lambda b: f"within {b} ({cfg.budgets_us[b]:g} us)"),
    ),
    MetricTable(
        "Shifted geometric mean of solve time ({model})",
        _fixed(_col("shifted geomean us", "sgm_us", _us), _col("normalised", "sgm_norm", _num)),
        lambda cfg, step: (
            f"Shift {cfg.shift_us:g} us; a failure counts as "
            f"{cfg.failure_time_us:g} us (or its own time when larger); feasible requests; 1.0 is "
            "the best configuration."
        ),
    ),
    MetricTable(
        "Stiffness error ({model})",
        _fixed(
            _col("rel median", "stiffness_rel_median", _num),
            _col("rel p95", "stiffness_rel_p95", _num),
            _col("Frobenius median (Nm/rad)", "stiffness_fro_median", _num),
            _col("max-abs median", "stiffness_max_median", _num),
        ),
        lambda cfg, step: (
            "||K_q(f) - K_des||_F / ||K_des||_F (rel), (7.9) and (7.10), feasible requests."
        ),
    ),
    MetricTable(
        "Suboptimality against the certified global (7.6) optimum ({model})",
        _fixed(
            _col("median", "subopt_median", _sci),
            _col("p95", "subopt_p95", _sci),
            _col("max", "subopt_max", _sci),
        ),
        lambda cfg, step: (
            f"(J - J*) / max(J*, {cfg.subopt_floor:g}), J = 0.5 ||K_q(f) - "
            "K_des||_F^2; negative: a lower stiffness error bought by leaving the torque or the "
            "bounds of (7.6)."
        ),
    ),
    MetricTable(
        "Torque and bounds ({model})",
        _fixed(
            _col("max torque error (Nm)", "tau_error_max", _sci),
            _col("max bound violation (N)", "bound_violation_max", _sci),
        ),
    ),
    MetricTable(
        "Iterations ({model})",
        _fixed(_col("median", "iterations_median", _num), _col("max", "iterations_max", _num)),
    ),
    MetricTable(
        "By request kind: success / median suboptimality ({model})",
        _kind_columns,
        shown=lambda aggs: len(_kinds(aggs)) > 1,
    ),
    MetricTable(
        "Achievable requests ({model})",
        _fixed(
            ("achievable", lambda s: str(s.get("n_achievable", "—"))),
            ("success", lambda s: _pct(s.get("success_rate_achievable", math.nan))),
            (
                "stiffness rel median",
                lambda s: _num(s.get("stiffness_rel_median_achievable", math.nan)),
            ),
        ),
        lambda cfg, step: "Requests whose K_des the atlas labels achievable at their torque.",
        shown=lambda aggs: any("n_achievable" in s for s in aggs),
    ),
    MetricTable(
        "Trajectory: every tick and force continuity ({model})",
        _trajectory_columns,
        lambda cfg, step: (
            "Max force step: max over ticks k and tendons i of |f_k,i - f_(k-1),i| "
            "(force jumps excite the tendon controllers); the sequence of certified (7.6) optima "
            f"has {_num(step)} N (over all ticks)."
        ),
        shown=lambda aggs: any("max_force_step" in s for s in aggs),
    ),
)


def metric_tables(
    aggregates: list[dict[str, Any]],
    cfg: BenchConfig,
    model: str,
    reference_step: float = math.nan,
) -> list[str]:
    """The tables of :data:`METRIC_TABLES` for one model (``reference_step``: the largest force
    step of the certified optima along a trajectory)."""
    aggs = [s for s in aggregates if s["model"] == model]
    out = []
    for spec in METRIC_TABLES:
        if not spec.shown(aggs):
            continue
        columns = spec.columns(cfg, aggs)
        out.append(
            table(
                spec.title.format(model=model),
                ["solver", "formulation", *(header for header, _ in columns)],
                [[*_cfg_cells(s), *(cell(s) for _, cell in columns)] for s in aggs],
                spec.note(cfg, reference_step),
            )
        )
    return out


def _count(t: dict[str, Any], key: str) -> str:
    x = t.get(f"instructions_{key}")
    return "—" if x is None or not math.isfinite(x) else f"{x:,.0f}"


def _pair(t: dict[str, Any], key: str) -> str:
    return f"{_count(t, key + '_median')} / {_count(t, key + '_max')}"


def _compiled_row(name: str, t: dict[str, Any]) -> list[str]:
    """A row of the compiled C latency table: the timing record ``t`` of solver ``name``."""
    # an anchor's answers at the certified optimum (forcedist's: its Python-call rows)
    optimum = f"{t['at_optimum']} / {t['optima_known']}" if "at_optimum" in t else "—"
    return [
        f"`{name}`",
        _us(t["median_us"]),
        _us(t["p99_us"]),
        _us(t["max_us"]),
        f"{_count(t, 'median')} / {_count(t, 'max')}",
        _pair(t, "infeasible"),
        _pair(t, "warm"),
        _count(t, "worst_case"),
        _count(t, "bound"),
        optimum,
        str(t.get("cpu", "")),
    ]


_COMPILED_COLUMNS = [
    "solver",
    "median us",
    "p99 us",
    "max us",
    "instructions median / max",
    "infeasible torques median / max",
    "warm-started median / max",
    "worst case measured",
    "bound",
    "at the optimum",
    "cpu",
]
_COMPILED_NOTE = (
    "Measured in C (clock_gettime) by the generated package's timing program on the "
    "suite's feasible requests, cold: no interpreter overhead. These are the real-time "
    "figures. Instructions (callgrind, per solve, deterministic): the same requests; the "
    "suite's infeasible torques (closest-torque fallback); the suite's requests each "
    "warm-started from the previous answer (a trajectory suite only); the worst case of a "
    "build that runs every iteration of both caps, over these and adversarial requests, "
    "and the documented bound (that times forcedist.codegen.timing.WORST_CASE_MARGIN). "
    "The `anchor:` rows are reference solvers of (7.6) in C, not forcedist's, built and "
    "timed the same way (forcedist.codegen.anchors): CasADi's generated sqpmethod + qrqp "
    "with a Gauss-Newton Hessian, and a Gauss-Newton SQP on DAQP's C source; at the "
    "optimum: how many of their judged answers meet the bench's test against the certified "
    "optimum, of the requests with one."
)


def compiled_table(
    timings: dict[str, dict[str, Any]],
    aggregates: list[dict[str, Any]],
    cfg: BenchConfig,
    model: str,
) -> str:
    text = table(
        f"Compiled C latency ({model})",
        _COMPILED_COLUMNS,
        [_compiled_row(name, t) for name, t in sorted(timings.items())],
        _COMPILED_NOTE,
    )
    return text + _speedups(timings, aggregates, cfg, model)


def _speedups(
    timings: dict[str, dict[str, Any]],
    aggregates: list[dict[str, Any]],
    cfg: BenchConfig,
    model: str,
) -> str:
    """The compiled exact solver's median against IPOPT's and the fastest QP backend's Python
    calls, as list lines under the table ("" when there is nothing to compare)."""
    exact = timings.get(cfg.compiled["exact"])
    if exact is None:
        return ""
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
    return "\n" + "\n".join(lines) + "\n" if lines else ""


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
    n, checkpoints = conv["iterations"], conv["checkpoints"]
    marks = sorted({k for k in (10, 100, 1000, n) if k <= n})
    order = {"printed": 0, "errata": 1, "corrected": 2}
    rows = []
    for variant, gaps in sorted(conv["gaps"].items(), key=lambda kv: order.get(kv[0], 3)):
        cells = []
        for k in marks:
            vals = sorted(g[checkpoints.index(k)] for g in gaps)
            cells.append(_sci(vals[len(vals) // 2]))
        final = np.array([g[-1] for g in gaps])
        ok = conv.get("success", {}).get(variant)
        rows.append(
            [
                f"`{variant}`",
                "(7.7)",
                *cells,
                _pct(float(np.mean(final <= 1e-6))),
                _pct(float(np.mean(ok))) if ok else "—",
            ]
        )
    return table(
        f"Algorithm 2 convergence: printed, errata, corrected ({model})",
        [
            "variant",
            "formulation",
            *(f"gap after {k}" for k in marks),
            f"gap <= 1e-6 after {n}",
            "success",
        ],
        rows,
        f"Median over {len(conv['requests'])} requests of (C_best - C*) / |C*|, C* from IPOPT "
        "on the same (7.7) cost, from the same start and s_0. `printed`: the literal text of "
        "Algorithm 2 (g overwritten by the trial's gradient before the test, alpha <- alpha - s g "
        "with that new g, s only halves); `errata`: errata 7 only (g kept on a rejected trial, "
        "alpha <- the trial); `corrected`: errata plus s doubled on acceptance. Success: the "
        "solver's status solved (final |grad C| <= gtol (1 + |C|)) and the judge's torque and "
        "bound checks.",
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
            f"{_num(chosen['stiffness_rel_median'])}, at the certified global optimum on "
            f"{_pct(chosen['at_optimum'])} of the requests (among the configurations that meet "
            "the budget: the most requests at the optimum, then success, then stiffness error)."
        )
    return "\n".join(lines) + "\n"


def _load(load: tuple[float, float, float] | None) -> str:
    """The load average as the header states it (other work on the machine slows the Python
    latencies; the C instruction counts do not depend on it)."""
    if load is None:
        return ""
    return "; load average when written (1, 5, 15 min): " + ", ".join(f"{x:.1f}" for x in load)


def header(suite: str, env: dict[str, Any], command: str, suite_params: dict[str, Any]) -> str:
    versions = ", ".join(f"{k} {v}" for k, v in env["versions"].items())
    params = ", ".join(f"{k} = {v}" for k, v in sorted(suite_params.items()))
    return (
        f"# Benchmark: {suite} suite\n\n"
        f"Generated by `{command}`; do not edit by hand.\n\n"
        f"- Date: {env['date']} (UTC)\n"
        f"- CPU: {env['cpu']}{_load(env.get('load'))}\n"
        f"- Python: {env['python']} ({env['platform']})\n"
        f"- forcedist: {env.get('forcedist', 'unrecorded')}\n"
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


def multimodality_table(section: dict[str, Any], model: str) -> str:
    """The requests with several local minima, and where each configuration ends on them."""
    rows = [
        [
            f"`{c['solver']}`",
            f"({c['formulation']})",
            str(c["n"]),
            _pct(c["at_global"]),
            _pct(c["in_other_minimum"]),
        ]
        for c in section["configs"]
    ]
    return table(
        f"Multimodality ({model})",
        ["solver", "formulation", "multimodal requests", "at global optimum", "in another minimum"],
        rows,
        f"{section['multimodal']} of {section['feasible']} feasible requests have more than one "
        "local minimum of (7.6) (found by the certified reference's local searches, each checked "
        f"by second-order conditions); {section['certified']} of {section['feasible']} optima "
        "are certified (gap <= max(1e-6 J*, 1e-9)). Per configuration, on the multimodal "
        "requests it ran: the share at the certified global optimum, and the share that ends in "
        "one of the other minima.",
    )


__all__ = [
    "METRIC_TABLES",
    "Cell",
    "Columns",
    "MetricTable",
    "compiled_table",
    "convergence_table",
    "header",
    "metric_tables",
    "multimodality_table",
    "recommendation_text",
    "table",
    "throughput_table",
    "write_report",
]
