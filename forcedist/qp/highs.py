"""HiGHS through highspy: its banner kept off stdout, and the small dense LPs of the linearised
bound (:mod:`forcedist.kernel.linearized`) on one reused instance per thread (building a
``highspy.Highs`` per LP, as ``scipy.optimize.linprog`` does, costs more than solving it)."""

from __future__ import annotations

import functools
import os
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np


@contextmanager
def _stdout_to_stderr() -> Iterator[None]:
    """File descriptor 1 sent to 2 (what a C library writes to stdout goes to stderr)."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


@functools.cache
def highs_banner_to_stderr() -> None:
    """HiGHS writes its banner to stdout (from C++, past sys.stdout) when a process builds its
    first ``highspy.Highs``, whatever the options; qpsolvers builds one per solve. Building the
    first one here with stdout sent to stderr keeps the banner off stdout (``forcedist solve``
    writes result lines there)."""
    import highspy

    with _stdout_to_stderr():
        highspy.Highs()


_local = threading.local()


def _instance():
    """This thread's quiet HiGHS instance."""
    if not hasattr(_local, "highs"):
        import highspy

        highs_banner_to_stderr()
        _local.highs = highspy.Highs()
        _local.highs.setOptionValue("output_flag", False)
    return _local.highs


def solve_lp(
    cost: np.ndarray, A: np.ndarray, b: np.ndarray
) -> tuple[str, np.ndarray | None, np.ndarray | None]:
    """min cost^T x s.t. A x <= b, x free (A dense): ("optimal", x, the rows' duals, <= 0 as
    ``linprog``'s marginals), ("infeasible", None, None) when HiGHS proves the rows infeasible,
    else (HiGHS's model status, None, None)."""
    import highspy

    rows, cols = A.shape
    inf = highspy.kHighsInf
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = cols, rows
    lp.col_cost_ = np.asarray(cost, float)
    lp.col_lower_, lp.col_upper_ = np.full(cols, -inf), np.full(cols, inf)
    lp.row_lower_, lp.row_upper_ = np.full(rows, -inf), np.asarray(b, float)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
    lp.a_matrix_.start_ = np.arange(0, rows * cols + 1, cols)
    lp.a_matrix_.index_ = np.tile(np.arange(cols), rows)
    lp.a_matrix_.value_ = np.ascontiguousarray(A, float).ravel()
    highs = _instance()
    highs.passModel(lp)
    highs.run()
    status = highs.getModelStatus()
    if status == highspy.HighsModelStatus.kInfeasible:
        return "infeasible", None, None
    if status != highspy.HighsModelStatus.kOptimal:
        return highs.modelStatusToString(status), None, None
    solution = highs.getSolution()
    return "optimal", np.array(solution.col_value), np.array(solution.row_dual)


__all__ = ["highs_banner_to_stderr", "solve_lp"]
