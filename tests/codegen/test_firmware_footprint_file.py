"""``make firmware-check`` writes the footprints and instruction counts it measured to
results/firmware/ (the tables the documentation shows): one row per package, the numbers of its
:class:`Footprint` and of its solves on the board, read from the board's timer ticks."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

from forcedist.codegen.firmware import Footprint, Size

CHECK = Path(__file__).resolve().parents[2] / "firmware" / "check.py"


def load_check():
    spec = importlib.util.spec_from_file_location("firmware_check", CHECK)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # where its dataclasses look their annotations up
    spec.loader.exec_module(module)
    return module


def test_footprints_written_as_table_and_data(tmp_path: Path) -> None:
    check = load_check()
    measured = {
        ("awiwi-index", "realtime"): Footprint(
            objects={"fd.c": Size(1400, 8, 3504), "fd_casadi.c": Size(67000, 0, 0)},
            workspace_bytes=3400,
            stack_bytes=2248,
            stack_leaves=("exp", "sqrt"),
            linked=Size(74288, 12, 3600),
            compiler="arm-none-eabi-gcc (15:12.2.rel1-1) 12.2.1",
        ),
    }
    solves = {("awiwi-index", "realtime"): check.SolveCounts((900, 150_000, 240_000), (4, 0, 1))}
    worst = {("awiwi-index", "realtime"): check.SolveCounts((900, 360_000, 300_000), (4, 0, 1))}
    check.write_footprints(measured, solves, worst, tmp_path / "firmware")
    table = (tmp_path / "firmware" / "footprint.md").read_text()
    assert "| `awiwi-index` | `realtime` | 68,408 | 3,512 | 3,400 | 2,248 | 74,300 |" in table
    assert "arm-none-eabi-gcc (15:12.2.rel1-1) 12.2.1" in table
    data = json.loads((tmp_path / "firmware" / "footprint.json").read_text())
    (package,) = data["packages"]
    assert (package["flash"], package["ram"], package["linked_flash"]) == (68408, 3512, 74300)
    assert package["objects"]["fd_casadi.c"] == {"text": 67000, "data": 0, "bss": 0}
    # 240,000 of the 480,000 instructions of a 1 kHz tick at 480 MHz, one per cycle
    # and the worst-case build's largest, 360,000: 75 % of the tick
    row = "| `awiwi-index` | `realtime` | 3 | 150,000 | 240,000 | 2 (1) | 50% | 360,000 | 75% |"
    assert row in table
    assert package["worst_case_build"]["max"] == 360_000
    assert package["instructions_per_solve"] == {
        "median": 150_000,
        "max": 240_000,
        "max_vector": 2,
        "by_vector": [900, 150_000, 240_000],
        "status_by_vector": [4, 0, 1],
    }


#: the output of a board run under ``-icount shift=10`` (25.6 timer ticks per instruction)
BOARD_OUTPUT = """ticks empty 26
ticks nop1000 25626
ticks loop100000 5120025
ticks solve0 51226
ticks solve1 5120026
28/28 test vectors match (forces within 1e-9 N, same status and label)
"""


def test_board_ticks_become_instructions() -> None:
    check = load_check()
    checks = check.Checks()
    counts = check.check_board(BOARD_OUTPUT, [0, 1], "m/s", checks)
    assert not checks.failed
    # 51226 ticks / 25.6 = 2001 instructions, one of them the second timer read
    assert counts == check.SolveCounts((2000, 200_000), (0, 1))
    assert (counts.median, counts.worst, counts.worst_vector) == (101_000, 200_000, 1)


def test_board_counts_refused_when_the_calibration_is_off() -> None:
    """A board run without -icount: its timer ticks at 25 MHz of host time, so the known
    windows do not come out at their instruction counts, and no count is taken."""
    check = load_check()
    checks = check.Checks()
    wall_clock = BOARD_OUTPUT.replace("ticks nop1000 25626", "ticks nop1000 3")
    assert check.check_board(wall_clock, [0, 1], "m/s", checks) is None
    assert checks.failed == [
        "m/s instruction count calibration (qemu -icount shift=10)",
        "m/s instructions per fd_solve",
    ]


def test_board_counts_refused_when_a_solve_is_missing() -> None:
    check = load_check()
    checks = check.Checks()
    assert check.check_board(BOARD_OUTPUT, [0, 1, 2], "m/s", checks) is None
    assert checks.failed == ["m/s instructions per fd_solve"]
