"""Report tables from hand-made aggregates."""

from forcedist.bench.config import load_config
from forcedist.bench.report import compiled_table, table


def test_table_is_stable_markdown():
    text = table("T (m)", ["solver", "formulation", "x"], [["`a`", "(7.6)", "1"]], "note")
    assert text.splitlines() == [
        "### T (m)",
        "",
        "note",
        "",
        "| solver | formulation | x |",
        "|---|---|---:|",
        "| `a` | (7.6) | 1 |",
    ]


def test_compiled_ratios_against_ipopt_and_fastest_qp_backend():
    cfg = load_config()
    aggs = [
        {"model": "m", "solver": "ipopt", "formulation": "7.6", "median_us": 1000.0},
        {"model": "m", "solver": "sqp-a", "formulation": "7.6", "median_us": 500.0},
        {"model": "m", "solver": "sqp-b", "formulation": "7.6", "median_us": 200.0},
        {"model": "m", "solver": "qp-affine", "formulation": "7.6", "median_us": 50.0},
    ]
    timings = {cfg.compiled["exact"]: {"median_us": 10.0, "p99_us": 12.0, "max_us": 20.0}}
    text = compiled_table(timings, aggs, cfg, "m")
    assert "median: 100x" in text  # IPOPT 1000 us / 10 us
    assert "`sqp-b` (7.6), Python call, median / compiled median: 20x" in text


def test_compiled_table_shows_the_instruction_counts_of_each_kind():
    cfg = load_config()
    t = {"median_us": 4.0, "p99_us": 6.0, "max_us": 9.0, "instructions_median": 36000.0}
    t |= {"instructions_max": 65000, "instructions_infeasible_median": 47186.0}
    t |= {"instructions_infeasible_max": 103643, "instructions_warm_median": None}
    t |= {"instructions_worst_case": 277732, "instructions_bound": 347165}
    row = compiled_table({"realtime": t}, [], cfg, "m").splitlines()[-1]
    assert row.split(" | ")[4:9] == [
        "36,000 / 65,000",
        "47,186 / 103,643",
        "— / —",
        "277,732",
        "347,165",
    ]
