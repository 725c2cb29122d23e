"""The driver protocol of every exported solver (:class:`Exported`): the status codes, the loop
:meth:`Exported.run` (the exported C driver is the same loop), its stopping rule as a CasADi
function (:func:`stepper`, for fixed-count folds), and the batch inputs (:func:`batch_arrays`)."""

from __future__ import annotations

import math
from functools import cached_property
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from forcedist.backend import Evaluator
from forcedist.exported.closest_torque import ClosestTorque
from forcedist.exported.sx import function
from forcedist.formulations.base import StiffnessOptions
from forcedist.kernel.certificate import ABS_GAP, REL_GAP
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

#: basin keeping on trajectories: when a previous tick is given, a further start replaces the
#: first one (which started there) only when its objective is lower by more than
#: KEEP_REL J + KEEP_ABS, so the forces do not jump between basins of nearly equal objective.
#: KEEP_ABS (Nm/rad)^2 is about the objective's accuracy at the tolerances where K_des is
#: achievable (J* = 0 at several points): 1e-9 let the sheath hand's trajectory jump 73 N
#: between two such points, 4 times in 2000 ticks; 1e-8 none
KEEP_REL, KEEP_ABS = 1.0e-4, 1.0e-8
#: a further start stops (joins) once its kernel coordinates are within JOIN_FRAC of the smallest
#: force range (2-norm; W is orthonormal, so it is the forces' distance: 1.15 N on the Awiwi
#: fingers) of a converged start's answer: it is converging there, and ends no lower. The nearest
#: two distinct local minima measured on the multimodal suites of benchmarks/suites.toml were
#: 3.6 N apart (sheath-hand, random; 23-36 N on the others)
JOIN_FRAC = 0.01


def keep_score(objective: float, have_prev: float) -> float:
    """The first start's objective as the further starts must beat it (see :data:`KEEP_REL`);
    the C driver computes the same."""
    return objective - have_prev * (KEEP_REL * abs(objective) + KEEP_ABS)


def certify_function(prefix: str) -> ca.Function:
    """``certify(objective, bound) -> (lower_bound, gap, certified)``: the certificate of
    an answer of that objective from the best lower bound on the (7.6) optimum the starts
    reached (the bound clipped to at most the objective), certified when the gap is within
    the global solver's tolerance max(REL_GAP |J|, ABS_GAP) (:mod:`forcedist.kernel.certificate`).
    The rule of the drivers (Python, batch, C): no further start once the answer is certified."""
    objective, lower = ca.SX.sym("objective"), ca.SX.sym("bound")
    low = ca.fmin(lower, objective)
    gap = objective - low
    ok = gap <= ca.fmax(REL_GAP * ca.fabs(objective), ABS_GAP)
    return function(
        f"{prefix}_certify",
        [objective, lower],
        [low, gap, ok],
        ["objective", "bound"],
        ["lower_bound", "gap", "certified"],
    )


class Answer(NamedTuple):
    """What :meth:`Exported.run` returns."""

    f: np.ndarray
    code: int  #: the status code (:data:`STATUS_CODES`)
    iterations: int  #: over all starts
    lower_bound: float  #: on the (7.6) optimum (-inf: none)
    gap: float  #: objective - lower_bound (inf: no answer to certify)
    certified: bool  #: gap within the global solver's tolerance: the answer is optimal


def joins(x: ca.SX, known: ca.SX, r: int, tol: float) -> ca.SX:
    """1 when the kernel coordinates ``x`` (r) are within ``tol`` of one of the converged starts
    in ``known`` (columns [y (r); valid (1)], one per start; invalid columns ignored)."""
    cols = known.shape[0] // (r + 1)
    out = ca.SX(0)
    for c in range(cols):
        y, valid = known[c * (r + 1) : c * (r + 1) + r], known[c * (r + 1) + r]
        d = x - y
        out = ca.fmax(out, valid * (ca.dot(d, d) <= tol**2))
    return out


def stepper(
    step: ca.Function, max_iter: int, size: int, r: int, starts: int, join_tol: float
) -> ca.Function:
    """The driver's stopping rule around ``step``: [state, flag, k], known -> the same, where flag
    is 0 (running), 1 (converged), 2 (failed), 4 (k reached ``max_iter``) or 5 (joined a
    converged start in ``known``, :func:`joins`), decided as :meth:`Exported.run` does; a
    stopped state is a fixed point, so ``max_iter + 1`` applications equal the driver's loop
    with early exit."""
    aug, d = ca.SX.sym("aug", size + 2), ca.SX.sym("data", step.size1_in(1))
    known = ca.SX.sym("known", starts * (r + 1))
    state, flag, k = aug[:size], aug[size], aug[size + 1]
    nxt, raw, _ = step(state, d)
    limit = (raw != 1) * (k >= max_iter)
    fail = (raw == 2) * (1 - limit)
    advance = (flag == 0) * (raw != 1) * (1 - limit) * (1 - fail)
    new_flag = ca.if_else(raw == 1, 1, 4 * limit + 2 * fail + (raw == 3) * (1 - limit))
    new_flag = ca.if_else(advance * (raw == 0) * joins(nxt[:r], known, r, join_tol), 5, new_flag)
    out = ca.vertcat(
        ca.if_else(advance, nxt, state), ca.if_else(flag == 0, new_flag, flag), k + advance
    )
    return function("iterate", [aug, d, known], [out], ["aug", "data", "known"], ["next"])


def _improves(candidate: tuple[np.ndarray, int, bool, float], score: float) -> bool:
    """A further start's answer replaces the kept one when it converged to in-bounds forces
    of a lower objective than the kept one's score."""
    return candidate[1] == SOLVED and not candidate[2] and candidate[3] < score


class Exported:
    """The protocol of an exportable solver, and its driver :meth:`run` (the exported C driver
    is the same loop). Subclasses set ``model``, ``options`` and ``formulation_options`` (the
    option dataclasses they were built with), ``max_iter`` (the total iteration budget over
    all starts: the bounded worst case), ``starts`` and ``start_iter`` (the budget each start
    after the first adds, see :meth:`cap`), ``state_size``, ``data_size`` and the functions
    ``setup``, ``start(data, f_prev, have_prev, index) -> state``,
    ``step(state, data) -> (next, flag, ...)`` (flag 0 go on, 1 converged: ``state`` is the
    answer, 3 converged: ``next`` is the answer, 2 stop (``next`` not finite, or the method
    cannot go on, e.g. the active set's stall): ``state`` is judged as
    at the cap),
    ``finish(state, data) -> (f, need_fallback, solved, objective, lower_bound)``
    (``solved``: the solver's own final test, for solvers without an early convergence test;
    ``lower_bound``: a lower bound on the (7.6) optimum from this start's answer, -inf without
    one), ``certify`` (:func:`certify_function`) and ``fallback``, the closest-torque forces
    (a :class:`.ClosestTorque`: its functions ``start``, ``step``, ``post`` and the loop
    :meth:`.ClosestTorque.run` around them, which the C driver repeats).

    The starts run one after the other, each to convergence or to its cap; the first start's
    answer is kept unless a later start converged to in-bounds forces of a lower objective
    (:func:`keep_score`). When the first start ends not primal feasible (an infeasible torque:
    then no start can be), the further starts are skipped and the fallback runs. They are
    skipped too once the chosen answer is certified by the best lower bound of the starts so
    far (``certify``: no start can be lower by more than the gap tolerance), and a further
    start stops when its iterate comes within ``join_tol`` of a converged start's answer
    (:data:`JOIN_FRAC`: it is heading there). Certified is reported only for a solved answer
    that needed no fallback."""

    model: HandModel
    options: Any  #: the solver's options dataclass
    formulation_options: StiffnessOptions
    max_iter: int
    starts: int = 1
    start_iter: int = 0
    join_size: int = 0  #: the leading state entries that are the kernel coordinates
    join_tol: float = 0.0  #: a further start this close to a converged one stops (JOIN_FRAC)
    state_size: int
    data_size: int
    setup: ca.Function
    start: ca.Function
    step: ca.Function
    finish: ca.Function
    certify: ca.Function
    fallback: ClosestTorque

    def functions(self) -> list[ca.Function]:
        """The functions the C driver calls."""
        return [
            self.setup,
            self.start,
            self.step,
            self.finish,
            self.certify,
            *self.fallback.functions(),
        ]

    @cached_property
    def evaluators(self) -> dict[str, Evaluator]:
        """The functions :meth:`run` calls, on NumPy values (:class:`.Evaluator`)."""
        names = ("setup", "start", "step", "finish", "certify")
        return {name: Evaluator(getattr(self, name)) for name in names}

    def cap(self, j: int) -> int:
        """The total iteration count at which start ``j`` stops: the budget of the starts up
        to ``j`` (``max_iter`` for the last start, the bounded worst case)."""
        return self.max_iter - (self.starts - 1 - j) * self.start_iter

    def run(
        self, tau: np.ndarray, K_des: np.ndarray, q: np.ndarray, f_prev: np.ndarray | None
    ) -> Answer:
        """One solve: the forces, status code, iterations over all starts and certificate."""
        have, f_prev = (0.0, np.zeros(self.model.m)) if f_prev is None else (1.0, f_prev)
        ev = self.evaluators
        data, valid, f_safe = ev["setup"](tau, np.ravel(K_des, order="F"), q, f_prev, have)
        if not valid:
            return Answer(f_safe, INVALID_INPUT, 0, -math.inf, math.inf, False)
        k, score, best, lower = 0, math.inf, None, -math.inf
        low, gap, certified = -math.inf, math.inf, False
        known: list[np.ndarray] = []  # the kernel coordinates of the converged starts
        for j in range(self.starts):
            if j > 0 and certified:
                break
            state = ev["start"](data, f_prev, have, j)
            state, code, k = self._iterate(state, data, j, k, known)
            if code is None:  # joined a converged start's answer
                continue
            if code == SOLVED:
                known.append(state[: self.join_size])
            candidate, bound = self._candidate(state, data, code)
            lower = max(lower, bound)
            if j == 0:
                best = candidate
                if candidate[2]:  # need_fallback: an infeasible torque (or no feasible
                    break  # iterate): every start is
                score = keep_score(candidate[3], have)
            elif _improves(candidate, score):
                best, score = candidate, candidate[3]
            assert best is not None
            low, gap, certified = self._certificate(best, lower)
        assert best is not None
        f, code = self._conclude(data, *best[:3], f_safe)
        if best[2] or code not in (SOLVED, ITERATION_LIMIT):  # not the start's answer
            low, gap, certified = -math.inf, math.inf, False
        return Answer(f, code, k, low, gap, certified)  # certified: a SOLVED start, kept SOLVED

    def _certificate(
        self, best: tuple[np.ndarray, int, bool, float], lower: float
    ) -> tuple[float, float, bool]:
        """(lower bound, gap, certified) of the chosen answer by the best bound of the starts
        so far (``certify``); certified only for a solved answer that needs no fallback."""
        low, gap, ok = self.evaluators["certify"](best[3], lower)
        return low, gap, bool(ok) and best[1] == SOLVED and not best[2]

    def _candidate(
        self, state: np.ndarray, data: np.ndarray, code: int
    ) -> tuple[tuple[np.ndarray, int, bool, float], float]:
        """A start's answer (forces, code, need_fallback, objective) and its lower bound; a
        start the solver's own final test calls solved is SOLVED."""
        f, need_fallback, solved, objective, bound = self.evaluators["finish"](state, data)
        if solved and code == ITERATION_LIMIT:
            code = SOLVED
        return (f, code, bool(need_fallback), objective), bound

    def _iterate(
        self, state: np.ndarray, data: np.ndarray, j: int, k: int, known: list[np.ndarray]
    ) -> tuple[np.ndarray, int | None, int]:
        """Start ``j`` from ``state`` until it converges, stops or reaches its cap (the total
        count ``k`` goes on over the starts): (its last iterate, SOLVED or ITERATION_LIMIT, or
        None when it came within ``join_tol`` of a converged start's answer in ``known``, k)."""
        r, tol2, step = self.join_size, self.join_tol**2, self.evaluators["step"]
        while True:
            nxt, flag = step(state, data)[:2]
            if flag == 1:
                return state, SOLVED, k
            if k >= self.cap(j) or flag == 2:
                # at the cap, or stopped (a step not finite, a stall): this iterate is judged
                return state, ITERATION_LIMIT, k
            state, k = nxt, k + 1
            if flag == 3:
                return state, SOLVED, k
            if known and any(np.sum((state[:r] - y) ** 2) <= tol2 for y in known):
                return state, None, k

    def _conclude(
        self,
        data: np.ndarray,
        f: np.ndarray,
        code: int,
        need_fallback: bool,
        f_safe: np.ndarray,
    ) -> tuple[np.ndarray, int]:
        """The status from the chosen start's code; the fallback when its iterate is not
        primal feasible. ``numerical_failure`` only when that fails (or the forces are
        not finite and in bounds), and then the safe forces ``f_safe`` (the C driver's
        promise); an iterate that stopped early but passes is ``iteration_limit``."""
        if need_fallback:
            f, infeasible, failed = self.fallback.run(data)
            if failed:
                code = NUMERICAL_FAILURE
            elif infeasible:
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
    "JOIN_FRAC",
    "KEEP_ABS",
    "KEEP_REL",
    "NUMERICAL_FAILURE",
    "SOLVED",
    "STATUS_CODES",
    "Answer",
    "Exported",
    "batch_arrays",
    "certify_function",
    "joins",
    "keep_score",
    "stepper",
]
