"""The backends reached through qpsolvers: the adapter and the table of backends with their
settings."""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

from forcedist.qp.highs import highs_banner_to_stderr
from forcedist.qp.problem import HessianQp, QpShape
from forcedist.qp.proxsuite_qp import PROXQP_MAX_ITER


class QpsolversQp(HessianQp):
    """One qpsolvers backend through ``qpsolvers.solve_qp``; settings pass straight through.
    Sparse-only backends get the matrices as CSC (qpsolvers would convert them with a warning)."""

    def __init__(self, shape: QpShape, name: str, settings: dict[str, Any], warm: bool) -> None:
        import qpsolvers

        self._solve_qp = qpsolvers.solve_qp
        self.name, self.settings, self.warm = name, settings, warm
        self.sparse = name not in qpsolvers.dense_solvers
        self.lb, self.ub = shape.lb, shape.ub
        if name == "highs":
            highs_banner_to_stderr()

    def solve_qp(
        self, H: np.ndarray, g: np.ndarray, A: np.ndarray, b: np.ndarray, x0: np.ndarray
    ) -> np.ndarray | None:
        H_in: np.ndarray | sp.csc_matrix = sp.csc_matrix(H) if self.sparse else H
        A_in: np.ndarray | sp.csc_matrix = sp.csc_matrix(A) if self.sparse else A
        x = self._solve_qp(
            H_in,
            g,
            A=A_in,
            b=b,
            lb=self.lb,
            ub=self.ub,
            solver=self.name,
            initvals=x0 if self.warm else None,
            **self.settings,
        )
        return None if x is None else np.asarray(x, float)


_TIGHT = 1e-11
#: qpsolvers backends: (qpsolvers name, key here, module, warm start, settings). ``warm``: the
#: backend uses ``initvals`` (the others ignore it or warn). The settings ask for tolerances
#: near machine precision: the first-order methods' defaults (~1e-3..1e-5) are too loose for a
#: 1e-4 relative optimum of (7.6).
QPSOLVERS: tuple[tuple[str, str, str, bool, dict[str, Any]], ...] = (
    ("daqp", "daqp", "daqp", False, {}),
    ("quadprog", "quadprog", "quadprog", False, {}),
    (
        "osqp",
        "osqp",
        "osqp",
        True,
        {"eps_abs": _TIGHT, "eps_rel": _TIGHT, "max_iter": 100_000, "raise_error": False},
    ),
    ("piqp", "piqp", "piqp", False, {"eps_abs": _TIGHT, "eps_rel": _TIGHT}),
    (
        "proxqp",
        "qpsolvers-proxqp",
        "proxsuite",
        True,
        {"eps_abs": _TIGHT, "eps_rel": 0.0, "max_iter": PROXQP_MAX_ITER},
    ),
    (
        "clarabel",
        "qpsolvers-clarabel",
        "clarabel",
        False,
        {"tol_gap_abs": _TIGHT, "tol_gap_rel": _TIGHT, "tol_feas": _TIGHT},
    ),
    (
        "highs",
        "highs",
        "highspy",
        False,
        {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
    ),
    ("scs", "scs", "scs", True, {"eps_abs": _TIGHT, "eps_rel": _TIGHT, "max_iters": 100_000}),
)


__all__ = [
    "QPSOLVERS",
    "QpsolversQp",
]
