"""The one QP form every backend receives (:class:`LeastSquaresQp`), its fixed shape, and the
conditioning every backend applies first."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


class LeastSquaresQp(Protocol):
    """min 0.5 ||J x + c||^2 s.t. A x = b, lb <= x <= ub, with the bounds and the shapes fixed
    when the backend is built; ``solve`` returns x, or None when the backend reports failure."""

    def solve(
        self, J: np.ndarray, c: np.ndarray, A: np.ndarray, b: np.ndarray, x0: np.ndarray
    ) -> np.ndarray | None: ...


@dataclass(frozen=True)
class QpShape:
    rows: int  #: rows of J
    m: int  #: variables
    n_eq: int  #: equality constraints
    lb: np.ndarray
    ub: np.ndarray


def conditioned(
    J: np.ndarray, c: np.ndarray, A: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The same QP, better posed for the backends: J^T J scaled to unit mean diagonal and the
    equality rows to unit norm (so that absolute tolerances mean the same on every model:
    moment arms are ~1e-2 m), and the residual A x - b appended to the least squares. That term
    is zero on the feasible set, so the minimiser is unchanged, but it makes the Hessian definite
    off the torque kernel: antagonistic tendons with parallel moment-arm rows leave J^T J
    singular there (dual active-set methods such as DAQP fail on it)."""
    s = np.sqrt(J.shape[1] / max(float(np.sum(J * J)), np.finfo(float).tiny))
    d = 1.0 / np.linalg.norm(A, axis=1)
    A, b = d[:, None] * A, d * b
    return np.vstack([s * J, A]), np.concatenate([s * c, -b]), A, b


class HessianQp:
    """Backends that take H = J^T J and g = J^T c."""

    def solve(
        self, J: np.ndarray, c: np.ndarray, A: np.ndarray, b: np.ndarray, x0: np.ndarray
    ) -> np.ndarray | None:
        J, c, A, b = conditioned(J, c, A, b)
        return self.solve_qp(J.T @ J, J.T @ c, A, b, x0)

    def solve_qp(
        self, H: np.ndarray, g: np.ndarray, A: np.ndarray, b: np.ndarray, x0: np.ndarray
    ) -> np.ndarray | None:
        raise NotImplementedError


__all__ = [
    "HessianQp",
    "LeastSquaresQp",
    "QpShape",
    "conditioned",
]
