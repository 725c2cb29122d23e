"""Control around the force distribution (chapters 8-10 of the source), in simulation.

- :mod:`.stiffness`: the serial interconnection (8.1), the selection rule (8.2) and the guarded
  impedance gain K_imp; :mod:`.stiffness_study` its simulation (Figure 8.3a).
- :mod:`.observer`: the friction observer (9.2) and its compensation.
- :mod:`.tendon`: tendon force control (10.2) with fixed and scheduled gains;
  :mod:`.tendon_study` its step tests (Figures 10.1-10.3).
- :mod:`.loop` and :mod:`.cascade`: the whole chain on a finger at 1 kHz; :mod:`.finger` the
  finger and its plants (in-house Euler, or MuJoCo in :mod:`.mujoco_finger`);
  :mod:`.loop_metrics` what a run delivered (torque, forces, measured stiffness).
- :mod:`.closed_loop`: the closed-loop benchmark (the distributions compared in the cascade).
- :mod:`.plant` (tendon spring, friction) and :mod:`.report` (metrics and figure files).

:data:`.simulations.SIMULATIONS` maps each simulation's name to the function that runs it with
its default parameters and writes its metrics (JSON, Markdown) and figures (PNG) to a folder.
This package imports nothing itself, so that importing the loop or a controller loads neither
matplotlib nor the studies.
"""
