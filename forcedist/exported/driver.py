"""The driver protocol of every exported solver (:class:`Exported`): the status codes, the
drivers' rules written once as CasADi functions (when a start ends, :func:`advance_function`;
which start's answer is kept, its certificate, when the certificate's search runs and when
the starts end, :func:`choose_function`), which the loop :meth:`Exported.run` and the batch (through
:func:`stepper`: ``step`` and ``advance`` in one function, one call per iteration, folded for
the batch) and the exported C driver (``step``, then ``advance``) all call, and the batch
inputs (:func:`batch_arrays`)."""

from __future__ import annotations

import math
from functools import cached_property
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from forcedist.backend import Evaluator
from forcedist.exported.box_certificate import BoxCertificate
from forcedist.exported.closest_torque import ClosestTorque
from forcedist.exported.sx import fixed, function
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


def keep_score(objective: Any, have_prev: Any) -> Any:
    """The first start's objective as the further starts must beat it (see :data:`KEEP_REL`);
    on floats or CasADi expressions (:func:`choose_function`)."""
    return objective - have_prev * (KEEP_REL * abs(objective) + KEEP_ABS)


def certify_function(prefix: str) -> ca.Function:
    """``certify(objective, bound) -> (lower_bound, gap, certified)``: the certificate of
    an answer of that objective from the best lower bound on the (7.6) optimum the starts
    reached (the bound clipped to at most the objective), certified when the gap is within
    the global solver's tolerance max(REL_GAP |J|, ABS_GAP) (:mod:`forcedist.kernel.certificate`);
    part of :func:`choose_function`."""
    objective, lower = ca.SX.sym("objective"), ca.SX.sym("bound")
    # comparisons, not fmin and fmax (generated C calls libm for those), each ordered so that
    # a NaN objective is ignored as fmin and fmax ignore it
    low = ca.if_else(objective < lower, objective, lower)
    gap = objective - low
    tol = REL_GAP * ca.fabs(objective)
    ok = gap <= ca.if_else(tol > ABS_GAP, tol, ABS_GAP)
    return function(
        f"{prefix}_certify",
        [objective, lower],
        [low, gap, ok],
        ["objective", "bound"],
        ["lower_bound", "gap", "certified"],
    )


#: the flags of :func:`advance_function`: running; converged (the state is the answer);
#: stopped (a step not finite, a stall: the state is judged as at the cap); converged (the
#: next state is the answer); the cap; joined a converged start (never judged)
RUNNING, CONVERGED, STOPPED, SETTLED, AT_CAP, JOINED = range(6)
#: their names, in order (the C driver's enum)
FLAG_NAMES = ("RUNNING", "CONVERGED", "STOPPED", "SETTLED", "AT_CAP", "JOINED")
#: what the drivers make of a start that ended with each flag (None: joined, not judged)
OUTCOME = {
    CONVERGED: SOLVED,
    STOPPED: ITERATION_LIMIT,
    SETTLED: SOLVED,
    AT_CAP: ITERATION_LIMIT,
    JOINED: None,
}
#: the choice's record before the first start (:func:`choose_function`): [score, objective,
#: best lower bound, solved, need_fallback]
KEPT_START = (math.inf, 0.0, -math.inf, 0.0, 0.0)


def advance_function(prefix: str, size: int, r: int, starts: int, join_tol: float) -> ca.Function:
    """``<prefix>_advance(raw, k, cap, next, known) -> (flag, move)``: the drivers' stopping
    rule after one step (Python, the batch's :func:`stepper` and C call it; written once).
    ``raw`` is the step's flag (0 go on, 1 converged at the state, 2 stop, 3 converged at
    ``next``), ``k`` the iterations so far, ``cap`` the count at which this start stops,
    ``next`` the step's state (its first ``r`` entries the kernel coordinates) and ``known``
    the converged starts' coordinates (``starts`` columns [y (r); valid (1)], :func:`joins`).
    ``move``: the state becomes ``next`` and k counts one more; ``flag``: :data:`RUNNING`, or
    why this start ends (:data:`OUTCOME`). At the cap a step is not taken (unless it
    converged at the state); a step that comes within ``join_tol`` of a converged start's
    answer is taken, and the start ends there (it is converging to that answer)."""
    raw, k, cap = ca.SX.sym("raw"), ca.SX.sym("k"), ca.SX.sym("cap")
    nxt, known = ca.SX.sym("next", size), ca.SX.sym("known", starts * (r + 1))
    limit = (raw != CONVERGED) * (k >= cap)
    fail = (raw == STOPPED) * (1 - limit)
    move = (raw != CONVERGED) * (1 - limit) * (1 - fail)
    ends = AT_CAP * limit + STOPPED * fail + SETTLED * (raw == SETTLED) * move
    flag = ca.if_else(raw == CONVERGED, CONVERGED, ends)
    if r > 0:
        near = move * (raw == RUNNING) * joins(nxt[:r], known, r, join_tol)
        flag = ca.if_else(near, JOINED, flag)
    return function(
        f"{prefix}_advance",
        [raw, k, cap, nxt, known],
        [flag, move],
        ["raw", "k", "cap", "next", "known"],
        ["flag", "move"],
    )


def choose_function(prefix: str, searches: bool) -> ca.Function:
    """``<prefix>_choose(index, have_prev, candidate, kept) -> (take, kept_next, lower_bound,
    gap, certified, done, search)``: the drivers' choice between starts (Python, the batch and
    C call it; written once). ``candidate`` = [ran, converged, solved, need_fallback, objective,
    bound] of start ``index`` (``ran`` 0: it joined a converged start or was skipped, and
    changes nothing; ``converged``: the loop's flag said so; ``solved``: the solver's own final
    test; ``bound``: its lower bound on the (7.6) optimum); ``kept`` the record of the answer
    kept so far (:data:`KEPT_START` before the first start). The first start's answer is kept
    (``take``) unless a later start converged (or passed its final test) to forces that need no
    fallback, of an objective below the kept one's score (:func:`keep_score`: basin keeping
    with a previous tick); the best bound of every start that ran certifies the kept answer
    (:func:`certify_function`), certified only when it is solved and needs no fallback.
    ``done``: no further start is to run: the kept answer needs the fallback (only the first
    start's can: an infeasible torque, where no start can do better), or it is certified (no
    start can be lower by more than the gap tolerance). ``search`` (only where ``searches``:
    the solver has a :class:`.BoxCertificate`): the certificate's search is to run on this
    answer, the first start's, converged in bounds and not certified; the drivers run it once
    and call ``choose`` again with its bound in ``bound`` and ``kept_next`` as ``kept`` (for
    the first start the same record, the best bound now the larger of the two)."""
    index, have = ca.SX.sym("index"), ca.SX.sym("have_prev")
    cand, kept = ca.SX.sym("candidate", 6), ca.SX.sym("kept", len(KEPT_START))
    ran, converged, final, need, objective, bound = (cand[i] for i in range(6))
    score, best, lower, best_solved, best_need = (kept[i] for i in range(len(KEPT_START)))
    first = index == 0
    solved = (converged != 0) + (final != 0) > 0
    take = ran * ca.if_else(first, 1, solved * (need == 0) * (objective < score))
    first_score = ca.if_else(need != 0, ca.inf, keep_score(objective, have))
    lower = ca.if_else(ran * (bound > lower), bound, lower)  # a NaN bound is ignored
    kept_next = ca.vertcat(
        ca.if_else(take, ca.if_else(first, first_score, objective), score),
        ca.if_else(take, objective, best),
        lower,
        ca.if_else(take, solved, best_solved),
        ca.if_else(take, need != 0, best_need),
    )
    low, gap, ok = certify_function(prefix)(kept_next[1], lower)
    certified = ok * kept_next[3] * (kept_next[4] == 0)
    done = (kept_next[4] != 0) + certified > 0
    # an answer that needs the fallback is done already (kept_next[4] is the first's need)
    search = searches * first * ran * converged * (1 - done)
    return function(
        f"{prefix}_choose",
        [index, have, cand, kept],
        [take, kept_next, low, gap, certified, done, search],
        ["index", "have_prev", "candidate", "kept"],
        ["take", "kept_next", "lower_bound", "gap", "certified", "done", "search"],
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
    count = ca.SX(0)  # a sum, not fmax: generated C calls libm for fmax
    for c in range(cols):
        y, valid = known[c * (r + 1) : c * (r + 1) + r], known[c * (r + 1) + r]
        d = x - y
        count += valid * (ca.dot(d, d) <= tol**2)
    return count > 0


def stepper(step: ca.Function, advance: ca.Function, size: int) -> ca.Function:
    """``iterate(aug, data, known, cap) -> next``: one step with the drivers' stopping rule
    (``advance``, :func:`advance_function`) folded in, on aug = [state, flag, k]: flag is
    :data:`RUNNING` until ``advance`` ends the start, and a stopped state is a fixed point,
    so ``cap + 1`` applications equal the drivers' loop with early exit (the batch's fold)."""
    aug, d = ca.SX.sym("aug", size + 2), ca.SX.sym("data", step.size1_in(1))
    known, cap = ca.SX.sym("known", advance.size1_in(4)), ca.SX.sym("cap")
    state, flag, k = aug[:size], aug[size], aug[size + 1]
    nxt, raw, _ = step(state, d)
    new_flag, move = advance(raw, k, cap, nxt, known)
    running = flag == RUNNING
    out = ca.vertcat(
        ca.if_else(running * move, nxt, state),
        ca.if_else(running, new_flag, flag),
        k + running * move,
    )
    return function(
        "iterate", [aug, d, known, cap], [out], ["aug", "data", "known", "cap"], ["next"]
    )


class Exported:
    """The protocol of an exportable solver, and its driver :meth:`run` (the exported C driver
    is the same loop around the same functions). Subclasses set ``model``, ``options`` and
    ``formulation_options`` (the option dataclasses they were built with), ``max_iter`` (the
    total iteration budget over all starts: the bounded worst case), ``starts`` and
    ``start_iter`` (the budget each start after the first adds, see :meth:`cap`),
    ``state_size``, ``data_size`` and the functions ``setup``,
    ``start(data, f_prev, have_prev, index) -> state``,
    ``step(state, data) -> (next, flag, ...)`` (flag 0 go on, 1 converged: ``state`` is the
    answer, 3 converged: ``next`` is the answer, 2 stop (``next`` not finite, or the method
    cannot go on, e.g. the active set's stall): ``state`` is judged as at the cap),
    ``finish(state, data) -> (f, need_fallback, solved, objective, lower_bound)``
    (``solved``: the solver's own final test, for solvers without an early convergence test;
    ``lower_bound``: a lower bound on the (7.6) optimum from this start's answer, -inf without
    one), ``advance`` and ``choose`` (:func:`advance_function`, :func:`choose_function`: the
    rules, which the loops here, in the batch and in C only apply; ``iterate`` is ``step`` with
    ``advance`` folded in, :func:`stepper`, which :meth:`run` and the batch call and C
    unfolds) and ``fallback``, the
    closest-torque forces (a :class:`.ClosestTorque`: its functions ``start``, ``step``,
    ``post`` and the loop :meth:`.ClosestTorque.run` around them, which the C driver repeats).

    The starts run one after the other, each until ``advance`` ends it: converged, stopped, at
    its cap, or within ``join_tol`` of a converged start's answer (:data:`JOIN_FRAC`: it is
    heading there; not judged). ``choose`` keeps the first start's answer unless a later start
    converged to in-bounds forces of a lower objective (:func:`keep_score`), certifies the kept
    answer by the best lower bound of the starts so far, and ends the search once it is
    certified (no start can be lower by more than the gap tolerance) or when the first start
    ends not primal feasible (an infeasible torque: then no start can be); then the fallback
    runs. Where ``choose`` says so (``search``), the certificate's search runs once on the first
    start's answer and ``choose`` is called again with its bound. Certified is reported only
    for a solved answer that needed no fallback."""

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
    advance: ca.Function
    iterate: ca.Function
    choose: ca.Function
    fallback: ClosestTorque
    #: the search that certifies the first start's answer (:mod:`.box_certificate`), or None
    certificate: BoxCertificate | None = None

    def _driver_functions(self, prefix: str) -> None:
        """Set ``advance``, ``iterate`` (``step`` with ``advance`` folded in: :func:`stepper`)
        and ``choose`` (after ``step``, ``state_size``, ``starts``, ``join_size`` and
        ``join_tol``)."""
        self.advance = advance_function(
            prefix, self.state_size, self.join_size, self.starts, self.join_tol
        )
        self.iterate = stepper(self.step, self.advance, self.state_size)
        self.choose = choose_function(prefix, self.certificate is not None)

    @cached_property
    def start_first(self) -> ca.Function:
        """``start`` at index 0, the C driver's first start (CasADi folds the index through
        it: on awiwi-index 377 SX operations against 796)."""
        return fixed(self.start, f"{self.start.name()}_first", index=0)

    @cached_property
    def advance_first(self) -> ca.Function:
        """``advance`` with no converged start to join (``known`` 0), the C driver's rule for
        the first start (30 SX operations against 215 on awiwi-index)."""
        return fixed(self.advance, f"{self.advance.name()}_first", known=0)

    def functions(self) -> list[ca.Function]:
        """The functions the C driver calls (``start`` and ``advance`` only where there are
        further starts)."""
        further = [self.start, self.advance] if self.starts > 1 else []
        return [
            self.setup,
            self.start_first,
            self.step,
            self.advance_first,
            *further,
            self.finish,
            self.choose,
            *self.fallback.functions(),
            *(self.certificate.functions() if self.certificate is not None else []),
        ]

    @cached_property
    def evaluators(self) -> dict[str, Evaluator]:
        """The functions :meth:`run` calls, on NumPy values (:class:`.Evaluator`)."""
        names = ("setup", "start", "iterate", "finish", "choose")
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
        r, k, f_best = self.join_size, 0, None
        kept = np.array(KEPT_START)
        low, gap, certified = -math.inf, math.inf, 0.0
        known = np.zeros((self.starts, r + 1))  # per start: [kernel coordinates; converged]
        for j in range(self.starts):
            state = ev["start"](data, f_prev, have, j)
            state, code, k = self._iterate(state, data, j, k, known.ravel())
            if code is None:  # joined a converged start's answer
                continue
            if code == SOLVED:
                known[j] = [*state[:r], 1.0]
            f, need_fallback, solved, objective, bound = ev["finish"](state, data)
            candidate = [1.0, code == SOLVED, solved, need_fallback, objective, bound]
            take, kept, low, gap, certified, done, search = ev["choose"](j, have, candidate, kept)
            if search:
                candidate[5] = self.certificate.run(f, data)[0]  # type: ignore[union-attr]
                take, kept, low, gap, certified, done, _ = ev["choose"](j, have, candidate, kept)
            if take:
                f_best = f
            if done:
                break
        assert f_best is not None
        code = SOLVED if kept[3] else ITERATION_LIMIT
        f, code = self._conclude(data, f_best, code, bool(kept[4]), f_safe)
        if kept[4] or code not in (SOLVED, ITERATION_LIMIT):  # not the start's answer
            low, gap, certified = -math.inf, math.inf, 0.0
        return Answer(f, code, k, low, gap, bool(certified))

    def _iterate(
        self, state: np.ndarray, data: np.ndarray, j: int, k: int, known: np.ndarray
    ) -> tuple[np.ndarray, int | None, int]:
        """Start ``j`` from ``state`` until ``advance`` ends it (the total count ``k`` goes on
        over the starts), one ``iterate`` call (``step`` and ``advance``) per iteration: (its
        last iterate, SOLVED or ITERATION_LIMIT, or None when it joined a converged start's
        answer in ``known``, k)."""
        iterate, cap, size = self.evaluators["iterate"], self.cap(j), self.state_size
        aug = np.concatenate([state, [RUNNING, k]])
        while aug[size] == RUNNING:
            aug = iterate(aug, data, known, cap)
        return aug[:size], OUTCOME[int(aug[size])], int(aug[size + 1])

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
    "AT_CAP",
    "CONVERGED",
    "FLAG_NAMES",
    "INFEASIBLE",
    "INVALID_INPUT",
    "ITERATION_LIMIT",
    "JOINED",
    "JOIN_FRAC",
    "KEEP_ABS",
    "KEEP_REL",
    "KEPT_START",
    "NUMERICAL_FAILURE",
    "OUTCOME",
    "RUNNING",
    "SETTLED",
    "SOLVED",
    "STATUS_CODES",
    "STOPPED",
    "Answer",
    "Exported",
    "advance_function",
    "batch_arrays",
    "certify_function",
    "choose_function",
    "joins",
    "keep_score",
    "stepper",
]
