"""The driver protocol of the exported solvers (:mod:`forcedist.exported.driver`) on scripted
solvers: each start's iterates, flags and final values are given, so every rule of
:meth:`Exported.run` (statuses, the iteration caps, which start's answer is kept, joining, the
fallback, the safe forces) is checked on its own, through the generated rules
(:func:`advance_function`, :func:`choose_function`) that the batch's :func:`stepper` and the C
driver call too. The tuned constants are pinned by value."""

from __future__ import annotations

from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from forcedist.backend import Evaluator
from forcedist.exported.driver import (
    INFEASIBLE,
    INVALID_INPUT,
    ITERATION_LIMIT,
    JOIN_FRAC,
    KEEP_ABS,
    KEEP_REL,
    KEPT_START,
    NUMERICAL_FAILURE,
    SOLVED,
    STATUS_CODES,
    Exported,
    advance_function,
    batch_arrays,
    choose_function,
    joins,
    keep_score,
    stepper,
)
from forcedist.models import get_model
from forcedist.problem import Request, Status
from forcedist.solve import make_solver

F_SAFE = np.array([7.0, 7.0])
DATA = np.array([0.25])  #: the request data of the scripted solver, passed to every function


class Scripted(Exported):
    """Start j walks the kernel coordinates ``paths[j]`` (one step each; ``flags[j]`` the step
    flags, 0 when not given) and ends with ``ends[j]`` = (f, need_fallback, solved, objective)
    and the lower bound ``bounds[j]`` (-inf when not given);
    the fallback answers ``fallback_answer`` = (f, infeasible, failed). The script is a CasADi
    ``step`` on the state [x, j, i], so the driver runs the real ``iterate`` (:func:`stepper`
    with the generated ``advance``) and ``choose``; the other functions are Python."""

    def __init__(self, paths, flags=None, ends=None, *, max_iter=100, start_iter=10, valid=True):
        self.model = SimpleNamespace(m=2, f_min=np.zeros(2), f_max=np.full(2, 10.0))
        self.paths, self.flags = paths, flags or {}
        self.ends = ends or {}
        self.starts, self.max_iter, self.start_iter = len(paths), max_iter, start_iter
        self.join_size, self.join_tol = 1, 0.5
        self.valid, self.started, self.finished = valid, [], []
        self.bounds: dict[int, float] = {}
        self.state_size = 3
        self.fallback_answer = (np.array([1.0, 2.0]), 0.0, 0.0)
        self.fallback_runs = 0
        self.fallback = SimpleNamespace(run=self._fallback, functions=lambda: ["fb"])

    def run(self, tau, K_des, q, f_prev):
        """The script as it is now (tests change paths and flags between runs)."""
        self.step = self._script()
        self._driver_functions("t")
        self.evaluators = {  # the scripted functions in place of CasADi's
            "setup": self.setup,
            "start": self.start,
            "iterate": Evaluator(self.iterate),
            "finish": self.finish,
            "choose": Evaluator(self.choose),
        }
        return super().run(tau, K_des, q, f_prev)

    def _script(self) -> ca.Function:
        """step([x, j, i], data) -> ([paths[j][i + 1] (the last entry past the end), j, i + 1],
        flags[j][i] (0 past the end), 0)."""
        state, data = ca.SX.sym("state", 3), ca.SX.sym("data", 1)
        x_next, flag = ca.SX(0), ca.SX(0)
        for j, path in enumerate(self.paths):
            at_j = state[1] == j
            x_j = ca.SX(path[-1])
            for i in range(len(path) - 1):
                x_j += (state[2] == i) * (path[i + 1] - path[-1])
            flags = self.flags.get(j, [])
            flag += at_j * sum((state[2] == i) * v for i, v in enumerate(flags))
            x_next += at_j * x_j
        nxt = ca.vertcat(x_next, state[1], state[2] + 1)
        return ca.Function("step", [state, data], [nxt, flag, 0])

    def setup(self, tau, K, q, f_prev, have):
        self.inputs = (tau, K, q, f_prev)
        self.have = have
        return DATA, self.valid, F_SAFE

    def start(self, data, f_prev, have, j):
        assert data is DATA
        self.start_inputs = (f_prev, have)
        self.started.append(j)
        return np.array([self.paths[j][0], j, 0.0])

    def finish(self, state, data):
        assert data is DATA
        j = int(state[1])
        self.finished.append((j, float(state[0])))
        return (*self.ends.get(j, (np.array([5.0, 5.0]), 0, 0, 1.0)), self.bounds.get(j, -np.inf))

    def _fallback(self, data):
        assert data is DATA
        self.fallback_runs += 1
        return self.fallback_answer


def answer(solver, f_prev=None):
    return solver.run(np.zeros(1), np.eye(1), np.zeros(1), f_prev)


def run(solver, f_prev=None):
    """(forces, status code, iterations)."""
    return answer(solver, f_prev)[:3]


def forces(value: float) -> np.ndarray:
    return np.array([value, value])


def test_the_tuned_constants_and_the_status_codes():
    assert (KEEP_REL, KEEP_ABS, JOIN_FRAC) == (1e-4, 1e-8, 0.01)
    codes = (SOLVED, INFEASIBLE, ITERATION_LIMIT, NUMERICAL_FAILURE, INVALID_INPUT)
    assert codes == (0, 1, 2, 3, 4)
    assert STATUS_CODES == (
        Status.SOLVED,
        Status.INFEASIBLE_TORQUE,
        Status.ITERATION_LIMIT,
        Status.NUMERICAL_FAILURE,
        Status.INVALID_INPUT,
    )


def test_keep_score():
    assert keep_score(2.0, 0.0) == 2.0
    assert keep_score(2.0, 1.0) == pytest.approx(2.0 - 2e-4 - 1e-8, rel=1e-15)
    assert keep_score(-2.0, 1.0) == pytest.approx(-2.0 - 2e-4 - 1e-8, rel=1e-15)


def test_invalid_input_returns_the_safe_forces_and_runs_nothing():
    s = Scripted([[0.0]], valid=False)
    f, code, k = run(s)
    assert code == INVALID_INPUT and k == 0 and s.started == []
    np.testing.assert_array_equal(f, F_SAFE)


def test_a_start_that_converges():
    """Flag 1: the current state is the answer; flag 3: the next one is (and counts)."""
    s = Scripted([[0.0, 1.0, 2.0, 3.0]], {0: [0, 0, 1]}, {0: (forces(4.0), 0, 0, 0.5)})
    f, code, k = run(s)
    assert (code, k, s.finished) == (SOLVED, 2, [(0, 2.0)])
    np.testing.assert_array_equal(f, forces(4.0))
    s = Scripted([[0.0, 1.0, 2.0, 3.0]], {0: [0, 3]})
    assert run(s)[1:] == (SOLVED, 2) and s.finished == [(0, 2.0)]


def test_the_iteration_cap_and_the_solvers_own_final_test():
    """A start that never converges stops at the cap: iteration_limit, or solved when the
    solver's own final test passes; a stop (flag 2) is judged the same way, where it is."""
    s = Scripted([list(range(50))], max_iter=5)
    assert run(s)[1:] == (ITERATION_LIMIT, 5) and s.finished == [(0, 5.0)]
    s = Scripted([list(range(50))], ends={0: (forces(4.0), 0, 1, 0.5)}, max_iter=5)
    assert run(s)[1:] == (SOLVED, 5)
    s = Scripted([list(range(50))], {0: [0, 0, 2]}, max_iter=5)
    assert run(s)[1:] == (ITERATION_LIMIT, 2) and s.finished == [(0, 2.0)]
    s = Scripted([list(range(50))], {0: [0, 0, 1]}, max_iter=2)
    assert run(s)[1:] == (SOLVED, 2)


def test_the_caps_of_the_starts():
    """Start j stops at max_iter - (starts - 1 - j) start_iter: each further start adds its
    budget, the last one ends at max_iter."""
    s = Scripted([list(range(100))] * 3, max_iter=50, start_iter=10)
    assert [s.cap(j) for j in range(3)] == [30, 40, 50]
    s.ends = {j: (forces(4.0), 0, 0, 1.0) for j in range(3)}
    assert run(s)[1:] == (ITERATION_LIMIT, 50)
    assert [j for j, _ in s.finished] == [0, 1, 2]


def two_starts(J0, J1, code1=1, need1=0, have=None):
    """Two converging starts (the second by flag ``code1``: 1 converged, 0 never) ending at
    objectives J0 and J1."""
    s = Scripted(
        [[0.0, 1.0], [50.0, 51.0, 52.0]],
        {0: [1], 1: [0, code1]},
        {0: (forces(1.0), 0, 0, J0), 1: (forces(2.0), need1, 0, J1)},
        max_iter=20,
        start_iter=2,
    )
    return s, run(s, None if have is None else np.zeros(2))


def test_a_lower_later_start_replaces_the_first():
    s, (f, code, _) = two_starts(1.0, 0.5)
    assert code == SOLVED and s.started == [0, 1]
    np.testing.assert_array_equal(f, forces(2.0))
    _, (f, _, _) = two_starts(1.0, 1.0)  # not lower: the first stays
    np.testing.assert_array_equal(f, forces(1.0))


@pytest.mark.parametrize(("gain", "moves"), [(0.9e-4, False), (1.1e-4, True)])
def test_with_a_previous_tick_only_a_clearly_lower_start_replaces_the_first(gain, moves):
    """Basin keeping: with a previous tick, a further start must be lower by KEEP_REL J +
    KEEP_ABS = 1e-4 J + 1e-8 (pinned by value); without one, by anything."""
    J0 = 1.0
    J1 = J0 - gain * J0 - KEEP_ABS
    _, (f, _, _) = two_starts(J0, J1, have=True)
    np.testing.assert_array_equal(f, forces(2.0 if moves else 1.0))
    _, (f, _, _) = two_starts(J0, J1)
    np.testing.assert_array_equal(f, forces(2.0))


def test_a_later_start_must_converge_to_feasible_forces():
    """A lower start that did not converge, or converged to forces that are not primal
    feasible (need_fallback), is never chosen: the first start's answer stands."""
    for code1, need1 in ((0, 0), (1, 1)):
        s, (f, code, _) = two_starts(1.0, 0.1, code1=code1, need1=need1)
        assert code == SOLVED and s.fallback_runs == 0
        np.testing.assert_array_equal(f, forces(1.0))


def test_further_starts_are_skipped_once_the_answer_is_certified():
    """A first answer whose bound is within the gap tolerance (max(1e-6 J, 1e-9)) ends the
    search, certified, with its bound and gap; one just outside it does not (the second start
    runs, and its lower answer is reported with the best bound of the two)."""
    for J0, bound, started in (
        (1.0, 1.0 - 0.9e-6, [0]),
        (1.0, 1.0 - 1.1e-6, [0, 1]),
        (1e-9, 0.0, [0]),
        (2e-9, 0.0, [0, 1]),
    ):
        s = Scripted(
            [[0.0, 1.0], [50.0, 51.0]],
            {0: [1], 1: [1]},
            {0: (forces(1.0), 0, 0, J0), 1: (forces(2.0), 0, 0, J0 / 2)},
            max_iter=20,
            start_iter=2,
        )
        s.bounds = {0: bound}
        a = answer(s)
        assert s.started == started and a.code == SOLVED
        if started == [0]:
            np.testing.assert_array_equal(a.f, forces(1.0))
            assert a.certified and a.lower_bound == bound and a.gap == J0 - bound
        else:  # the lower second answer, J0 / 2, is below the first's bound: the bound clips
            np.testing.assert_array_equal(a.f, forces(2.0))
            assert a.lower_bound == min(bound, J0 / 2) and a.gap == J0 / 2 - a.lower_bound


def test_a_later_start_can_certify_the_kept_answer():
    """The bound of any start holds for the problem: a second start's bound certifies the
    first start's answer (kept: not lower), and the third start is skipped."""
    s = Scripted(
        [[0.0, 1.0], [50.0, 51.0], [90.0, 91.0]],
        {0: [1], 1: [1], 2: [1]},
        {0: (forces(1.0), 0, 0, 1.0), 1: (forces(2.0), 0, 0, 1.5), 2: (forces(3.0), 0, 0, 0.1)},
        max_iter=20,
        start_iter=2,
    )
    s.bounds = {1: 1.0}
    a = answer(s)
    assert s.started == [0, 1] and a.certified and (a.lower_bound, a.gap) == (1.0, 0.0)
    np.testing.assert_array_equal(a.f, forces(1.0))


def test_no_certificate_without_the_starts_answer():
    """An answer that is not solved (the cap) is not certified, though its bound is reported;
    the fallback's answer (an infeasible torque) and invalid input carry no bound."""
    s = Scripted([list(range(50))], ends={0: (forces(4.0), 0, 0, 0.5)}, max_iter=5)
    s.bounds = {0: 0.5}
    a = answer(s)
    assert a.code == ITERATION_LIMIT and not a.certified and (a.lower_bound, a.gap) == (0.5, 0)
    s = Scripted([[0.0, 1.0]], {0: [1]}, {0: (forces(3.0), 1, 0, 0.1)})
    s.bounds = {0: 0.1}
    s.fallback_answer = (np.array([1.0, 2.0]), 1.0, 0.0)
    a = answer(s)
    assert a.code == INFEASIBLE and not a.certified and a.lower_bound == -np.inf
    a = answer(Scripted([[0.0]], valid=False))
    assert a.code == INVALID_INPUT and not a.certified and a.gap == np.inf


def test_a_start_that_comes_near_a_converged_one_joins_it():
    """Within join_tol of the first (converged) start's answer: stopped and never judged, its
    steps counted; a start that stays farther away runs on."""
    s = Scripted(
        [[0.0, 1.0], [9.0, 5.0, 1.4]],
        {0: [0, 1], 1: [0, 0, 1]},
        {0: (forces(1.0), 0, 0, 1.0), 1: (forces(2.0), 0, 0, 0.1)},
        max_iter=50,
        start_iter=10,
    )
    f, code, k = run(s)
    assert (code, k) == (SOLVED, 3) and [j for j, _ in s.finished] == [0]
    np.testing.assert_array_equal(f, forces(1.0))
    s.paths[1] = [9.0, 5.0, 1.6]
    s.finished = []
    f, code, k = run(s)
    assert k == 3 and s.finished == [(0, 1.0), (1, 1.6)]
    np.testing.assert_array_equal(f, forces(2.0))


def test_joining_is_within_the_tolerance_inclusive_and_ends_only_that_start():
    """A start at exactly join_tol from a converged one joins it; the next start still runs
    (and is kept when lower)."""
    s = Scripted(
        [[0.0, 1.0], [9.0, 1.5], [20.0, 30.0]],
        {0: [0, 1], 2: [0, 1]},
        {0: (forces(1.0), 0, 0, 1.0), 1: (forces(2.0), 0, 0, 0.1), 2: (forces(3.0), 0, 0, 0.5)},
        max_iter=50,
        start_iter=10,
    )
    f, code, k = run(s)
    assert [j for j, _ in s.finished] == [0, 2] and s.started == [0, 1, 2]
    assert (code, k) == (SOLVED, 3)
    np.testing.assert_array_equal(f, forces(3.0))


def test_an_unconverged_start_is_no_join_target():
    s = Scripted([[0.0] * 30, [0.0] * 30], max_iter=20, start_iter=5)
    run(s)
    assert [j for j, _ in s.finished] == [0, 1]


def test_the_fallback_when_the_first_start_is_not_primal_feasible():
    """need_fallback on the first start: no further start; the fallback's forces, with its
    verdict: infeasible torque, a failure (the safe forces), or else iteration_limit in place
    of a claimed solved (the iterate was not an answer)."""
    ends = {0: (forces(3.0), 1, 0, 0.1)}
    s = Scripted([[0.0, 1.0], [5.0]], {0: [1]}, ends)
    s.fallback_answer = (np.array([1.0, 2.0]), 1.0, 0.0)
    f, code, _ = run(s)
    assert code == INFEASIBLE and s.started == [0] and s.fallback_runs == 1
    np.testing.assert_array_equal(f, [1.0, 2.0])
    s.fallback_answer = (np.array([1.0, 2.0]), 0.0, 1.0)
    f, code, _ = run(s)
    assert code == NUMERICAL_FAILURE
    np.testing.assert_array_equal(f, F_SAFE)
    s.fallback_answer = (np.array([1.0, 2.0]), 0.0, 0.0)
    assert run(s)[1] == ITERATION_LIMIT
    s.flags = {}
    s.max_iter = 3
    assert run(s)[1] == ITERATION_LIMIT


def test_forces_out_of_bounds_are_replaced_by_the_safe_forces():
    for bad in ([-1e-12, 5.0], [5.0, 10.0 + 1e-9], [np.nan, 5.0]):
        s = Scripted([[0.0, 1.0]], {0: [1]}, {0: (np.array(bad), 0, 0, 0.1)})
        f, code, _ = run(s)
        assert code == NUMERICAL_FAILURE
        np.testing.assert_array_equal(f, F_SAFE)
    s = Scripted([[0.0, 1.0]], {0: [1]}, {0: (np.array([0.0, 10.0]), 0, 0, 0.1)})
    f, code, _ = run(s)
    assert code == SOLVED
    np.testing.assert_array_equal(f, [0.0, 10.0])


def test_the_inputs_and_the_previous_tick_are_passed_on():
    """setup gets tau, K_des column by column (as the C driver stores it), q and the previous
    tick (zeros and have = 0 without one); every start gets the same."""
    s = Scripted([[0.0, 1.0]], {0: [1]})
    tau, K, q = np.array([0.5, -0.5]), np.array([[1.0, 2.0], [3.0, 4.0]]), np.array([0.1, 0.2])
    s.run(tau, K, q, None)
    assert s.have == 0.0
    (t, k, qq, prev), (start_prev, start_have) = s.inputs, s.start_inputs
    assert t is tau and qq is q and k.tolist() == [1.0, 3.0, 2.0, 4.0]
    assert prev.tolist() == [0.0, 0.0] and start_prev.tolist() == [0.0, 0.0] and start_have == 0
    tick = np.array([3.0, 4.0])
    s.run(tau, K, q, tick)
    assert s.have == 1.0 and s.inputs[3] is tick and s.start_inputs == (tick, 1.0)


def test_the_safe_forces_are_a_copy():
    """The forces returned on a failure are the safe forces' values, not the setup's array."""
    s = Scripted([[0.0, 1.0]], {0: [1]}, {0: (np.array([-1.0, 5.0]), 0, 0, 0.1)})
    f, code, _ = run(s)
    assert code == NUMERICAL_FAILURE and not np.shares_memory(f, F_SAFE)


@pytest.mark.parametrize("starts", [1, 2])
def test_functions_lists_the_c_drivers_calls(starts):
    """The first start's functions always, the general ones only where further starts run."""
    s = Scripted([[0.0]] * starts)
    s.fallback = SimpleNamespace(functions=lambda: ["fb"])
    s.setup, s.start, s.step, s.finish = "setup", "start", "step", "finish"  # type: ignore
    s.advance, s.choose = "advance", "choose"  # type: ignore
    s.start_first, s.advance_first = "start_first", "advance_first"  # type: ignore
    further = ["start", "advance"] if starts > 1 else []
    assert s.functions() == [
        "setup",
        "start_first",
        "step",
        "advance_first",
        *further,
        "finish",
        "choose",
        "fb",
    ]


def test_the_first_starts_functions_are_the_general_ones_at_index_0():
    """``start_first`` and ``advance_first`` give what ``start`` at index 0 and ``advance``
    with no converged start give, on random inputs (awiwi-index, every raw flag), and are
    smaller."""
    fns = make_solver("realtime", get_model("awiwi-index")).impl.functions
    rng = np.random.default_rng(4)
    for _ in range(5):
        args = [rng.normal(size=fns.start.size1_in(i)) for i in range(3)]
        args[2] = float(rng.integers(0, 2))  # have_prev
        np.testing.assert_array_equal(fns.start_first(*args), fns.start(*args, 0))
    known = np.zeros(fns.advance.size1_in(4))
    for raw in range(4):
        for k, cap in ((0, 5), (5, 5)):
            nxt = rng.normal(size=fns.state_size)
            first = fns.advance_first(raw, k, cap, nxt)
            assert [float(a) for a in first] == [
                float(a) for a in fns.advance(raw, k, cap, nxt, known)
            ]
    assert fns.start_first.n_instructions() < fns.start.n_instructions() / 2
    assert fns.advance_first.n_instructions() < fns.advance.n_instructions() / 2


def test_joins():
    x = ca.SX.sym("x", 2)
    known = ca.SX.sym("known", 6)
    f = ca.Function("j", [x, known], [joins(x, known, 2, 0.5)])
    near, far = [0.3, 0.4], [0.3, 0.41]  # at distance 0.5 exactly, and beyond
    assert float(f([0, 0], [*near, 1, 9, 9, 1])) == 1.0
    assert float(f([0, 0], [9, 9, 1, *near, 1])) == 1.0
    assert float(f([0, 0], [*far, 1, 9, 9, 1])) == 0.0
    assert float(f([0, 0], [*near, 0, 9, 9, 1])) == 0.0  # an invalid column is ignored


def test_stepper_is_the_drivers_stopping_rule():
    """[state, flag, k] after one application, for each raw flag of the step (the data's first
    entry), with the cap at k = 3 and one known converged start at x = 10."""
    s, d = ca.SX.sym("s", 2), ca.SX.sym("d", 1)
    step = ca.Function("step", [s, d], [s + 1, d[0], 0])
    it = stepper(step, advance_function("t", 2, 1, 1, 0.5), size=2)
    far = [100.0, 1.0]

    def apply(state, flag, k, raw, known=far):
        return np.asarray(it([*state, flag, k], [raw], known, 3)).ravel().tolist()

    assert apply([0, 0], 0, 0, 0) == [1, 1, 0, 1]  # runs on
    assert apply([0, 0], 0, 0, 1) == [0, 0, 1, 0]  # converged: the state is the answer
    assert apply([0, 0], 0, 0, 3) == [1, 1, 3, 1]  # converged: the next one is
    assert apply([0, 0], 0, 0, 2) == [0, 0, 2, 0]  # failed
    assert apply([0, 0], 0, 3, 0) == [0, 0, 4, 3]  # the cap
    assert apply([0, 0], 0, 3, 1) == [0, 0, 1, 3]  # converged at the cap
    assert apply([0, 0], 0, 3, 2) == [0, 0, 4, 3]
    assert apply([9.2, 0], 0, 0, 0, [10.0, 1.0]) == [10.2, 1, 5, 1]  # joined
    assert apply([9.2, 0], 0, 0, 0, [10.0, 0.0]) == [10.2, 1, 0, 1]  # not a converged one
    assert apply([8.0, 0], 0, 0, 0, [10.0, 1.0]) == [9, 1, 0, 1]
    assert apply([9.2, 0], 0, 0, 3, [10.0, 1.0]) == [10.2, 1, 3, 1]  # settled, not joined
    assert apply([0, 0], 0, 3, 3) == [0, 0, 4, 3]  # the cap before a late convergence
    for flag in (1, 2, 3, 4, 5):  # a stopped state is a fixed point
        assert apply([0, 0], flag, 1, 0) == [0, 0, flag, 1]
    assert (it.name(), it.name_in(), it.name_out()) == (
        "iterate",
        ["aug", "data", "known", "cap"],
        ["next"],
    )


def test_stepper_takes_the_steps_data():
    """The data input has the step's size (here 2: the raw flag and an offset)."""
    s, d = ca.SX.sym("s", 1), ca.SX.sym("d", 2)
    step = ca.Function("step", [s, d], [s + d[1], d[0], 0])
    it = stepper(step, advance_function("t", 1, 1, 1, 0.0), size=1)
    assert it.size1_in(1) == 2
    out = np.asarray(it([1.0, 0, 0], [0, 2.5], [0.0, 0.0], 5)).ravel().tolist()
    assert out == [3.5, 0, 1]


def _choose(index, candidate, kept=KEPT_START, have=0.0, searches=False):
    """(take, kept_next, lower_bound, gap, certified, done) as floats and a list, and
    ``search`` last where ``searches`` (the solver has a certificate's search)."""
    out = choose_function("t", searches)(index, have, candidate, kept)
    take, kept_next, *rest = (np.asarray(o).ravel().tolist() for o in out)
    return (take[0], kept_next, *(v[0] for v in rest[: 5 if searches else 4]))


def test_choose_is_the_drivers_choice():
    """The rule the loop, the batch and C apply, on its own: candidate = [ran, converged,
    solved, need_fallback, objective, bound], kept = [score, objective, bound, solved,
    need_fallback]."""
    inf = np.inf
    # the first start is always kept; its bound certifies it (gap 0.5: not within tolerance)
    assert _choose(0, [1, 1, 0, 0, 2.0, 1.5]) == (1, [2.0, 2.0, 1.5, 1, 0], 1.5, 0.5, 0, 0)
    # ... and within the tolerance (1e-6 J) it is certified, and the search is done
    assert _choose(0, [1, 1, 0, 0, 2.0, 2.0 - 1e-6])[4:] == (1, 1)
    # the solver's own final test counts as converged; a start at its cap is kept, not solved
    assert _choose(0, [1, 0, 1, 0, 2.0, 2.0])[1][3] == 1
    assert _choose(0, [1, 0, 0, 0, 2.0, 2.0])[1:] == ([2.0, 2.0, 2.0, 0, 0], 2.0, 0.0, 0, 0)
    # a first start that needs the fallback: kept (score inf), done, not certified
    assert _choose(0, [1, 1, 0, 1, 0.1, 0.1]) == (1, [inf, 0.1, 0.1, 1, 1], 0.1, 0.0, 0, 1)
    kept = [2.0, 2.0, 1.5, 1, 0]
    # a later start replaces the kept one only converged, without fallback, and lower
    take, kept_next, *certificate = _choose(1, [1, 1, 0, 0, 1.75, 1.0], kept)
    assert (take, kept_next, certificate) == (1, [1.75, 1.75, 1.5, 1, 0], [1.5, 0.25, 0, 0])
    for cand in ([1, 0, 0, 0, 1.9, 1.0], [1, 1, 0, 1, 1.9, 1.0], [1, 1, 0, 0, 2.0, 1.0]):
        assert _choose(1, cand, kept)[:2] == (0, kept)
    # a start that did not run (joined, skipped) changes nothing, its bound included
    assert _choose(1, [0, 1, 0, 0, 0.1, 1.99], kept)[:2] == (0, kept)
    # a later start's bound certifies the kept answer
    assert _choose(1, [1, 1, 0, 0, 3.0, 2.0], kept) == (0, [2.0, 2.0, 2.0, 1, 0], 2.0, 0.0, 1, 1)
    # the kept answer needing the fallback stays done for the later starts (the batch)
    assert _choose(1, [0, 0, 0, 0, 0.0, 0.0], [inf, 0.1, 0.1, 1, 1])[5] == 1
    # with a previous tick the first start's score is its keep_score
    assert _choose(0, [1, 1, 0, 0, 2.0, 0.0], have=1.0)[1][0] == pytest.approx(
        keep_score(2.0, 1.0), rel=1e-15
    )


def test_choose_says_when_the_search_runs():
    """The certificate search's trigger, written once in ``choose``: only where the solver has
    a search, on the first start's answer that ran, converged and needs no fallback, and that
    its own bound does not certify; called again with the search's bound, the record is the
    first call's with the larger of the two bounds."""
    first = [1, 1, 0, 0, 2.0, 1.5]
    assert _choose(0, first, searches=True)[6] == 1
    assert choose_function("t", False)(0, 0.0, first, KEPT_START)[6] == 0
    kept = [2.0, 2.0, 1.5, 1, 0]
    for index, cand in (
        (1, [1, 1, 0, 0, 1.75, 1.0]),  # a later start
        (0, [0, 1, 0, 0, 2.0, 1.5]),  # did not run
        (0, [1, 0, 1, 0, 2.0, 1.5]),  # passed its final test, did not converge
        (0, [1, 1, 0, 1, 2.0, 1.5]),  # needs the fallback
        (0, [1, 1, 0, 0, 2.0, 2.0 - 1e-6]),  # certified by its own bound
    ):
        assert _choose(index, cand, kept if index else KEPT_START, searches=True)[6] == 0
    record = _choose(0, first, searches=True)[1]
    assert record == kept
    # the second call: the search's bound, higher or lower than the start's own
    assert _choose(0, [1, 1, 0, 0, 2.0, 1.9], record, searches=True)[:4] == (
        1,
        [2.0, 2.0, 1.9, 1, 0],
        1.9,
        pytest.approx(0.1),
    )
    assert _choose(0, [1, 1, 0, 0, 2.0, 1.0], record, searches=True)[1] == kept
    assert _choose(0, [1, 1, 0, 0, 2.0, 2.0], record, searches=True)[4:] == (1, 1, 0)


def test_batch_arrays_fill_in_the_nominal_joint_position():
    model = get_model("awiwi-thumb")
    n = model.n
    q = np.full(n, 0.2)
    reqs = [Request(np.ones(n), 2 * np.eye(n)), Request(np.zeros(n), np.eye(n), q=q)]
    tau, K, Q = batch_arrays(model, [r.validated(n) for r in reqs])
    assert tau.shape == (2, n) and K.shape == (2, n, n) and Q.shape == (2, n)
    np.testing.assert_array_equal(Q[0], model.q_nominal)
    np.testing.assert_array_equal(Q[1], q)
    np.testing.assert_array_equal(K[0], 2 * np.eye(n))
    np.testing.assert_array_equal(tau[0], np.ones(n))
