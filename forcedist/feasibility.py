"""Torque feasibility: the in-bounds forces whose torque is closest to the desired one.

    min_{f, t}  t   s.t.  -t <= P^T f - tau_des <= t,   f_min <= f <= f_max

a small LP (scipy's HiGHS). The torque is feasible iff t* = 0 (to a tolerance).
Also the torque-only start points the solvers share.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

from forcedist.model import HandModel

#: a torque whose best in-bounds error exceeds this (Nm) is infeasible
TORQUE_TOL = 1e-9


def closest_torque_forces(
    model: HandModel, P: np.ndarray, tau_des: np.ndarray
) -> tuple[np.ndarray, float]:
    """(f, t*): in-bounds forces minimising max |P^T f - tau_des|, and that error."""
    m, n = P.shape
    c = np.zeros(m + 1)
    c[-1] = 1.0
    ones = np.ones((n, 1))
    A = np.block([[P.T, -ones], [-P.T, -ones]])
    b = np.concatenate([tau_des, -tau_des])
    bounds = [*zip(model.f_min, model.f_max, strict=True), (0.0, None)]
    # HiGHS's default primal feasibility tolerance (1e-7) leaves torque errors ~1e-7 Nm, far
    # above TORQUE_TOL: feasible torques near zero were flagged infeasible
    res = linprog(
        c,
        A_ub=A,
        b_ub=b,
        bounds=bounds,
        method="highs",
        options={"primal_feasibility_tolerance": 1e-10},
    )
    if res.status != 0:
        raise RuntimeError(f"torque feasibility LP failed: {res.message}")
    f = np.clip(res.x[:m], model.f_min, model.f_max)
    return f, float(np.max(np.abs(P.T @ f - tau_des)))


def midrange_forces(model: HandModel, tau_des: np.ndarray, q: np.ndarray | None) -> np.ndarray:
    """f = f_mid + pinv(P^T)(tau_des - P^T f_mid): the torque exactly, as close as possible
    (2-norm) to mid-range forces. Not necessarily within bounds."""
    pinv, _ = model.torque_basis(q)
    f_mid = 0.5 * (model.f_min + model.f_max)
    return f_mid + pinv @ (tau_des - model.P(q).T @ f_mid)
