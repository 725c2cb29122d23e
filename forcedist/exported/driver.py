"""The driver protocol of every exported solver (:class:`Exported`): the status codes, the loop
:meth:`Exported.run` (the exported C driver is the same loop), its stopping rule as a CasADi
function (:func:`stepper`, for fixed-count folds), and the batch inputs (:func:`batch_arrays`)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from forcedist.exported.closest_torque import ClosestTorque
from forcedist.exported.sx import function
from forcedist.model import HandModel
from forcedist.problem import Request, Status

#: the integer status codes of the drivers (Python and C)
STATUS_CODES: tuple[Status, ...] = (
    Status.SOLVED,
    Status.INFEASIBLE_TORQUE,
    Status.ITERATION_LIMIT,
    Status.NUMERICAL_FAILURE,
    Status.INVALID_INPUT,
)
SOLVED, INFEASIBLE, ITERATION_LIMIT, NUMERICAL_FAILURE, INVALID_INPUT = range(5)


def stepper(step: ca.Function, max_iter: int, size: int, name: str) -> ca.Function:
    """The driver's stopping rule around ``step``: [state, flag, k] -> the same, where flag is 0
    (running), 1 (converged), 2 (failed) or 4 (k reached ``max_iter``), decided as
    :meth:`Exported.run` does; a stopped state is a fixed point, so ``max_iter + 1``
    applications equal the driver's loop with early exit."""
    aug, d = ca.SX.sym("aug", size + 2), ca.SX.sym("data", step.size1_in(1))
    state, flag, k = aug[:size], aug[size], aug[size + 1]
    nxt, raw, _ = step(state, d)
    limit = (raw != 1) * (k >= max_iter)
    fail = (raw == 2) * (1 - limit)
    advance = (flag == 0) * (raw != 1) * (1 - limit) * (1 - fail)
    new_flag = ca.if_else(raw == 1, 1, 4 * limit + 2 * fail + (raw == 3) * (1 - limit))
    out = ca.vertcat(
        ca.if_else(advance, nxt, state), ca.if_else(flag == 0, new_flag, flag), k + advance
    )
    return function(name, [aug, d], [out], ["aug", "data"], ["next"])


class Exported:
    """The protocol of an exportable solver, and its driver :meth:`run` (the exported C driver
    is the same loop). Subclasses set ``model``, ``max_iter``, ``state_size``, ``data_size`` and
    the functions ``setup``, ``start(data, f_prev, have_prev) -> state``,
    ``step(state, data) -> (next, flag, ...)`` (flag 0 go on, 1 converged: ``state`` is the
    answer, 3 converged: ``next`` is the answer, 2 ``next`` not finite: ``state`` is judged as
    at the cap),
    ``finish(state, data) -> (f, need_fallback, solved)``
    (``solved``: the solver's own final test, for solvers without an early convergence test)
    and ``fallback``, the closest-torque forces (a :class:`.ClosestTorque`: its functions
    ``start``, ``step``, ``post`` and the loop :meth:`.ClosestTorque.run` around them, which the
    C driver repeats)."""

    model: HandModel
    max_iter: int
    state_size: int
    data_size: int
    setup: ca.Function
    start: ca.Function
    step: ca.Function
    finish: ca.Function
    fallback: ClosestTorque

    def functions(self) -> list[ca.Function]:
        """The functions the C driver calls."""
        return [self.setup, self.start, self.step, self.finish, *self.fallback.functions()]

    def run(
        self, tau: np.ndarray, K_des: np.ndarray, q: np.ndarray, f_prev: np.ndarray | None
    ) -> tuple[np.ndarray, int, int]:
        """One solve: (forces, status code, iterations)."""
        have = 0.0 if f_prev is None else 1.0
        f_prev = np.zeros(self.model.m) if f_prev is None else f_prev
        data, valid, f_safe = self.setup(tau, np.ravel(K_des, order="F"), q, f_prev, have)
        if not valid:
            return np.asarray(f_safe).ravel(), INVALID_INPUT, 0
        state = self.start(data, f_prev, have)
        code, k = ITERATION_LIMIT, 0
        while True:
            nxt, flag = self.step(state, data)[:2]
            if flag == 1:
                code = SOLVED
                break
            if k >= self.max_iter:
                break
            if flag == 2:  # the step is not finite: the last finite iterate is judged below
                break
            state, k = nxt, k + 1
            if flag == 3:
                code = SOLVED
                break
        f, need_fallback, solved = self.finish(state, data)
        f, code = self._conclude(
            data,
            np.asarray(f).ravel(),
            code,
            bool(need_fallback),
            bool(solved),
            np.asarray(f_safe).ravel(),
        )
        return f, code, k

    def _conclude(
        self,
        data: ca.DM | np.ndarray,
        f: np.ndarray,
        code: int,
        need_fallback: bool,
        solved: bool,
        f_safe: np.ndarray,
    ) -> tuple[np.ndarray, int]:
        """The status from the loop's code and the final test; the fallback when the iterate
        is not primal feasible. ``numerical_failure`` only when that fails (or the forces are
        not finite and in bounds), and then the safe forces ``f_safe`` (the C driver's
        promise); an iterate that stopped early but passes is ``iteration_limit``."""
        if solved and code == ITERATION_LIMIT:
            code = SOLVED
        if need_fallback:
            f, infeasible, failed = (np.asarray(a).ravel() for a in self.fallback.run(data))
            if failed[0]:
                code = NUMERICAL_FAILURE
            elif infeasible[0]:
                code = INFEASIBLE
            elif code == SOLVED:
                code = ITERATION_LIMIT
        model = self.model
        inside = bool(np.all((f >= model.f_min) & (f <= model.f_max)))
        if code == NUMERICAL_FAILURE or not inside:
            return f_safe.copy(), NUMERICAL_FAILURE
        return f, code


def batch_arrays(
    model: HandModel, requests: list[Request]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(tau B x n, K_des B x n x n, q B x n) of validated requests, q_nominal where q is None:
    the inputs of the batched drivers (CasADi map and C)."""
    q0 = model.q_nominal
    return (
        np.stack([r.tau_des for r in requests]),
        np.stack([r.K_des for r in requests]),
        np.stack([q0 if r.q is None else r.q for r in requests]),
    )


__all__ = [
    "INFEASIBLE",
    "INVALID_INPUT",
    "ITERATION_LIMIT",
    "NUMERICAL_FAILURE",
    "SOLVED",
    "STATUS_CODES",
    "Exported",
    "batch_arrays",
    "stepper",
]
