"""cvxpy with Clarabel: DPP parameters, the problem compiled once."""

from __future__ import annotations

import numpy as np

from forcedist.qp.problem import QpShape, conditioned


class CvxpyQp:
    """The least-squares QP written once in cvxpy with J, c, A, b as Parameters (DPP: cvxpy
    compiles the problem once in ``__init__``; each solve only substitutes the values), solved by
    Clarabel."""

    def __init__(self, shape: QpShape) -> None:
        import cvxpy as cp

        self._cp = cp
        x = cp.Variable(shape.m)
        rows = shape.rows + shape.n_eq  # with the torque rows of conditioned
        self.J = cp.Parameter((rows, shape.m))
        self.c = cp.Parameter(rows)
        self.A = cp.Parameter((shape.n_eq, shape.m))
        self.b = cp.Parameter(shape.n_eq)
        self.x = x
        self.problem = cp.Problem(
            cp.Minimize(0.5 * cp.sum_squares(self.J @ x + self.c)),
            [self.A @ x == self.b, x >= shape.lb, x <= shape.ub],
        )
        assert self.problem.is_dpp()
        # compile once now (the first solve would otherwise pay it)
        self.problem.get_problem_data(cp.CLARABEL)

    def solve(
        self, J: np.ndarray, c: np.ndarray, A: np.ndarray, b: np.ndarray, x0: np.ndarray
    ) -> np.ndarray | None:
        J, c, A, b = conditioned(J, c, A, b)
        self.J.value, self.c.value, self.A.value, self.b.value = J, c, A, b
        try:
            self.problem.solve(
                solver=self._cp.CLARABEL, tol_gap_abs=1e-11, tol_gap_rel=1e-11, tol_feas=1e-11
            )
        except self._cp.SolverError:
            return None
        if self.problem.status != self._cp.OPTIMAL:
            return None
        return np.array(self.x.value)


__all__ = [
    "CvxpyQp",
]
