"""Clarabel through its own API, the data updated in place."""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

from forcedist.qp.problem import HessianQp, QpShape


class ClarabelQp(HessianQp):
    """Clarabel through its own API: the solver object is built on the first call and its data
    updated in place afterwards (same sparsity pattern: the full upper triangle of H and a dense
    equality block). An interior-point method: nothing to warm-start."""

    def __init__(self, shape: QpShape) -> None:
        import clarabel as clarabel_module

        # the extension ships stubs without its solver classes: typed as what it is, a module
        clarabel: Any = clarabel_module

        self._clarabel = clarabel
        m, k = shape.m, shape.n_eq
        self.rows, self.cols = np.triu_indices(m)
        order = np.lexsort((self.rows, self.cols))  # CSC: column-major
        self.rows, self.cols = self.rows[order], self.cols[order]
        self.h_indptr = np.searchsorted(self.cols, np.arange(m + 1))
        # constraints [A; I; -I] x + s = [b; ub; -lb], s in {0}^k x R_+^{2m}
        self.a_indices = np.concatenate([np.r_[np.arange(k), k + j, k + m + j] for j in range(m)])
        self.a_indptr = np.arange(m + 1) * (k + 2)
        self.shape = shape
        self.cones = [clarabel.ZeroConeT(k), clarabel.NonnegativeConeT(2 * m)]
        self.settings = clarabel.DefaultSettings()
        self.settings.verbose = False
        self.settings.presolve_enable = False  # keeps data updates allowed
        self.settings.tol_gap_abs = self.settings.tol_gap_rel = 1e-11
        self.settings.tol_feas = 1e-11
        self.solver: Any = None

    def solve_qp(
        self, H: np.ndarray, g: np.ndarray, A: np.ndarray, b: np.ndarray, x0: np.ndarray
    ) -> np.ndarray | None:
        sh = self.shape
        m, k = sh.m, sh.n_eq
        Hc = sp.csc_matrix((H[self.rows, self.cols], self.rows, self.h_indptr), shape=(m, m))
        data = np.concatenate([np.r_[A[:, j], 1.0, -1.0] for j in range(m)])
        Ac = sp.csc_matrix((data, self.a_indices, self.a_indptr), shape=(k + 2 * m, m))
        rhs = np.concatenate([b, sh.ub, -sh.lb])
        if self.solver is None:
            self.solver = self._clarabel.DefaultSolver(Hc, g, Ac, rhs, self.cones, self.settings)
        else:
            self.solver.update(P=Hc, q=g, A=Ac, b=rhs)
        sol = self.solver.solve()
        if sol.status != self._clarabel.SolverStatus.Solved:
            return None
        return np.array(sol.x)


__all__ = [
    "ClarabelQp",
]
