"""A small dense QP with box and two-sided row constraints, by DAQP and, where DAQP fails, by
Clarabel: the subproblem of the kernel-coordinate search (:mod:`forcedist.kernel`)."""

from __future__ import annotations

import ctypes
from typing import Any

import clarabel as clarabel_module
import daqp
import numpy as np
from scipy import sparse

# the extension ships stubs without its solver classes: typed as what it is, a module
clarabel: Any = clarabel_module


def dense_qp(
    H: np.ndarray,
    g: np.ndarray,
    x_lo: np.ndarray,
    x_hi: np.ndarray,
    A: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> tuple[np.ndarray, np.ndarray] | None:
    """min 0.5 x^T H x + g^T x s.t. x_lo <= x <= x_hi, lower <= A x <= upper (H positive
    definite): (x, signed multipliers of the rows of A: > 0 at the upper side). By DAQP (a dual
    active set with an iteration cap), by Clarabel (interior point) where DAQP fails; None when
    neither solves it."""
    nb, rows = len(x_lo), len(lower)
    x, _, flag, info = daqp.solve(
        np.ascontiguousarray(H),
        np.ascontiguousarray(g, float),
        np.ascontiguousarray(A),
        np.concatenate([x_hi, upper]),
        np.concatenate([x_lo, lower]),
        np.zeros(nb + rows, dtype=ctypes.c_int),
    )
    if flag in (1, 2):
        return np.asarray(x), np.asarray(info["lam"])[nb:]
    eye = np.eye(nb)
    solver = clarabel.DefaultSolver(
        sparse.csc_matrix(np.triu(H)),
        np.asarray(g, float),
        sparse.csc_matrix(np.vstack([A, -A, eye, -eye])),
        np.concatenate([upper, -lower, x_hi, -x_lo]),
        [clarabel.NonnegativeConeT(2 * rows + 2 * nb)],
        CLARABEL_SETTINGS,
    )
    sol = solver.solve()
    if str(sol.status) not in ("Solved", "AlmostSolved"):
        return None
    z = np.asarray(sol.z)
    return np.asarray(sol.x), z[:rows] - z[rows : 2 * rows]


CLARABEL_SETTINGS = clarabel.DefaultSettings()
CLARABEL_SETTINGS.verbose = False


__all__ = ["CLARABEL_SETTINGS", "dense_qp"]
