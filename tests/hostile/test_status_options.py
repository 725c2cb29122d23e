"""Honest statuses and options validated when the solver is made (issue 10, item 3)."""

import numpy as np
import pytest

from forcedist import make_solver
from forcedist.errors import UsageError
from forcedist.problem import ACCEPT_TOL, Status
from forcedist.sampling import random_requests


@pytest.fixture(scope="module")
def requests(index):
    return random_requests(index, 40, seed=5)


@pytest.mark.parametrize(
    ("name", "formulation", "options"),
    [
        ("gradient", "7.7", {}),
        ("ipopt", "7.7", {}),
        ("ipopt", "7.5", {}),
        ("ipopt", "7.5", {"beta2": "1"}),
        ("realtime", "7.6", {}),
        ("sqp-daqp", "7.6", {}),
    ],
)
def test_solved_only_when_the_judge_accepts(index, requests, name, formulation, options):
    """Every answer labelled solved meets the torque and the bounds; every converged answer
    that misses them is approximate, with the miss in its error. (7.7)'s soft bounds and
    (7.5)'s soft torque give approximate answers on these requests; (7.6)'s hard ones never."""
    solver = make_solver(name, index, formulation, options)
    results = [solver.run(r) for r in requests]
    for r in results:
        if r.status == Status.SOLVED:
            assert r.metrics.tau_error <= ACCEPT_TOL and r.metrics.bound_violation <= ACCEPT_TOL
        if r.status == Status.APPROXIMATE:
            assert max(r.metrics.tau_error, r.metrics.bound_violation) > ACCEPT_TOL
            assert r.error.startswith("converged, but the forces miss the contract")
            assert r.info["solver_status"] == "solved"
    approximate = sum(r.status == Status.APPROXIMATE for r in results)
    if formulation == "7.6":
        assert approximate == 0
    else:
        assert approximate > 0  # the cases the issue found: labelled solved before


@pytest.mark.parametrize(
    ("name", "formulation", "options", "message"),
    [
        ("ipopt", "7.6", {"weight": "[[1, 2], [3, 4]]"}, "option 'weight': must be 4 x 4"),
        ("ipopt", "7.6", {"weight": '[[1, "a"]]'}, "option 'weight': must be a 1 x 2 matrix"),
        ("ipopt", "7.6", {"weight": "[[NaN, 1]]"}, "option 'weight': must be finite"),
        (
            "ipopt",
            "7.6",
            {"weight": "[[-1, 1], [1, 1]]"},
            "option 'weight': must be a matrix of numbers >= 0",
        ),
        ("ipopt", "7.6", {"weight": "[1, 2]"}, "option 'weight' must be a matrix"),
        ("ipopt", "7.6", {"weight": "7"}, "option 'weight' must be a matrix"),
        (
            "ipopt",
            "7.6",
            {"linear_solver": "ma27"},
            "option 'linear_solver': IPOPT cannot use 'ma27'",
        ),
        (
            "ipopt",
            "7.6",
            {"linear_solver": "mumps; rm -rf"},
            "option 'linear_solver' must be a name",
        ),
        ("ipopt", "7.6", {"tol": "NaN"}, "option 'tol': must be finite"),
        ("ipopt", "7.6", {"tol": "0"}, "invalid option: max_iter must be >= 0 and tol > 0"),
        ("ipopt", "7.6", {"max_iter": "1e400"}, "option 'max_iter': must be finite"),
        ("ipopt", "7.6", {"max_iter": "2.5"}, "option 'max_iter' must be a int"),
        ("ipopt", "7.6", {"max_iter": "true"}, "option 'max_iter' must be a int"),
        ("ipopt", "7.5", {"beta2": "-1000"}, "option 'beta2': must be >= 0"),
        ("ipopt", "7.5", {"beta1": "1e13"}, "option 'beta1': must have magnitude <= 1e+12"),
        ("gradient", "7.7", {"iterations": "-5"}, "invalid option: iterations must be from 1 to"),
        ("c:gradient", "7.7", {"iterations": "-5"}, "invalid option: iterations must be from 1 to"),
        ("gradient", "7.7", {"step": "-1"}, "invalid option: step and gtol must be > 0"),
        ("gradient", "7.7", {"gamma2": "-1"}, "option 'gamma2': must be >= 0"),
        ("gradient", "7.7", {"record": "1"}, "option 'record' must be true or false"),
        ("gradient", "7.7", {"variant": "[1]"}, "option 'variant' must be one of"),
        ("realtime", "7.6", {"max_iter": "0"}, "invalid option: max_iter must be from 1 to"),
        ("realtime", "7.6", {"start_iter": "0"}, "invalid option: start_iter must be from 1 to"),
        ("realtime", "7.6", {"multistart": "2"}, "option 'multistart' must be true or false"),
        ("realtime", "7.6", {"boxes": "-1"}, "invalid option: boxes must be from 0 to 4096"),
        ("c:realtime", "7.6", {"boxes": "5000"}, "invalid option: boxes must be from 0 to 4096"),
    ],
)
def test_bad_options_are_refused_at_make_time(index, name, formulation, options, message):
    with pytest.raises(UsageError) as err:
        make_solver(name, index, formulation, options)
    assert str(err.value).startswith(message), str(err.value)


def test_weights_of_the_right_shape_are_used(index, requests):
    W = np.ones((4, 4))
    W[0, 0] = 2.0
    solver = make_solver("ipopt", index, "7.6", {"weight": str(W.tolist())})
    r = solver.run(requests[0])
    assert r.status == Status.SOLVED
    np.testing.assert_array_equal(solver.formulation_options.weight_matrix(4), W)
