"""ProxQP dense through the proxsuite API, the problem updated in place."""

from __future__ import annotations

import numpy as np

from forcedist.qp.problem import HessianQp, QpShape

PROXQP_MAX_ITER = 1000


class ProxsuiteQp(HessianQp):
    """ProxQP dense through proxsuite's own API: one QP object, initialised once, then updated in
    place (the factorisation workspace is reused; each solve starts from the equality-constrained
    initial guess)."""

    def __init__(self, shape: QpShape) -> None:
        from proxsuite import proxqp  # pyright: ignore[reportMissingImports]  (compiled, no stubs)

        self._proxqp = proxqp
        self.qp = proxqp.dense.QP(shape.m, shape.n_eq, 0, box_constraints=True)
        self.qp.settings.eps_abs = 1e-11
        self.qp.settings.eps_rel = 0.0
        # an infeasible QP (infeasible torque) otherwise runs ProxQP's default 10,000 outer
        # iterations: 20-50 s; converging QPs here take a few dozen
        self.qp.settings.max_iter = PROXQP_MAX_ITER
        self.qp.settings.verbose = False
        # warm-starting from the previous QP's solution (another request's, often) made ProxQP
        # need thousands of iterations on some requests; the equality-constrained guess does not
        self.qp.settings.initial_guess = proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
        self.lb, self.ub = shape.lb, shape.ub
        self.initialised = False

    def solve_qp(
        self, H: np.ndarray, g: np.ndarray, A: np.ndarray, b: np.ndarray, x0: np.ndarray
    ) -> np.ndarray | None:
        if self.initialised:
            self.qp.update(H=H, g=g, A=A, b=b, update_preconditioner=True)
        else:
            self.qp.init(H, g, A, b, None, None, None, self.lb, self.ub)
            self.initialised = True
        self.qp.solve()
        if self.qp.results.info.status != self._proxqp.QPSolverOutput.PROXQP_SOLVED:
            return None
        return np.array(self.qp.results.x)


__all__ = [
    "PROXQP_MAX_ITER",
    "ProxsuiteQp",
]
