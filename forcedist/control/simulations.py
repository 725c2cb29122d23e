"""The simulations of ``forcedist simulate``, by name: each runs with its default parameters and
writes its metrics (JSON, Markdown) and figures (PNG) to a folder."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from forcedist.control.cascade import run_cascade_simulation
from forcedist.control.closed_loop import run_closed_loop_simulation
from forcedist.control.observer import run_observer_simulation
from forcedist.control.stiffness_study import run_stiffness_simulation
from forcedist.control.tendon_study import run_tendon_simulation

SIMULATIONS: dict[str, Callable[[Path], list[Path]]] = {
    "stiffness": run_stiffness_simulation,
    "observer": run_observer_simulation,
    "tendon": run_tendon_simulation,
    "cascade": run_cascade_simulation,
    "closed-loop": run_closed_loop_simulation,
}

__all__ = ["SIMULATIONS"]
