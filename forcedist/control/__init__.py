"""Control around the force distribution (chapters 8-10 of the source), in simulation.

- :mod:`.stiffness`: the serial interconnection (8.1), the selection rule (8.2) and the guarded
  impedance gain K_imp; :mod:`.stiffness_study` its simulation (Figure 8.3a).
- :mod:`.observer`: the friction observer (9.2) and its compensation.
- :mod:`.tendon`: tendon force control (10.2) with fixed and scheduled gains.
- :mod:`.loop` and :mod:`.cascade`: the whole chain on a finger at 1 kHz; :mod:`.finger` the
  finger and its plants (in-house Euler, or MuJoCo in :mod:`.mujoco_finger`);
  :mod:`.loop_metrics` what a run delivered (torque, forces, measured stiffness).
- :mod:`.closed_loop`: the closed-loop benchmark (the distributions compared in the cascade).
- :mod:`.plant` (tendon spring, friction) and :mod:`.report` (metrics and figure files).

``SIMULATIONS`` maps each simulation's name to the function that runs it with its default
parameters and writes its metrics (JSON, Markdown) and figures (PNG) to a folder.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from forcedist.control.cascade import run_cascade_simulation
from forcedist.control.closed_loop import run_closed_loop_simulation
from forcedist.control.observer import run_observer_simulation
from forcedist.control.stiffness_study import run_stiffness_simulation
from forcedist.control.tendon import run_tendon_simulation

SIMULATIONS: dict[str, Callable[[Path], list[Path]]] = {
    "stiffness": run_stiffness_simulation,
    "observer": run_observer_simulation,
    "tendon": run_tendon_simulation,
    "cascade": run_cascade_simulation,
    "closed-loop": run_closed_loop_simulation,
}

__all__ = ["SIMULATIONS"]
