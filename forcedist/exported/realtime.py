"""The exact real-time solver of (7.6): a primal-dual interior point in the kernel coordinates.

    f(alpha) = f_0(tau) + W alpha,     W an orthonormal basis of ker P(q)^T     (7.7, errata 2)
    min_alpha  0.5 ||W_e o (K_q(f(alpha)) - K_des)||_F^2                       (7.6, errata 6)
    s.t.       f_min <= f(alpha) <= f_max                                      (2m linear rows)

The torque is exact by construction (errata 1: P^T f = tau_des), so (7.6) has m - rank P
unknowns and 2m linear inequalities. Each iteration is one Mehrotra predictor-corrector step of
a primal-dual interior point with slacks s = [f - f_min; f_max - f] and duals z > 0 on the
residual r(alpha) of the stiffness error (J = dr/dalpha by CasADi's automatic differentiation of
the model's symbolic K_q): one r x r Cholesky factorisation of

    J^T J + W^T diag(c + z_l/s_l + z_u/s_u) W

(c: the convex part of the second-order term, see :meth:`.BoxIP.step`) shared by the predictor
and the corrector; fraction-to-boundary steps (s, z stay > 0); one Armijo test of the full step
on a barrier merit; and an infeasible start (s is a separate variable: the primal residual
c(alpha) - s shrinks with each step and vanishes after the first full one, the rows being
linear).

The iteration is written once, as CasADi SX functions built per model:

- ``setup(tau, K_des, q, f_prev, have_prev) -> (data, valid, f_safe)``: input check (NaN, Inf,
  |entry| > ``INPUT_LIMIT`` or an asymmetric K_des are invalid) and the per-call data: f_0 =
  pinv(P^T) tau, and for a position-dependent coupling W from the blocks of P(q) without an SVD
  (:func:`.sx.kernel_basis`); for a constant coupling W and pinv(P^T) are constants of the model.
  ``f_safe`` is f_prev when it is in bounds, else the pretension (f_min + f_max) / 2.
- ``start(data, f_prev, have_prev) -> state``: from f_prev (the previous tick) when it is in
  bounds, else from the torque-exact forces nearest mid-range
  (:func:`forcedist.feasibility.midrange_forces`); state = [alpha, s, z].
- ``step(state, data) -> (next, flag, measures)``: the convergence test at ``state`` (flag 1),
  else the iteration (flag 0; 3 when the step settled the iteration, ``STEP_TOL``; 2 when
  ``next`` is not finite).
- ``finish(state, data) -> (f, need_fallback, solved)``: the forces clipped to [f_min, f_max] (a
  change of at most ``PRIMAL_TOL``, so the bound violation is exactly 0); ``need_fallback``
  when the iterate is not primal feasible (infeasible torque, or the cap reached before
  feasibility); ``solved`` is always 0 here (the loop's test decides).
- ``fallback``: the in-bounds forces closest to the torque (2-norm), torque-exact when the
  torque is feasible, by an interior point on the box in f with an early stop and a fixed cap
  (:mod:`.closest_torque`: its functions start, step and post, the loop in the drivers).

:meth:`.Exported.run` is the driver (input check, start, at most ``max_iter`` steps with the
test, finish, fallback); the exported C driver of :mod:`forcedist.codegen` is the same loop
around the same functions. ``solve_batch`` maps a fixed-count ``fold`` of the same step with the
driver's stopping rule folded in (:func:`.stepper`), so its answers are those of the loop.

Guarantees: exact torque (to rounding) and hard bounds on every answer, in at most ``max_iter``
iterations of fixed size. Not guaranteed: the global optimum (a local method; (7.6) is unimodal on
the built-in models in every measurement so far). The max-norm (7.10) is not handled
(``norm = "max"`` is refused). An infeasible torque returns the in-bounds forces minimising the
2-norm torque error (the LP of :mod:`forcedist.feasibility` minimises the max-abs error; the QP
is what fits in fixed-size generated code).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from forcedist.backend import CASADI, Expr, Ops
from forcedist.errors import UsageError
from forcedist.exported.driver import (
    INVALID_INPUT,
    ITERATION_LIMIT,
    SOLVED,
    Exported,
    stepper,
)
from forcedist.exported.interior_point import (
    PRIMAL_TOL,
    BoxIP,
    LocalResidual,
    RealtimeOptions,
)
from forcedist.exported.request import RequestData
from forcedist.exported.sx import clip, function, in_box
from forcedist.formulations.base import Formulation, Params, StiffnessOptions
from forcedist.model import HandModel
from forcedist.springs import Jet

#: cold start: slack margin (N) and initial complementarity s_i z_i
COLD_MARGIN, COLD_MU = 1.0, 3.0
#: warm start from the previous tick's forces
WARM_MARGIN, WARM_MU = 0.1, 1.0e-3


class RealtimeFunctions(Exported):
    """The CasADi functions of the exact solver for one model (see the module docstring)."""

    def __init__(
        self,
        model: HandModel,
        formulation: Formulation,
        fopts: StiffnessOptions,
        options: RealtimeOptions,
        prefix: str = "fd",
    ) -> None:
        if fopts.norm != "fro":
            raise UsageError("solver 'realtime' solves (7.6) with norm=fro only, not (7.10)")
        self.model, self.options, self.max_iter = model, options, options.max_iter
        rd = RequestData(model, prefix)
        self.ip = BoxIP(model.kernel_dim, model.m, options)
        self.state_size, self.data_size = self.ip.size, rd.size
        d, params, lo, hi = rd.d, rd.params, rd.lo, rd.hi
        self.setup = rd.setup

        a0 = params.basis.T @ (rd.f_start - params.f0)
        g0 = rd.forces(a0)
        self.start = function(
            f"{prefix}_start",
            [d, rd.f_prev, rd.have_prev],
            [
                self.ip.initial(
                    a0,
                    ca.vertcat(g0 - lo, hi - g0),
                    ca.if_else(rd.prev_ok, WARM_MARGIN, COLD_MARGIN),
                    ca.if_else(rd.prev_ok, WARM_MU, COLD_MU),
                )
            ],
            ["data", "f_prev", "have_prev"],
            ["state"],
        )
        state = ca.SX.sym("state", self.ip.size)
        residual, local = stiffness_residual(model, formulation, fopts, params)
        self.step = function(
            f"{prefix}_step",
            [state, d],
            list(self.ip.step(state, params.f0, params.basis, lo, hi, residual, local)),
            ["state", "data"],
            ["next", "flag", "measures"],
        )
        f_raw = rd.forces(self.ip.split(state)[0])
        self.finish = function(
            f"{prefix}_finish",
            [state, d],
            [clip(f_raw, lo, hi), 1 - in_box(f_raw, lo, hi, PRIMAL_TOL), 0],
            ["state", "data"],
            ["f", "need_fallback", "solved"],
        )
        self.fallback = rd.fallback(options)
        self.iterate = stepper(self.step, options.max_iter, self.ip.size, f"{prefix}_iterate")
        aug = ca.SX.sym("aug", self.ip.size + 2)
        n_calls = options.max_iter + 1
        self.iterate_all = function(
            f"{prefix}_iterate_all",
            [aug, d],
            [self.iterate.fold(n_calls)(aug, ca.repmat(d, 1, n_calls))],
            ["aug", "data"],
            ["aug_final"],
        )

    def run_batch(
        self, tau: np.ndarray, K_des: np.ndarray, q: np.ndarray, threads: int = 2
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Cold solves of B requests (tau, q: B x n; K_des: B x n x n) by mapped calls (CasADi
        ``map`` over ``threads`` threads) of the fixed ``max_iter + 1`` applications of
        :attr:`iterate` (:attr:`iterate_all`): (F (B x m), codes, iterations), equal to
        :meth:`run` request by request."""
        B, m = tau.shape[0], self.model.m
        K_cols = np.transpose(K_des, (0, 2, 1)).reshape(B, -1).T  # column-major per request
        zeros, no = np.zeros((m, B)), np.zeros((1, B))
        data, valid, f_safe = self.setup.map(B, "thread", threads)(tau.T, K_cols, q.T, zeros, no)
        state = self.start.map(B, "thread", threads)(data, zeros, no)
        iterate = self.iterate_all.map(B, "thread", threads)
        aug = np.asarray(iterate(ca.vertcat(state, ca.DM.zeros(2, B)), data))
        size = self.ip.size
        flags, ks = aug[size], aug[size + 1].astype(int)
        # flag 2 (a step not finite) stopped at the last finite iterate, judged like the cap
        codes = np.where(flags == 1, SOLVED, ITERATION_LIMIT)
        f, need_fallback, _ = self.finish.map(B, "thread", threads)(aug[:size], data)
        F = np.asarray(f).T.copy()
        data_np, safe = np.asarray(data), np.asarray(f_safe).T
        inside = np.all((self.model.f_min <= F) & (self.model.f_max >= F), axis=1)
        fallback = np.asarray(need_fallback).ravel() != 0
        for i in np.flatnonzero(fallback | ~inside):  # rare: one by one
            F[i], codes[i] = self._conclude(
                data_np[:, i], F[i], codes[i], bool(fallback[i]), False, safe[i]
            )
        bad = np.flatnonzero(np.asarray(valid).ravel() == 0)
        F[bad], codes[bad], ks[bad] = safe[bad], INVALID_INPUT, 0
        return F, codes, ks


@dataclass(frozen=True, eq=False)
class _TaylorSpring:
    """k(f) ~ k + dk (f - at) + d2k (f - at)^2 / 2: a law's second-order Taylor model around
    ``at`` (CasADi expressions), exact there in value and first two derivatives."""

    at: ca.SX
    k: ca.SX
    dk: ca.SX
    d2k: ca.SX

    def stiffness(self, ops: Ops, f: Expr) -> Expr:
        e = f - self.at
        return self.k + e * (self.dk + 0.5 * self.d2k * e)

    def jet(self, ops: Ops, f: Expr) -> Jet:
        e = f - self.at
        return self.stiffness(ops, f), self.dk + self.d2k * e, self.d2k


def stiffness_residual(
    model: HandModel, formulation: Formulation, fopts: StiffnessOptions, params: Params
) -> tuple[Callable[[ca.SX], ca.SX], LocalResidual]:
    """(residual, local): r(f) with 0.5 ||r||^2 the (7.6) objective (the formulation's
    W o (K_q - K_des); with a symmetric weight only the n (n + 1) / 2 unique entries,
    off-diagonal ones times sqrt 2), and its local form for :meth:`.BoxIP.step`: r with each
    spring law replaced by its second-order Taylor model around the forces ``at`` (symbols p =
    [at, k_t, k_t', k_t'']), which has r's value and first two derivatives at f = at, and p's
    values at the forces g, from one evaluation of each law there
    (:meth:`.HandModel.tendon_stiffness_jet`): differentiating the model differentiates no
    law, so the generated step evaluates each law's segment lookup once at g."""
    weight = fopts.weight_matrix(model.n)
    symmetric = np.allclose(weight, weight.T)
    rows, cols = np.triu_indices(model.n) if symmetric else np.indices((model.n,) * 2)
    pairs = list(zip(rows.ravel().tolist(), cols.ravel().tolist(), strict=True))
    factor = ca.DM([np.sqrt(2.0) if symmetric and i != j else 1.0 for i, j in pairs])

    def evaluate(hand: HandModel, f: ca.SX) -> ca.SX:
        E = formulation.terms(CASADI, hand, f, params, fopts).stiffness
        return factor * ca.vertcat(*[E[i, j] for i, j in pairs])

    def local(f: ca.SX, g: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
        at, k, dk, d2k = (ca.SX.sym(name, model.m) for name in ("at", "k", "dk", "d2k"))
        springs = tuple(_TaylorSpring(at[i], k[i], dk[i], d2k[i]) for i in range(model.m))
        r = evaluate(dataclasses.replace(model, springs=springs), f)
        return r, ca.vertcat(at, k, dk, d2k), ca.vertcat(g, *model.tendon_stiffness_jet(CASADI, g))

    return functools.partial(evaluate, model), local


__all__ = [
    "COLD_MARGIN",
    "COLD_MU",
    "WARM_MARGIN",
    "WARM_MU",
    "RealtimeFunctions",
    "stiffness_residual",
]
