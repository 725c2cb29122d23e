"""The exact real-time solver of (7.6): a local method in the kernel coordinates, from
structured starts. The local method is the primal-dual interior point :class:`.BoxIP` (the
solver ``realtime``, ``method="realtime"`` or its alias ``"interior-point"``, described below)
or the primal active set :class:`.BoxActiveSet` (the solver ``active-set``,
``method="active-set"``: see :mod:`.active_set`); both run in the same starts, driver, finish,
fallback, batch and C export.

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
- ``start(data, f_prev, have_prev, index) -> state``: start 0 from f_prev (the previous tick)
  when it is in bounds, else from the torque-exact forces nearest mid-range
  (:func:`forcedist.feasibility.midrange_forces`); start j = 1 .. 2r (r = m - rank P) from
  that mid-range point moved ``START_FRAC`` of the way to the boundary of the force polytope
  along +e_i or -e_i of the kernel coordinates (i = (j - 1) // 2; :func:`ray_length`, a
  ratio test), cold; state = [alpha, s, z] (the active set: [alpha, working set,
  multipliers], the working set the tendons of f_prev on their bounds, or those that bound
  the ray).
- ``step(state, data) -> (next, flag, measures)``: the convergence test at ``state`` (flag 1),
  else the iteration (flag 0; 3 when the step settled the iteration, ``SETTLE_STEP``; 2 when
  ``next`` is not finite, for the active set when its held rows cannot be met, and when
  ``setup`` proved the torque infeasible (:func:`.request.proves_infeasible`, the data's
  last entry): the state then is not primal feasible, so the fallback runs; on a proven
  torque it stops at once, where the interior point's duals would grow for a dozen
  iterations until they overflow).
- ``finish(state, data) -> (f, need_fallback, solved, objective, lower_bound)``: the forces
  clipped to [f_min, f_max] (a change of at most ``PRIMAL_TOL``, so the bound violation is
  exactly 0); ``need_fallback`` when the iterate is not primal feasible (infeasible torque, or
  the cap reached before feasibility); ``solved`` is always 0 here (the loop's test decides);
  the (7.6) objective at f, which the driver compares between starts; a lower bound on the
  (7.6) optimum from f (:func:`dual_bound`: the Lagrangian bound of
  :mod:`forcedist.kernel.certificate`, valid whatever f is, tight at a KKT point where no
  tendon inside its range has a law that bends against the residual).
- ``advance`` and ``choose``: the drivers' rules, when a start ends and which start's answer is
  kept, certified by the gap rule of the global solver (:func:`.driver.advance_function`,
  :func:`.driver.choose_function`).
- ``fallback``: the in-bounds forces closest to the torque (2-norm), torque-exact when the
  torque is feasible, by an interior point on the box in f with an early stop and a fixed cap
  (:mod:`.closest_torque`: its functions start, step and post, the loop in the drivers).

:meth:`.Exported.run` is the driver: input check; the 1 + 2r starts one after the other, each
run to convergence or to its share of one total budget (start 0 up to ``options.max_iter``
iterations, each further start ``start_iter`` more plus what the earlier ones left:
:meth:`.Exported.cap`), then finish; the answer of start 0 is kept unless a further start
converged to in-bounds forces with a lower objective, by more than ``KEEP_REL`` J + ``KEEP_ABS``
when a previous tick was given (basin keeping: on a trajectory the forces stay in the previous
tick's basin unless another is clearly better; :func:`.driver.keep_score`); the fallback when
the chosen iterate is not primal feasible. Two rules cut the further starts short without
changing the answer beyond tolerance: none runs once the chosen answer is certified by the best
bound of the starts so far ("certify or search": no start can then be lower by more than the
gap tolerance; the first start's bound is the larger of its Lagrangian bound and the box
search's, :mod:`.box_certificate`, which runs where the former does not certify), and one
stops when its iterate comes within ``JOIN_FRAC`` of the smallest force range of a converged
start's answer (it is converging there; :mod:`.driver`).
``multistart = False`` runs start 0 only (the single-start solver, certified or local too).
The exported C driver of :mod:`forcedist.codegen` is the same loop around the same functions.
``solve_batch`` maps, per start, a fixed-count ``fold`` of the same step with the drivers'
stopping rule folded in (:func:`.stepper`), then the same ``choose``, so its answers
are those of the loop.

Guarantees: exact torque (to rounding) and hard bounds on every answer, in at most
``max_iter`` = ``options.max_iter`` + 2r ``start_iter`` iterations of fixed size in all (the
bounded worst case). An answer labelled ``certified`` is the global optimum to the global
solver's gap (max(1e-6 J, 1e-9)), with its ``lower_bound`` and ``gap``; the others are
``local`` (a stationary point), with the bound the starts reached: (7.6) can have several local
minima (the docs' Multimodality page), and the structured starts find the global one on every
request of the benchmark's suites measured against the certified references
(``benchmarks/tools/check_realtime.py``), which is a measurement, not a certificate (``global``
certifies them). The search's worst case adds its boxes to the iterations' (the C driver's
worst-case build counts them too). The max-norm (7.10) is not handled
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
from forcedist.exported.active_set import BoxActiveSet
from forcedist.exported.box_certificate import BoxCertificate, active_multipliers, search_laws
from forcedist.exported.driver import (
    AT_CAP,
    INVALID_INPUT,
    ITERATION_LIMIT,
    JOIN_FRAC,
    JOINED,
    KEPT_START,
    OUTCOME,
    RUNNING,
    SOLVED,
    Exported,
)
from forcedist.exported.interior_point import PRIMAL_TOL, BoxIP, LocalResidual
from forcedist.exported.law_minima import law_minimum
from forcedist.exported.options import C_INT_MAX, RealtimeOptions
from forcedist.exported.request import RequestData
from forcedist.exported.sx import (
    clip,
    decide_above,
    function,
    in_box,
    kernel_frame,
    maximum,
    vmin,
)
from forcedist.formulations.base import Formulation, Params, StiffnessOptions
from forcedist.kernel.certificate import (
    ACTIVE_TOL,
    MAX_PIECES,
    piece_count,
)
from forcedist.model import HandModel
from forcedist.solver_names import canonical_solver
from forcedist.spring_bounds import law_bounds
from forcedist.springs import Jet

#: the local methods, by the ``method`` of :class:`RealtimeFunctions` (the solver's name, or an
#: alias of it: :data:`forcedist.solver_names.SOLVER_ALIASES`): each offers ``size``,
#: ``split(state)`` (x first), ``start(x0, g0, lo, hi, warm, held, x_in, g_in)`` and
#: ``step(state, g0, G, lo, hi, residual, local) -> (next, flag, measures)``
METHODS: dict[str, type[BoxIP] | type[BoxActiveSet]] = {
    "realtime": BoxIP,
    "active-set": BoxActiveSet,
}
#: the further starts lie this fraction of the way from the mid-range point to the boundary
START_FRAC = 0.9
#: iterations per SX block of the batched solve (:meth:`RealtimeFunctions.run_batch`)
BATCH_BLOCK = 8


class RealtimeFunctions(Exported):
    """The CasADi functions of the exact solver for one model (see the module docstring)."""

    def __init__(
        self,
        model: HandModel,
        formulation: Formulation,
        fopts: StiffnessOptions,
        options: RealtimeOptions,
        prefix: str = "fd",
        method: str = "realtime",
    ) -> None:
        if fopts.norm != "fro":
            raise UsageError("solver 'realtime' solves (7.6) with norm=fro only, not (7.10)")
        model.require_internal_forces()
        r = model.kernel_dim
        self.model, self.options, self.formulation_options = model, options, fopts
        self.starts = 1 + 2 * r if options.multistart else 1
        self.start_iter = options.start_iter
        self.join_size = r
        self.join_tol = JOIN_FRAC * float(np.min(model.f_max - model.f_min))
        self.max_iter = options.max_iter + (self.starts - 1) * options.start_iter
        if self.max_iter > C_INT_MAX:
            raise UsageError(
                f"option 'start_iter': the total budget max_iter + {2 * r} start_iter = "
                f"{self.max_iter} iterations exceeds the C driver's int ({C_INT_MAX})"
            )
        iteration = METHODS[canonical_solver(method)]
        # only the interior point needs the proof: the active set stops by itself (its held
        # rows cannot be met)
        rd = RequestData(model, prefix, prove_infeasible=iteration is BoxIP)
        self.iteration = iteration(r, model.m, options)
        self.state_size, self.data_size = self.iteration.size, rd.size
        d, params, lo, hi = rd.d, rd.params, rd.lo, rd.hi
        self.setup = rd.setup
        self.start = self._start_function(rd, prefix)
        state = ca.SX.sym("state", self.iteration.size)
        residual, local = stiffness_residual(rd.hand, formulation, fopts, params)
        nxt, flag, measures = self.iteration.step(
            state, params.f0, params.basis, lo, hi, residual, local
        )
        # a torque setup proved infeasible stops at once (2): no start can be primal feasible,
        # so the fallback runs, as it would after the interior point's duals grew to overflow
        self.step = function(
            f"{prefix}_step",
            [state, d],
            [nxt, ca.if_else(rd.infeasible, 2, flag), measures],
            ["state", "data"],
            ["next", "flag", "measures"],
        )
        self.finish = self._finish_function(rd, state, residual, formulation, fopts, prefix)
        laws = search_laws(rd) if options.boxes else None
        if laws is not None:
            affine = functools.partial(affine_residual, rd.hand, formulation, fopts, rd.params)
            self.certificate = BoxCertificate(rd, laws, affine, options, prefix)
        self._driver_functions(prefix)
        self.fallback = rd.fallback(options)
        self._block: ca.Function | None = None  # built on the first batch

    def _finish_function(
        self,
        rd: RequestData,
        state: ca.SX,
        residual: Callable[[ca.SX], ca.SX],
        formulation: Formulation,
        fopts: StiffnessOptions,
        prefix: str,
    ) -> ca.Function:
        """``<prefix>_finish``: a start's forces clipped to the box, whether they need the
        fallback, their (7.6) objective and the certificate's lower bound at them (the laws'
        continuations below f_min, such as the quadratic law's exp, left out: 1452 -> 1322 SX
        operations on awiwi-index)."""
        f_raw = rd.forces(self.iteration.split(state)[0])
        f_out = clip(f_raw, rd.lo, rd.hi)
        # in symbols fs, with the laws' branches below f_min decided away (f_out >= f_min)
        fs = ca.SX.sym("f", self.model.m)
        r_fs = residual(fs)
        at_fs = ca.vertcat(
            0.5 * ca.dot(r_fs, r_fs), dual_bound(rd.hand, formulation, fopts, rd.params, fs)
        )
        objective, bound = ca.vertsplit(ca.substitute(decide_above(at_fs, fs, rd.lo), fs, f_out))
        return function(
            f"{prefix}_finish",
            [state, rd.d],
            [
                f_out,
                1 - in_box(f_raw, rd.lo, rd.hi, PRIMAL_TOL),
                0,
                objective,
                bound,
            ],
            ["state", "data"],
            ["f", "need_fallback", "solved", "objective", "lower_bound"],
        )

    def _start_function(self, rd: RequestData, prefix: str) -> ca.Function:
        """``<prefix>_start``: the first state of start ``index``. Start 0 from the warm start
        or the first forces, start j >= 1 from the torque-exact mid-range point START_FRAC of
        the way to the polytope's boundary along +-e_i of the kernel coordinates (i = (j - 1)
        // 2); the tendons expected on their bounds held there."""
        params, lo, hi = rd.params, rd.lo, rd.hi
        index = ca.SX.sym("index")
        a_first = params.basis.T @ (rd.f_start - params.f0)
        a_mid = params.basis.T @ (rd.f_mid - params.f0)
        axis, sign = ca.floor((index - 1) / 2), 1 - 2 * ca.fmod(index - 1, 2)
        direction = ca.vertcat(*[sign * (axis == i) for i in range(self.model.kernel_dim)])
        reach = ray_length(rd.forces(a_mid), params.basis @ direction, lo, hi) * direction
        a0 = ca.if_else(index == 0, a_first, a_mid + START_FRAC * reach)
        g0 = rd.forces(a0)
        warm = (index == 0) * rd.prev_ok
        # the tendons expected on their bounds: the previous tick's (warm), or those that bound
        # the ray of a further start (where it meets the polytope's boundary)
        edge = ca.if_else(
            index == 0, ca.if_else(warm, rd.f_prev, rd.f_mid), rd.forces(a_mid + reach)
        )
        held = (edge >= hi - PRIMAL_TOL) - (edge <= lo + PRIMAL_TOL)
        return function(
            f"{prefix}_start",
            [rd.d, rd.f_prev, rd.have_prev, index],
            [self.iteration.start(a0, g0, lo, hi, warm, held, a_mid, rd.forces(a_mid))],
            ["data", "f_prev", "have_prev", "index"],
            ["state"],
        )

    def _fold(self, n_calls: int) -> ca.Function:
        """At least ``n_calls`` applications of :attr:`iterate` on one request: an MX fold of
        a block of ``BATCH_BLOCK`` applications expanded as SX (a stopped state is a fixed
        point, so applications past ``n_calls`` change nothing; the SX block is several times
        faster per application than a fold of single ones)."""
        known_size = self.iterate.size1_in(2)
        if self._block is None:
            aug, d = ca.SX.sym("aug", self.state_size + 2), ca.SX.sym("data", self.data_size)
            known, cap = ca.SX.sym("known", known_size), ca.SX.sym("cap")
            out = aug
            for _ in range(BATCH_BLOCK):
                out = self.iterate(out, d, known, cap)
            self._block = function("iterate_block", [aug, d, known, cap], [out])
        count = -(-n_calls // BATCH_BLOCK)
        aug, d = ca.MX.sym("aug", self.state_size + 2), ca.MX.sym("data", self.data_size)
        known, cap = ca.MX.sym("known", known_size), ca.MX.sym("cap")
        final = self._block.fold(count)(
            aug, ca.repmat(d, 1, count), ca.repmat(known, 1, count), ca.repmat(cap, 1, count)
        )
        return ca.Function("iterate_fold", [aug, d, known, cap], [final])

    def run_batch(
        self, tau: np.ndarray, K_des: np.ndarray, q: np.ndarray, threads: int = 2
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Cold solves of B requests (tau, q: B x n; K_des: B x n x n) by mapped calls (CasADi
        ``map`` over ``threads`` threads): per start j, ``cap(j) + 1`` applications of
        :attr:`iterate`, then ``finish`` and ``choose`` as in :meth:`Exported.run`:
        (F (B x m), codes, iterations, lower bounds, gaps, certified), equal to :meth:`run`
        request by request."""
        B, m, size, r = tau.shape[0], self.model.m, self.state_size, self.join_size
        K_cols = np.transpose(K_des, (0, 2, 1)).reshape(B, -1).T  # column-major per request
        zeros, no = np.zeros((m, B)), np.zeros((1, B))
        data, valid, f_safe = self.setup.map(B, "thread", threads)(tau.T, K_cols, q.T, zeros, no)
        finish = self.finish.map(B, "thread", threads)
        choose = self.choose.map(B)
        ks = np.zeros((1, B))
        kept = np.tile(np.array(KEPT_START)[:, None], (1, B))
        F, done = np.zeros((B, m)), np.zeros(B, bool)
        low, gap, certified = np.full(B, -np.inf), np.full(B, np.inf), np.zeros(B)
        known = np.zeros((self.starts, r + 1, B))  # per start: [kernel coordinates; converged]
        for j in range(self.starts):
            state = self.start.map(B, "thread", threads)(data, zeros, no, np.full((1, B), j))
            fold = self._fold(self.cap(j) + 1).map(B, "thread", threads)
            # at the cap (no step) where the search is done
            flag0 = np.where(done, AT_CAP, RUNNING)[None].astype(float)
            aug = np.asarray(
                fold(ca.vertcat(state, flag0, ks), data, known.reshape(-1, B), self.cap(j))
            )
            flag, ks = aug[size], aug[size + 1 :]
            outcome = np.array([OUTCOME.get(int(x)) for x in flag], dtype=object)
            converged = outcome == SOLVED
            known[j, :r], known[j, r] = aug[:r], converged
            f, need, solved, objective, bound = (np.asarray(a) for a in finish(aug[:size], data))
            ran = ~done & (flag != JOINED)
            candidate = np.vstack([ran, converged, solved, need, objective, bound])
            take, kept, low, gap, certified, now_done, search = (
                np.asarray(a) for a in choose(np.full((1, B), j), no, candidate, kept)
            )
            if search.any():  # the certificate's search, request by request
                data_np = np.asarray(data)
                for i in np.flatnonzero(search.ravel()):
                    candidate[5, i] = self.certificate.run(f[:, i], data_np[:, i])[0]  # type: ignore[union-attr]
                take, kept, low, gap, certified, now_done, _ = (
                    np.asarray(a) for a in choose(np.full((1, B), j), no, candidate, kept)
                )
            take = take.ravel() != 0
            F[take] = f.T[take]
            done = now_done.ravel() != 0
        ks = ks.ravel().astype(int)
        codes = np.where(kept[3] != 0, SOLVED, ITERATION_LIMIT)
        need = kept[4] != 0
        data_np, safe = np.asarray(data), np.asarray(f_safe).T
        inside = np.all((self.model.f_min <= F) & (self.model.f_max >= F), axis=1)
        for i in np.flatnonzero(need | ~inside):  # rare: one by one
            F[i], codes[i] = self._conclude(data_np[:, i], F[i], codes[i], bool(need[i]), safe[i])
        bad = np.flatnonzero(np.asarray(valid).ravel() == 0)
        F[bad], codes[bad], ks[bad] = safe[bad], INVALID_INPUT, 0
        low, gap, certified = low.ravel(), gap.ravel(), certified.ravel() != 0
        lost = need | ~np.isin(codes, (SOLVED, ITERATION_LIMIT))
        low[lost], gap[lost], certified[lost] = -np.inf, np.inf, False
        return F, codes, ks, low, gap, certified


def ray_length(g: ca.SX, v: ca.SX, lo: ca.DM, hi: ca.DM) -> ca.SX:
    """The largest t >= 0 with lo <= g + t v <= hi (0 when g is outside)."""
    eps = 1e-12
    up, down = v > eps, v < -eps
    safe_v = ca.if_else(up + down, v, 1.0)
    t = ca.if_else(up, (hi - g) / safe_v, ca.if_else(down, (lo - g) / safe_v, 1e30))
    return maximum(vmin(t), 0.0)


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


def _evaluate(
    model: HandModel, formulation: Formulation, fopts: StiffnessOptions, params: Params
) -> Callable[[HandModel, ca.SX], ca.SX]:
    """``evaluate(hand, f)``: r(f) of :func:`stiffness_residual` for ``hand`` (the model with
    its springs, or with stand-ins for them)."""
    weight = fopts.weight_matrix(model.n)
    symmetric = np.allclose(weight, weight.T)
    rows, cols = np.triu_indices(model.n) if symmetric else np.indices((model.n,) * 2)
    pairs = list(zip(rows.ravel().tolist(), cols.ravel().tolist(), strict=True))
    factor = ca.DM([np.sqrt(2.0) if symmetric and i != j else 1.0 for i, j in pairs])

    def evaluate(hand: HandModel, f: ca.SX) -> ca.SX:
        E = formulation.terms(CASADI, hand, f, params, fopts).stiffness
        return factor * ca.vertcat(*[E[i, j] for i, j in pairs])

    return evaluate


def affine_residual(
    model: HandModel, formulation: Formulation, fopts: StiffnessOptions, params: Params, f: ca.SX
) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX]:
    """(A, B, nu, k_t, k_t') at the forces f: the residual r(f) = A k_t(f) + B f - c of
    :func:`stiffness_residual` is affine in (k_t, f) (A and B its two Jacobians, c = w o vec
    K_des), nu its value at f."""
    m = model.m
    evaluate = _evaluate(model, formulation, fopts, params)
    k_sym, f_sym = ca.SX.sym("k", m), ca.SX.sym("f", m)
    zero = ca.SX(0)
    constant = tuple(_TaylorSpring(zero, k_sym[i], zero, zero) for i in range(m))
    r_kf = evaluate(dataclasses.replace(model, springs=constant), f_sym)
    k, k1, _ = model.tendon_stiffness_jet(CASADI, f)
    A, B, nu = ca.substitute(
        [ca.jacobian(r_kf, k_sym), ca.jacobian(r_kf, f_sym), r_kf], [k_sym, f_sym], [k, f]
    )
    return A, B, nu, k, k1


def dual_bound(
    model: HandModel, formulation: Formulation, fopts: StiffnessOptions, params: Params, f: ca.SX
) -> ca.SX:
    """The lower bound on the (7.6) optimum of :func:`forcedist.kernel.certificate.dual_bound`
    at the in-bounds forces f with the multipliers of
    :func:`forcedist.kernel.certificate.multipliers`, as a CasADi expression (at least 0; the
    residual is affine in (k_t, f), A and B are its two Jacobians)."""
    A, B, nu, k, k1 = affine_residual(model, formulation, fopts, params, f)
    rho = A.T @ nu
    W = params.basis
    grad = rho * k1 + B.T @ nu  # grad_f J
    active = (f <= model.f_min + ACTIVE_TOL) + (f >= model.f_max - ACTIVE_TOL)
    lam = active_multipliers(W, active, grad)
    v = grad + lam
    pi = kernel_frame(W).project(v) - v  # W W^T v through W's sparse frame
    b = B.T @ nu + pi
    laws = [law_bounds(s) for s in model.springs]
    exact = piece_count(laws, model.f_min, model.f_max) <= MAX_PIECES
    slack = ca.SX(0)
    for i, law in enumerate(laws):
        low = law_minimum(law, float(model.f_min[i]), float(model.f_max[i]), rho[i], b[i], exact)
        slack += rho[i] * k[i] + b[i] * f[i] - low
    return maximum(0.5 * ca.dot(nu, nu) - slack + ca.dot(pi, f - params.f0), 0.0)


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
    evaluate = _evaluate(model, formulation, fopts, params)

    def local(f: ca.SX, g: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
        at, k, dk, d2k = (ca.SX.sym(name, model.m) for name in ("at", "k", "dk", "d2k"))
        springs = tuple(_TaylorSpring(at[i], k[i], dk[i], d2k[i]) for i in range(model.m))
        r = evaluate(dataclasses.replace(model, springs=springs), f)
        return r, ca.vertcat(at, k, dk, d2k), ca.vertcat(g, *model.tendon_stiffness_jet(CASADI, g))

    return functools.partial(evaluate, model), local


__all__ = [
    "METHODS",
    "START_FRAC",
    "RealtimeFunctions",
    "affine_residual",
    "ray_length",
    "stiffness_residual",
]
