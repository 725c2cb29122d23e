"""The three types every solver shares: a request, a result, and the judge's metrics."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np

from forcedist.errors import FieldError
from forcedist.validate import real_array


class Status(StrEnum):
    """What a user can act on. Only ``solved`` claims that the forces meet the contract: the
    judge's torque and bound checks pass (:data:`ACCEPT_TOL`) on the returned forces.

    Examples:
        >>> from forcedist import Status
        >>> Status("solved") is Status.SOLVED, str(Status.INFEASIBLE_TORQUE)
        (True, 'infeasible_torque')
    """

    #: the solver converged and the judge confirms exact torque and forces in bounds
    SOLVED = "solved"
    #: the solver converged on its formulation's objective, but the forces miss the torque or
    #: the bounds by more than :data:`ACCEPT_TOL`: what soft-bound (7.7) and penalty (7.5)
    #: formulations reach when their penalties do not hold; ``tau_error`` and
    #: ``bound_violation`` say by how much
    APPROXIMATE = "approximate"
    #: the desired torque is outside what the force limits allow: the forces returned are in
    #: bounds with the closest torque (max-abs torque error minimised).
    INFEASIBLE_TORQUE = "infeasible_torque"
    ITERATION_LIMIT = "iteration_limit"
    #: the solver failed (or raised) on this request; ``error`` says how
    NUMERICAL_FAILURE = "numerical_failure"
    #: the request is malformed or outside the input limits; ``error`` names the field
    INVALID_INPUT = "invalid_input"


#: the judge's acceptance tolerance (Nm for the torque, N for the bounds) behind ``solved``
ACCEPT_TOL = 1.0e-6


class Optimality(StrEnum):
    """What a result's optimality for its formulation is known to be (written by
    :class:`forcedist.solve.BoundSolver`, never by the solver's own flag alone).

    Examples:
        >>> from forcedist import Optimality
        >>> [str(o) for o in Optimality]
        ['certified', 'local', 'none']
    """

    #: the global optimum, with a lower bound and a gap (``Result.lower_bound``, ``gap``)
    CERTIFIED = "certified"
    #: a stationary point: the first-order conditions checked from the forces ((7.6) with the
    #: Frobenius norm), or the solver's own KKT test (other formulations)
    LOCAL = "local"
    #: not claimed: relaxations, torque-only baselines, fixed-iteration methods, failures
    NONE = "none"


@dataclass(frozen=True, eq=False)
class Request:
    """Desired joint torque ``tau_des`` (n, Nm), desired joint stiffness ``K_des`` (n x n,
    symmetric, Nm/rad) and joint position ``q`` (n, rad; None for the model's nominal one).

    Examples:
        >>> import numpy as np
        >>> from forcedist import Request
        >>> request = Request(tau_des=[0.1, 0.3, 0.2, 0.1], K_des=np.diag([2.0, 3.0, 2.0, 1.0]))
        >>> request.validated(4).tau_des
        array([0.1, 0.3, 0.2, 0.1])
        >>> request.validated(3)
        Traceback (most recent call last):
        ...
        forcedist.errors.FieldError: tau: must be a list of 3 numbers, got 4 entries
    """

    tau_des: np.ndarray
    K_des: np.ndarray
    q: np.ndarray | None = None
    id: str = ""

    def validated(self, n: int) -> Request:
        """This request as float arrays, or a :class:`FieldError` naming the bad field: the one
        check of request data (real numbers, never strings or booleans; finite; magnitude at
        most :data:`~forcedist.validate.MAGNITUDE_LIMIT`; K_des symmetric)."""
        tau = real_array(self.tau_des, (n,), "tau")
        K = real_array(self.K_des, (n, n), "K_des")
        if not np.allclose(K, K.T, rtol=1e-9, atol=1e-12):
            raise FieldError("K_des", "must be symmetric")
        q = None if self.q is None else real_array(self.q, (n,), "q")
        return Request(tau_des=tau, K_des=0.5 * (K + K.T), q=q, id=self.id)


@dataclass(frozen=True)
class Metrics:
    """Computed by :func:`forcedist.judge` from the returned forces, for every solver.

    Examples:
        >>> from forcedist import Metrics
        >>> Metrics(0.0, 0.0, 7.4, 4.1, 0.8, 27.0).stiffness_error
        7.4
    """

    tau_error: float  #: max |P^T f - tau_des| (Nm)
    bound_violation: float  #: max(f_min - f, f - f_max, 0) (N)
    stiffness_error: float  #: ||K_q(f) - K_des||_F (Nm/rad), (7.9)
    stiffness_error_max: float  #: max |K_q(f) - K_des|_ij (Nm/rad), (7.10)
    stiffness_error_rel: float  #: stiffness_error / ||K_des||_F
    objective: float  #: 0.5 ||W o (K_q(f) - K_des)||_F^2, the (7.6) objective

    def feasible(self, tol: float = ACCEPT_TOL) -> bool:
        """Exact torque and forces in bounds, to ``tol`` (Nm and N)."""
        return self.tau_error <= tol and self.bound_violation <= tol


@dataclass
class Result:
    """What every solver returns. ``status`` and ``info`` are the solver's own word;
    ``metrics`` is the judge's.

    Examples:
        >>> import numpy as np
        >>> from forcedist import Request
        >>> request = Request(tau_des=[0.1, 0.3, 0.2, 0.1], K_des=np.diag([2.0, 3.0, 2.0, 1.0]))
        >>> from forcedist import get_model, make_solver
        >>> result = make_solver("realtime", get_model("awiwi-index")).run(request)
        >>> str(result.status), str(result.optimality), result.f.shape
        ('solved', 'certified', (8,))
        >>> result.metrics.tau_error < 1e-9, result.metrics.bound_violation
        (True, 0.0)
    """

    f: np.ndarray
    status: Status
    iterations: int = 0
    solve_time_us: float = float("nan")
    info: dict[str, Any] = field(default_factory=dict)
    metrics: Metrics | None = None
    error: str = ""
    optimality: Optimality = Optimality.NONE
    #: a proven lower bound on the optimal objective and objective - lower_bound, where known
    lower_bound: float | None = None
    gap: float | None = None

    @property
    def success(self) -> bool:
        """Solved, with the judge confirming exact torque and forces in bounds (1e-6)."""
        return self.status == Status.SOLVED and self.metrics is not None and self.metrics.feasible()

    @classmethod
    def failed(cls, m: int, status: Status, error: str) -> Result:
        """The result of a request that produced no forces (NaN), with ``error`` saying why:
        ``invalid_input`` for bad request data, ``numerical_failure`` for a solver fault."""
        return cls(f=np.full(m, np.nan), status=status, error=error)


__all__ = [
    "Metrics",
    "Request",
    "Result",
    "Status",
]
