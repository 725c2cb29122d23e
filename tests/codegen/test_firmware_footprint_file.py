"""``make firmware-check`` writes the footprints it measured to results/firmware/ (the table the
documentation shows): one row per package, the numbers of its :class:`Footprint`."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

from forcedist.codegen.firmware import Footprint, Size

CHECK = Path(__file__).resolve().parents[2] / "firmware" / "check.py"


def load_check():
    spec = importlib.util.spec_from_file_location("firmware_check", CHECK)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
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
    check.write_footprints(measured, tmp_path / "firmware")
    table = (tmp_path / "firmware" / "footprint.md").read_text()
    assert "| `awiwi-index` | `realtime` | 68,408 | 3,512 | 3,400 | 2,248 | 74,300 |" in table
    assert "arm-none-eabi-gcc (15:12.2.rel1-1) 12.2.1" in table
    data = json.loads((tmp_path / "firmware" / "footprint.json").read_text())
    (package,) = data["packages"]
    assert (package["flash"], package["ram"], package["linked_flash"]) == (68408, 3512, 74300)
    assert package["objects"]["fd_casadi.c"] == {"text": 67000, "data": 0, "bss": 0}
