"""`forcedist bench` says what it will run and how long it took last time (forcedist.bench.plan)."""

import json

from forcedist.bench.config import load_config
from forcedist.bench.plan import TIMINGS, PlannedRun, describe, planned_run, record_timing
from forcedist.cli import main
from forcedist.models import get_model


def test_rows_follow_the_solver_caps():
    """ipopt runs 7.5, 7.6, 7.7 and the profile ipopt[norm=max]; suites.toml caps all but
    7.6 at 100 requests of the random suite's 300."""
    cfg = load_config()
    run = planned_run(get_model("awiwi-index"), "random", cfg, solvers=["ipopt"])
    assert (run.requests, run.configurations, run.rows) == (300, 4, 300 + 3 * 100)
    ticks = planned_run(get_model("awiwi-index"), "trajectory", cfg, solvers=["ipopt"], n=7)
    assert (ticks.requests, ticks.rows) == (7, 4 * 7)


def test_estimate_from_the_recorded_rate(tmp_path):
    run = PlannedRun("awiwi-index", "random", 300, 4, 600)
    assert "not measured yet" in describe([run], {})[1]
    record_timing(tmp_path, run, rows_run=0, rows_s=0.0, wall_s=5.0)  # all resumed: nothing
    assert not (tmp_path / TIMINGS).exists()
    record_timing(tmp_path, run, rows_run=200, rows_s=100.0, wall_s=130.0)
    entry = json.loads((tmp_path / TIMINGS).read_text())["awiwi-index/random"]
    assert (entry["seconds_per_row"], entry["fixed_s"], entry["rows"]) == (0.5, 30.0, 200)
    lines = describe([run, PlannedRun("finger-3t", "multimodal", 60, 2, 120)], {run.key: entry})
    assert "about 5.5 min" in lines[1]  # 600 rows x 0.5 s + 30 s
    assert lines[-2].startswith("estimate: about 5.5 min")
    # a resumed run that ran 2 rows in a long wall time: its fixed costs are not per row
    record_timing(tmp_path, run, rows_run=2, rows_s=1.0, wall_s=300.0)
    entry = json.loads((tmp_path / TIMINGS).read_text())["awiwi-index/random"]
    # 600 x 0.5 s + 299 s (the whole wall time per row would say 600 x 150 s = 1500 min)
    assert "about 10.0 min" in describe([run], {run.key: entry})[1]
    # a file written before fixed_s was recorded: the rate alone
    assert "about 5.0 min" in describe([run], {run.key: {"seconds_per_row": 0.5}})[1]
    assert lines[-1] == "no estimate yet for finger-3t/multimodal (measured when it runs)"
    quick = PlannedRun("awiwi-index", "random", 6, 4, 24, quick=True)
    assert "not measured yet" in describe([quick], {run.key: entry})[1]


def test_plan_prints_and_runs_nothing(tmp_path, capsys):
    args = ["bench", "--plan", "--suite", "random", "--solvers", "ipopt", "--out", str(tmp_path)]
    assert main(args) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("forcedist bench: 1 suite run(s), 600 rows")
    assert list(tmp_path.iterdir()) == []
