"""Batched sweeps: many independent requests through one solver call.

:class:`BatchSolver` wraps a :class:`~forcedist.solve.BoundSolver`. When the solver class has the
optional method ``solve_batch(requests) -> (F (B x m), list[Status])`` (``gradient-jax``: a
``jax.vmap`` of the jitted Algorithm 2; the exact ``realtime`` solver and the compiled ``c:``
solvers when they provide one), the whole batch goes through it; otherwise the requests are
solved one by one through the solver's ``solve``. Either way each row then gets what
:meth:`BoundSolver.run <forcedist.solve.BoundSolver.run>` gives a single request: invalid
requests yield NaN forces and ``invalid_input``; forces that miss the torque or the bounds
(``TORQUE_TOL``) trigger the torque-feasibility LP and, for an infeasible torque, the
closest-torque in-bounds forces with ``infeasible_torque``. So batched and single answers agree,
which :func:`throughput` measures (``max_abs_diff_vs_single``).

Running on a GPU. The JAX paths are device-agnostic: install a CUDA build of JAX
(``pip install "jax[cuda12]"``) and the same ``solve_batch`` call traces and runs its vmapped
iterations on the default device, ``jax.devices()[0]``; nothing in forcedist changes. Set
``JAX_PLATFORMS=cpu`` to force the CPU. forcedist computes in float64 (``forcedist._jax``), which
consumer GPUs run at a fraction of their float32 rate; data-centre GPUs (A100, H100) run float64
at full vector rate. What stays on the CPU: the per-request set-up in NumPy (pinv(P^T) tau and the
kernel basis, :func:`formulations.base.numeric_params`), the feasibility LP (HiGHS) for rows that
miss the torque or the bounds, IPOPT and every CasADi-based solver, and the compiled C code. For
large batches the host-device transfer of B x (n + n^2 + n + m + m r) doubles is small next to
the iterations.
"""

from __future__ import annotations

import time
from typing import Any

import casadi as ca
import numpy as np

from forcedist import interrupt
from forcedist.backend import CASADI
from forcedist.errors import FieldError, UnknownNameError
from forcedist.feasibility import TORQUE_TOL, closest_torque_forces
from forcedist.model import HandModel
from forcedist.problem import ACCEPT_TOL, Request, Status
from forcedist.solve import make_solver
from forcedist.solvers import get_solver


class BatchSolver:
    """A solver built once for a model, formulation and options, run on lists of requests."""

    def __init__(
        self,
        solver_name: str,
        model: HandModel,
        formulation: str = "7.6",
        options: dict[str, Any] | None = None,
    ) -> None:
        self.solver = make_solver(solver_name, model, formulation, options)
        self.model = model
        self.batched = hasattr(self.solver.impl, "solve_batch")
        if not model.constant_coupling:
            f, q = ca.SX.sym("f", model.m), ca.SX.sym("q", model.n)
            self._torque = ca.Function("tau", [f, q], [model.joint_torque(CASADI, f, q)])

    def torques(self, F: np.ndarray, Q: np.ndarray) -> np.ndarray:
        """P(q_b)^T f_b for each row b (B x n)."""
        if self.model.constant_coupling:
            return F @ self.model.P()
        return np.asarray(self._torque.map(len(F))(F.T, Q.T)).T

    def solve(self, requests: list[Request]) -> tuple[np.ndarray, list[Status]]:
        """Forces (B x m) and statuses, row b for ``requests[b]``. One bad row fails one row:
        invalid data is ``invalid_input``; when the batched call raises, the rows are solved
        one by one, each through :meth:`BoundSolver.run <forcedist.solve.BoundSolver.run>`
        (a failing row is ``numerical_failure``, with NaN forces)."""
        model = self.model
        F = np.full((len(requests), model.m), np.nan)
        statuses = [Status.INVALID_INPUT] * len(requests)
        valid, index = [], []
        for b, r in enumerate(requests):
            try:
                valid.append(r.validated(model.n))
                index.append(b)
            except FieldError:
                pass
        if not valid:
            return F, statuses
        try:
            Fv, sv = self._solve_valid(valid)
        except Exception:
            interrupt.check()
            results = [self.solver.run(r) for r in valid]
            Fv = np.array([res.f for res in results], float)
            sv = [res.status for res in results]
        F[index] = Fv
        for k, b in enumerate(index):
            statuses[b] = sv[k]
        return F, statuses

    def _solve_valid(self, valid: list[Request]) -> tuple[np.ndarray, list[Status]]:
        model = self.model
        if self.batched:
            Fv, sv = self.solver.impl.solve_batch(valid)
            Fv, sv = np.array(Fv, float), list(sv)
        else:
            outs = [self.solver.impl.solve(r, None) for r in valid]
            Fv = np.array([np.asarray(o.f, float) for o in outs])
            sv = [o.status for o in outs]
        Q = np.array([model.q_nominal if r.q is None else r.q for r in valid])
        tau = np.array([r.tau_des for r in valid])
        with np.errstate(invalid="ignore", over="ignore"):
            tau_err = np.max(np.abs(self.torques(np.nan_to_num(Fv), Q) - tau), axis=1)
            violation = np.max(np.maximum(model.f_min - Fv, Fv - model.f_max).clip(min=0.0), axis=1)
        finite = np.all(np.isfinite(Fv), axis=1)
        bad = ~(finite & (tau_err <= TORQUE_TOL) & (violation <= TORQUE_TOL))
        for k in np.flatnonzero(bad):
            if sv[k] == Status.INFEASIBLE_TORQUE:
                continue
            f, err = closest_torque_forces(model, model.P(Q[k]), tau[k])
            if err > TORQUE_TOL:
                Fv[k], sv[k] = f, Status.INFEASIBLE_TORQUE
            elif not finite[k]:
                sv[k] = Status.NUMERICAL_FAILURE
            elif sv[k] == Status.SOLVED and max(tau_err[k], violation[k]) > ACCEPT_TOL:
                sv[k] = Status.APPROXIMATE  # the same label as BoundSolver.run gives
        return Fv, sv


def solve_batch(
    solver_name: str,
    model: HandModel,
    requests: list[Request],
    formulation: str = "7.6",
    options: dict[str, Any] | None = None,
) -> tuple[np.ndarray, list[Status]]:
    """Build ``solver_name`` for ``model`` and solve ``requests`` in one batch (see
    :class:`BatchSolver`).

    Examples:
        >>> import numpy as np
        >>> from forcedist import Request
        >>> request = Request(tau_des=[0.1, 0.3, 0.2, 0.1], K_des=np.diag([2.0, 3.0, 2.0, 1.0]))
        >>> from forcedist import get_model, solve_batch
        >>> forces, statuses = solve_batch("realtime", get_model("awiwi-index"), [request] * 3)
        >>> forces.shape, [str(s) for s in statuses]
        ((3, 8), ['solved', 'solved', 'solved'])
    """
    return BatchSolver(solver_name, model, formulation, options).solve(requests)


#: the batched paths :func:`throughput` measures, when their solver is registered:
#: (path, solver, formulation, options)
PATHS: tuple[tuple[str, str, str, dict[str, Any]], ...] = (
    ("jax-vmap gradient (7.7, corrected)", "gradient-jax", "7.7", {"variant": "corrected"}),
    ("batched exact solver (7.6)", "realtime", "7.6", {}),
    ("compiled C, two threads (7.6)", "c:realtime", "7.6", {}),
)


def _registered(name: str) -> bool:
    try:
        return get_solver(name).installed
    except UnknownNameError:
        return False


def throughput(model: HandModel, requests: list[Request], repeats: int = 3) -> list[dict[str, Any]]:
    """Requests per second of each available batched path on this machine, and the largest
    |f_batched - f_single| (N) against one-at-a-time :meth:`BoundSolver.run`.

    Two rates, each the best of ``repeats`` timed runs after one warm-up (JIT compilation,
    caches), by ``time.perf_counter``: ``requests_per_s`` times the solver's batched call alone
    on already validated requests (the arithmetic path: ``solve_batch``, or a loop over
    ``solve`` for a solver without one, reported with ``batched: False``), and
    ``requests_per_s_checked`` the whole :meth:`BatchSolver.solve` (validation, the judge's
    torque and bound checks, the infeasible-torque fallback). Paths whose solver is not
    registered are skipped.
    """
    valid = [r.validated(model.n) for r in requests]
    rows = []
    for path, name, formulation, options in PATHS:
        if not _registered(name):
            continue
        runner = BatchSolver(name, model, formulation, options)
        impl = runner.solver.impl

        def raw(impl=impl, batched=runner.batched):
            if batched:
                return impl.solve_batch(valid)
            return [impl.solve(r, None) for r in valid]

        F, _ = runner.solve(requests)
        raw()
        raw_s = min(_seconds(raw) for _ in range(repeats))
        checked_s = min(
            _seconds(lambda runner=runner: runner.solve(requests)) for _ in range(repeats)
        )
        single = np.array([runner.solver.run(r).f for r in requests])
        diff = np.where(np.isnan(F) & np.isnan(single), 0.0, np.abs(F - single))
        rows.append(
            {
                "path": path,
                "solver": name,
                "formulation": formulation,
                "batched": runner.batched,
                "requests": len(requests),
                "requests_per_s": len(requests) / raw_s,
                "requests_per_s_checked": len(requests) / checked_s,
                "max_abs_diff_vs_single": float(np.max(diff)) if diff.size else 0.0,
            }
        )
    return rows


def _seconds(fn: Any) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


__all__ = [
    "PATHS",
    "BatchSolver",
    "solve_batch",
    "throughput",
]
