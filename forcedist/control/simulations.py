"""The simulations of ``forcedist simulate``, by name: each runs with its default parameters (or,
for those in :data:`ON_A_MODEL`, with the parameters for a given model) and writes its metrics
(JSON, Markdown) and figures (PNG) to a folder."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from forcedist.control.cascade import CascadeParams, run_cascade_simulation
from forcedist.control.closed_loop import ClosedLoopParams, run_closed_loop_simulation
from forcedist.control.observer import run_observer_simulation
from forcedist.control.stiffness_study import run_stiffness_simulation
from forcedist.control.tendon_study import run_tendon_simulation

#: the simulations that run on any model, with their parameters for a model (by name or path)
ON_A_MODEL: dict[str, Callable[[Path, str], list[Path]]] = {
    "cascade": lambda out, model: run_cascade_simulation(out, CascadeParams.for_model(model)),
    "closed-loop": lambda out, model: run_closed_loop_simulation(
        out, ClosedLoopParams.for_model(model)
    ),
}

SIMULATIONS: dict[str, Callable[[Path], list[Path]]] = {
    "stiffness": run_stiffness_simulation,
    "observer": run_observer_simulation,
    "tendon": run_tendon_simulation,
    "cascade": run_cascade_simulation,
    "closed-loop": run_closed_loop_simulation,
}

__all__ = ["ON_A_MODEL", "SIMULATIONS"]
