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
