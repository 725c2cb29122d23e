"""The local SQP's two numerical parts on functions whose answers are known without them: the
modified Newton matrix (|eigenvalues| floored at 1e-8 of the largest) and the Armijo line
search (t from 1, halved, accepted at value <= J + 1e-4 t slope), each at the value where its
rule decides."""

from __future__ import annotations

import numpy as np

from forcedist.kernel.local import _backtrack, _modified_newton

#: a rotation, so that the matrices are not diagonal
Q, _ = np.linalg.qr(np.array([[2.0, 1.0, 0.5], [-1.0, 3.0, 1.0], [0.5, 0.0, 1.0]]))


def test_the_modified_newton_matrix_floors_the_absolute_eigenvalues():
    """Eigenvalues 0.5, 1e-20, -0.25 become 0.5, 5e-9 (1e-8 of the largest, which is below 1:
    relative, not absolute), 0.25."""
    H = Q @ np.diag([0.5, 1e-20, -0.25]) @ Q.T
    expected = Q @ np.diag([0.5, 5e-9, 0.25]) @ Q.T
    np.testing.assert_allclose(_modified_newton(H), expected, rtol=0, atol=1e-14)


def _search(value, J=0.0, slope=-1.0):
    """The line search along d = 1 from alpha = 0 in one coordinate, every point feasible."""
    return _backtrack(value, lambda a: a, np.zeros(1), np.ones(1), J, slope)


def test_the_full_step_is_tried_first():
    """On J = -alpha every step decreases enough: the first, t = 1, is taken."""
    step = _search(lambda a: -float(a[0]))
    assert step is not None
    trial, Jt, t = step
    assert t == 1.0 and trial[0] == 1.0 and Jt == -1.0


def test_a_step_exactly_at_the_armijo_line_is_accepted():
    """J + 1e-4 t slope itself (the same operations as the test): accepted at t = 1."""
    J, slope = 0.3, -0.7
    step = _search(lambda a: J + 1e-4 * float(a[0]) * slope, J, slope)
    assert step is not None and step[2] == 1.0


def test_a_step_that_increases_the_value_is_refused():
    """A value rising at half the Armijo rate: no step decreases, no answer."""
    J, slope = 0.3, -0.7
    assert _search(lambda a: J - 0.5e-4 * float(a[0]) * slope, J, slope) is None


def test_the_halved_step_is_judged_by_its_own_length():
    """t = 1 is refused (J + 1); at t = 1/2 the value, 0.75e-4 |slope| below J, is below the
    line J + 1e-4 t slope of t = 1/2 (not below the stricter J + 1e-4 slope / t): taken."""
    J, slope = 0.3, -0.7

    def value(a):
        t = float(a[0])
        return J + 1.0 if t > 0.75 else J + 0.75e-4 * slope

    step = _search(value, J, slope)
    assert step is not None and step[2] == 0.5 and step[1] == J + 0.75e-4 * slope
