"""The dense QP takes the linear term as any real vector, integers too (it is converted for
DAQP and for Clarabel alike)."""

from __future__ import annotations

import numpy as np

import forcedist.qp.dense as dense


def test_an_integer_linear_term_is_converted(monkeypatch):
    """min 0.5 |x|^2 - 2 (x0 + x1) on [0, 1.5]^2 with x0 + x1 <= 2, the linear term as
    integers: x = (1, 1), multiplier 1, from DAQP and from Clarabel where DAQP fails."""
    g = np.array([-2, -2])
    rows = (np.ones((1, 2)), np.array([-10.0]), np.array([2.0]))
    solve = dense.daqp.solve
    for failing in (False, True):
        if failing:
            monkeypatch.setattr(dense.daqp, "solve", lambda *a: (*solve(*a)[:2], -1, {}))
        out = dense.dense_qp(np.eye(2), g, np.zeros(2), np.full(2, 1.5), *rows)
        assert out is not None
        np.testing.assert_allclose(out[0], [1.0, 1.0], atol=1e-6)
        np.testing.assert_allclose(out[1], [1.0], atol=1e-6)
