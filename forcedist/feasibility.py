"""Torque feasibility: the in-bounds forces whose torque is closest to the desired one.

    min_{f, t}  t   s.t.  -t <= P^T f - tau_des <= t,   f_min <= f <= f_max

a small LP (scipy's HiGHS), the max-abs epigraph LP (:func:`minimise_max_abs`) the LP solvers
also use. The torque is feasible iff t* = 0 (to a tolerance). Also the torque-only start points
the solvers share, and exact feasibility: the repair that makes a backend's forces exactly
feasible (:func:`repair`) and the status check on returned forces (:func:`checked_status`).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

from forcedist.model import HandModel
from forcedist.problem import Status

#: a torque whose best in-bounds error exceeds this (Nm) is infeasible
TORQUE_TOL = 1e-9


def closest_torque_forces(
    model: HandModel, P: np.ndarray, tau_des: np.ndarray
) -> tuple[np.ndarray, float]:
    """(f, t*): in-bounds forces minimising max |P^T f - tau_des|, and that error."""
    m = P.shape[0]
    # HiGHS's default primal feasibility tolerance (1e-7) leaves torque errors ~1e-7 Nm, far
    # above TORQUE_TOL: feasible torques near zero were flagged infeasible
    x = minimise_max_abs(
        P.T, -tau_des, np.zeros((0, m)), np.zeros(0), model.f_min, model.f_max, primal_tol=1e-10
    )
    if x is None:
        raise RuntimeError("torque feasibility LP failed")
    f = np.clip(x, model.f_min, model.f_max)
    return f, float(np.max(np.abs(P.T @ f - tau_des)))


def midrange_forces(model: HandModel, tau_des: np.ndarray, q: np.ndarray | None) -> np.ndarray:
    """f = f_mid + pinv(P^T)(tau_des - P^T f_mid): the torque exactly, as close as possible
    (2-norm) to mid-range forces. Not necessarily within bounds."""
    pinv, _ = model.torque_basis(q)
    f_mid = 0.5 * (model.f_min + model.f_max)
    return f_mid + pinv @ (tau_des - model.P(q).T @ f_mid)


def minimise_max_abs(
    G: np.ndarray,
    h: np.ndarray,
    A: np.ndarray,
    b: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    primal_tol: float | None = None,
) -> np.ndarray | None:
    """min_x max_i |G x + h|_i s.t. A x = b, lb <= x <= ub, as the epigraph LP
    min t s.t. -t <= G x + h <= t (scipy's HiGHS, primal feasibility tolerance ``primal_tol``
    when given); None if HiGHS reports failure. A without rows: no equalities."""
    r, m = G.shape
    cost = np.zeros(m + 1)
    cost[-1] = 1.0
    ones = np.ones((r, 1))
    res = linprog(
        cost,
        A_ub=np.block([[G, -ones], [-G, -ones]]),
        b_ub=np.concatenate([-h, h]),
        A_eq=np.hstack([A, np.zeros((A.shape[0], 1))]) if A.shape[0] else None,
        b_eq=b if A.shape[0] else None,
        bounds=[*zip(lb, ub, strict=True), (0.0, None)],
        method="highs",
        options={} if primal_tol is None else {"primal_feasibility_tolerance": primal_tol},
    )
    return res.x[:m] if res.status == 0 else None


# -- exact feasibility ------------------------------------------------------------------------


def fix_saturated(
    P: np.ndarray,
    tau: np.ndarray,
    f_ref: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    pinv_PT: np.ndarray | None = None,
) -> tuple[np.ndarray | None, int]:
    """The improved closed form (cable robots): f_F = f_ref,F + pinv(P_F^T)(tau - P^T f) on the
    free tendons F; the free tendon that violates its bounds most is fixed at that bound and the
    rest recomputed, until every force is in bounds. Returns (f, rounds), or (None, rounds) when
    the free tendons can no longer produce tau (their coupling lost rank). The forces returned
    are in [lb, ub] exactly and give tau to ``TORQUE_TOL``. ``pinv_PT`` = pinv(P^T), when known,
    saves the first pseudo-inverse."""
    f = np.array(f_ref, float)
    free = np.ones(f.size, bool)
    for rounds in range(1, f.size + 2):
        f[free] = f_ref[free]
        r = tau - P.T @ f
        if rounds == 1 and pinv_PT is not None:
            f += pinv_PT @ r
        else:
            f[free] += np.linalg.lstsq(P[free].T, r, rcond=None)[0]
        if np.max(np.abs(P.T @ f - tau)) > TORQUE_TOL:
            return None, rounds
        violation = np.where(free, np.maximum(lb - f, f - ub), 0.0)
        i = int(np.argmax(violation))
        if violation[i] <= 0.0:
            return f, rounds
        f[i] = lb[i] if f[i] < lb[i] else ub[i]
        free[i] = False
    return None, f.size + 1


def repair(
    model: HandModel, P: np.ndarray, tau: np.ndarray, f: np.ndarray, pinv_PT: np.ndarray
) -> np.ndarray | None:
    """A backend's approximate answer made exactly feasible: clipped to the bounds, then the
    torque restored on the free tendons (:func:`fix_saturated`). The change is of the order of
    the backend's tolerance; None if the torque cannot be restored."""
    return fix_saturated(
        P, tau, np.clip(f, model.f_min, model.f_max), model.f_min, model.f_max, pinv_PT
    )[0]


def exactly_feasible(model: HandModel, P: np.ndarray, tau: np.ndarray, f: np.ndarray) -> bool:
    """Torque to ``TORQUE_TOL`` and every force in [f_min, f_max] exactly."""
    return bool(
        np.all(np.isfinite(f))
        and np.all(f >= model.f_min)
        and np.all(f <= model.f_max)
        and np.max(np.abs(P.T @ f - tau)) <= TORQUE_TOL
    )


def checked_status(
    model: HandModel, P: np.ndarray, tau: np.ndarray, f: np.ndarray, claimed: Status
) -> Status:
    """The status the returned forces allow: a claimed ``solved`` stands only if they are
    exactly feasible, else it becomes ``numerical_failure`` (never a violating answer marked
    solved; :class:`BoundSolver` then reports ``infeasible_torque`` when the torque is
    infeasible). Any other claim is a failure already and stands."""
    if claimed == Status.SOLVED and not exactly_feasible(model, P, tau, f):
        return Status.NUMERICAL_FAILURE
    return claimed


__all__ = [
    "TORQUE_TOL",
    "checked_status",
    "closest_torque_forces",
    "exactly_feasible",
    "fix_saturated",
    "midrange_forces",
    "minimise_max_abs",
    "repair",
]
