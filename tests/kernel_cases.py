"""The kernel tests' shared cases: the two constructed hands with several minima, the kernel
form the global solver uses, its root box, local minima and random feasible points."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from forcedist.kernel import KernelForm, local_searches, root_box
from forcedist.solve import make_solver

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
FINGER = str(EXAMPLES / "finger-3t" / "hand.toml")
SHEATH = str(EXAMPLES / "sheath-hand" / "hand.toml")


def kernel_form(model):
    return KernelForm(model, make_solver("global", model).formulation_options)


def root(prob):
    box = root_box(prob)
    assert box is not None
    return box


def minima(prob):
    """The distinct local minima (value, forces) that the global solver's starts reach, lowest
    first."""
    lo, hi, extremes = root(prob)
    return sorted(local_searches(prob, lo, hi, extremes, [], 1e-5).minima, key=lambda m: m[0])


def feasible_points(prob, rng, count):
    """Random points of the polytope: convex combinations of its axis extreme points."""
    extremes = np.array(root(prob)[2])
    return [prob.forces(rng.dirichlet(np.ones(len(extremes))) @ extremes) for _ in range(count)]
