"""The exact real-time solver of (7.6): a primal-dual interior point in the kernel coordinates.

    f(alpha) = f_0(tau) + W alpha,     W an orthonormal basis of ker P(q)^T     (7.7, errata 2)
    min_alpha  0.5 ||W_e o (K_q(f(alpha)) - K_des)||_F^2                       (7.6, errata 6)
    s.t.       f_min <= f(alpha) <= f_max                                      (2m linear rows)

The torque is exact by construction (errata 1: P^T f = tau_des), so (7.6) becomes m - rank P
unknowns with 2m linear inequalities. Each iteration is one Mehrotra predictor-corrector step of
a primal-dual interior point with slacks s = [f - f_min; f_max - f] and duals z > 0, on the
Gauss-Newton model of the stiffness residual r(alpha) = vec(W_e o (K_q - K_des)) (J = dr/dalpha by
CasADi's automatic differentiation of the model's symbolic K_q): one r x r Cholesky solve

    (J^T J + W^T diag(z_l/s_l + z_u/s_u) W) d = -(J^T r - W^T (z_l - z_u)) + W^T (v_l - v_u)

shared by the predictor and the corrector, fraction-to-boundary steps (s, z stay > 0), and an
infeasible start (s is a separate variable; the primal residual c(alpha) - s shrinks by the
primal step and vanishes after the first full step, since the rows are linear).

Everything is one set of CasADi SX functions built once per model: ``setup`` (input check, f_0 and
W; for a position-dependent coupling W and f_0 come per call from the blocks of P(q), see
:func:`kernel_basis`, no SVD), ``start``, ``step`` (one iteration with its convergence test; a
converged or failed state is a fixed point, so a loop with early exit and the fixed-count
``mapaccum`` of :meth:`RealtimeFunctions.solve_fixed` agree exactly), ``finish`` and ``fallback``
(the in-bounds forces closest to the torque, 2-norm, by the same interior-point step on the box in
f). The Python solver below evaluates these functions; :mod:`forcedist.codegen` exports the same
functions to C. The outputs are clipped to [f_min, f_max], a change of at most the primal
tolerance (1e-9 N), so the bound violation is exactly 0.

Guarantees: exact torque (to rounding) and hard bounds on every answer; at most ``max_iter``
iterations (a fixed operation count). Not guaranteed: the global optimum (a local method; (7.6)
is unimodal on the built-in models in every measurement so far); the max-norm (7.10) is not
handled (``norm = "max"`` is refused). An infeasible torque returns the in-bounds forces
minimising the 2-norm torque error (the LP of :mod:`forcedist.feasibility` minimises the max-abs
error; the QP is what fits in fixed-size generated code).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from forcedist.backend import CASADI
from forcedist.errors import UsageError
from forcedist.feasibility import TORQUE_TOL
from forcedist.model import HandModel
from forcedist.problem import Request, Status
from forcedist.solvers.registry import Output, register
from formulations.base import Formulation, Params, StiffnessOptions

#: the integer status codes of the generated functions and of the exported C entry point
STATUS_CODES: tuple[Status, ...] = (
    Status.SOLVED,
    Status.INFEASIBLE_TORQUE,
    Status.ITERATION_LIMIT,
    Status.NUMERICAL_FAILURE,
    Status.INVALID_INPUT,
)
SOLVED, INFEASIBLE, ITERATION_LIMIT, NUMERICAL_FAILURE, INVALID_INPUT = range(5)

#: an input entry of larger magnitude (or NaN/Inf) is invalid input
INPUT_LIMIT = 1.0e12
#: primal tolerance (N): the final clip to the bounds moves a force by at most this
PRIMAL_TOL = 1.0e-9
#: fraction to the boundary: max(TAU_MIN, 1 - mu), mu = s^T z / 2m (as IPOPT's tau)
TAU_MIN = 0.99
#: trial fractions of the longest step, in order; the last resort when none decreases the merit
LINE_SEARCH, SHORT_STEP = (1.0,), 1.0 / 16
#: cold start: slack margin (N) and initial complementarity s_i z_i
COLD_MARGIN, COLD_MU = 1.0, 1.0
#: warm start from the previous tick's forces
WARM_MARGIN, WARM_MU = 0.1, 1.0e-3


@dataclass(frozen=True)
class RealtimeOptions:
    max_iter: int = 30  #: cap on interior-point iterations: the bounded worst case
    #: converged when s^T z <= tol (1 + phi) and |dual residual| <= tol_dual (1 + |J^T r|)
    tol: float = 1.0e-10
    tol_dual: float = 1.0e-6
    fallback_iter: int = 30  #: fixed iteration count of the closest-torque QP


def kernel_basis(P: ca.SX, blocks: tuple) -> tuple[ca.SX, ca.SX]:
    """(pinv(P^T), W) for a symbolic P (m x n) without an SVD: per block (tendons T, joints J) of
    a block-diagonal P, pinv(B^T) = B (B^T B)^-1 and the projector N = I - B (B^T B)^-1 B^T onto
    ker B^T; W's columns come from N by Gram-Schmidt with the largest remaining diagonal as pivot
    (a rank-k projector has a diagonal entry >= 1/|T|... so the pivot is never small). ``blocks``
    empty means one block, the whole matrix."""
    m, n = P.shape
    blocks = blocks or ((tuple(range(m)), tuple(range(n))),)
    pinv = ca.SX.zeros(m, n)
    cols = []
    for tendons, joints in blocks:
        B = P[list(tendons), list(joints)]
        Bp = B @ ca.inv(B.T @ B)
        for a, i in enumerate(tendons):
            for b, j in enumerate(joints):
                pinv[i, j] = Bp[a, b]
        Nk = ca.SX.eye(len(tendons)) - Bp @ B.T
        for _ in range(len(tendons) - len(joints)):
            col, best = Nk[:, 0], Nk[0, 0]
            for i in range(1, len(tendons)):
                better = Nk[i, i] > best
                col = ca.if_else(better, Nk[:, i], col)
                best = ca.if_else(better, Nk[i, i], best)
            w = col / ca.sqrt(best)
            Nk = Nk - w @ w.T
            full = ca.SX.zeros(m, 1)
            for a, i in enumerate(tendons):
                full[i] = w[a]
            cols.append(full)
    return pinv, ca.horzcat(*cols)


def _function(name: str, inputs: list, outputs: list, *names: list[str]) -> ca.Function:
    """A CasADi Function with common subexpressions merged (the model's P(q) and its derivative
    term are rebuilt by every residual evaluation; ``cse`` shares them)."""
    return ca.Function(name, inputs, outputs, *names, {"cse": True})


def _cholesky(M: ca.SX) -> list[list[ca.SX]]:
    r = M.shape[0]
    L = [[ca.SX(0)] * r for _ in range(r)]
    for j in range(r):
        L[j][j] = ca.sqrt(M[j, j] - sum((L[j][k] ** 2 for k in range(j)), ca.SX(0)))
        for i in range(j + 1, r):
            acc = sum((L[i][k] * L[j][k] for k in range(j)), ca.SX(0))
            L[i][j] = (M[i, j] - acc) / L[j][j]
    return L


def _cholesky_solve(L: list[list[ca.SX]], b: ca.SX) -> ca.SX:
    r = len(L)
    y = [ca.SX(0)] * r
    for i in range(r):
        y[i] = (b[i] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))) / L[i][i]
    x = [ca.SX(0)] * r
    for i in reversed(range(r)):
        x[i] = (y[i] - sum((L[k][i] * x[k] for k in range(i + 1, r)), ca.SX(0))) / L[i][i]
    return ca.vertcat(*x)


def _max_step(x: ca.SX, dx: ca.SX, frac: float) -> ca.SX:
    """Largest step in (0, 1] keeping x + t dx >= (1 - frac) x (x > 0); no division by dx >= 0."""
    return _vmin(ca.vertcat(1.0, frac * x / _max(-dx, 1e-300)))


# min and max as comparisons (inlined in C, unlike libm's fmin/fmax); where NaN matters the
# callers test finiteness separately
def _min(a, b):
    a, b = _broadcast(a, b)
    return ca.if_else(a < b, a, b)


def _max(a, b):
    a, b = _broadcast(a, b)
    return ca.if_else(a > b, a, b)


def _broadcast(a, b) -> tuple[ca.SX, ca.SX]:
    a, b = ca.SX(a), ca.SX(b)
    size = max(a.numel(), b.numel())
    return (ca.repmat(a, size // a.numel(), 1), ca.repmat(b, size // b.numel(), 1))


def _vmin(x: ca.SX) -> ca.SX:
    out = x[0]
    for i in range(1, x.numel()):
        out = _min(x[i], out)
    return out


def _vmax(x: ca.SX) -> ca.SX:
    return -_vmin(-x)


def _all(conditions: ca.SX) -> ca.SX:
    return _product(conditions)


def _product(x: ca.SX) -> ca.SX:
    out = x[0]
    for i in range(1, x.numel()):
        out = out * x[i]
    return out


def _within(x: ca.SX, limit: float) -> ca.SX:
    """1 when every |entry| <= limit; 0 for NaN (NaN compares false; no fmax, which drops NaN)."""
    return _all(ca.fabs(x) <= limit)


def _finite(x: ca.SX) -> ca.SX:
    return _within(x, 1e300)


def _in_box(f: ca.SX, lo: ca.DM, hi: ca.DM, tol: float) -> ca.SX:
    return _all(f >= lo - tol) * _all(f <= hi + tol)


class _BoxIP:
    """One interior-point iteration for min 0.5 ||r(x)||^2 s.t. lo <= g0 + G x <= hi, written
    once for both uses: the (7.6) solve (x = alpha, g = f) and the closest-torque fallback (x = f).
    State: [x, s (2m), z (2m), flag (0 running, 1 converged, 2 failed), iterations]."""

    def __init__(self, nx: int, m: int, opts: RealtimeOptions) -> None:
        self.nx, self.m, self.opts = nx, m, opts
        self.size = nx + 4 * m + 2

    def split(self, state: ca.SX) -> tuple[ca.SX, ...]:
        nx, m = self.nx, self.m
        return (
            state[:nx],
            state[nx : nx + 2 * m],
            state[nx + 2 * m : nx + 4 * m],
            state[nx + 4 * m],
            state[nx + 4 * m + 1],
        )

    def initial(self, x0: ca.SX, c0: ca.SX, margin: ca.SX, mu0: ca.SX) -> ca.SX:
        s0 = _max(c0, margin)
        return ca.vertcat(x0, s0, mu0 / s0, 0, 0)

    def _backtrack(self, g, s, dg, ds, t_max, phi, slope_phi, mu, infeas, nu, residual):
        """Armijo backtracking on the merit phi - mu sum log s + nu ||c - s||_1 along (dg, ds)
        (the primal residual c - s shrinks to (1 - t) of itself on a step t, so the l1 term
        lets steps that restore feasibility pass): the first of t_max * LINE_SEARCH with
        sufficient decrease, else t_max * SHORT_STEP. The full step passes on ~97% of
        iterations; a residual evaluation per trial is the cost of each extra trial."""

        ratio = ds / s

        def merit_change(t: ca.SX) -> ca.SX:
            # sum log(s + t ds) - sum log s as one log of a product of factors in (0.005, inf)
            r = residual(g + t * dg)
            barrier = mu * ca.log(_product(1 + t * ratio))
            return 0.5 * ca.dot(r, r) - phi - barrier - nu * t * infeas

        slope = _min(slope_phi - mu * ca.sum1(ratio) - nu * infeas, 0.0)
        t = t_max * SHORT_STEP
        for fraction in reversed(LINE_SEARCH):
            trial = t_max * fraction
            t = ca.if_else(merit_change(trial) <= 1e-4 * trial * slope, trial, t)
        return t

    def step(self, state: ca.SX, g0: ca.SX, G: ca.SX, lo, hi, residual) -> ca.SX:
        """``residual(g)`` is the residual as a function of the constrained quantity g (the
        forces). The Hessian model is J^T J + G^T diag(c) G with c the positive part of the
        diagonal of sum_i r_i d^2 r_i / dg^2: exact Newton where that curvature is >= 0 (the
        concave spring law under too little stiffness, where plain Gauss-Newton overshoots), and
        Gauss-Newton where it is not. For K_q of (7.1) that second-order term is diagonal in f
        (k_t acts per tendon, the derivative term is linear in f)."""
        x, s, z, flag, it = self.split(state)
        m = self.m
        g = g0 + G @ x
        gs = ca.SX.sym("g", m)
        r_g = residual(gs)
        rr = ca.SX.sym("r", r_g.numel())
        curv_g = ca.diag(ca.hessian(ca.dot(rr, r_g), gs)[0])
        r = ca.substitute(r_g, gs, g)
        curv = _max(ca.substitute(ca.substitute(curv_g, rr, r_g), gs, g), 0.0)
        J = ca.jacobian(r, x)
        phi = 0.5 * ca.dot(r, r)
        grad = J.T @ r
        rp = ca.vertcat(g - lo, hi - g) - s
        rd = grad - G.T @ (z[:m] - z[m:])
        sig = z / s
        L = _cholesky(J.T @ J + G.T @ ca.diag(curv + sig[:m] + sig[m:]) @ G)

        def direction(rc: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
            v = rc / s - sig * rp
            dx = _cholesky_solve(L, -rd + G.T @ (v[:m] - v[m:]))
            Gd = G @ dx
            ds = ca.vertcat(Gd, -Gd) + rp
            return dx, ds, (rc - z * ds) / s

        gap = ca.dot(s, z)
        mu = gap / (2 * m)
        _, ds_a, dz_a = direction(-s * z)
        sa = s + _max_step(s, ds_a, 1.0) * ds_a
        za = z + _max_step(z, dz_a, 1.0) * dz_a
        sigma = _min(1.0, (ca.dot(sa, za) / (2 * m) / mu) ** 3)
        # the centring target stays above a tenth of the gap tolerance: driving s_i z_i far
        # below it (Mehrotra's sigma -> 0) only makes the system ill-conditioned while the
        # Gauss-Newton stationarity is still converging
        target = _max(sigma * mu, 0.1 * self.opts.tol * (1 + phi) / (2 * m))
        dx, ds, dz = direction(target - s * z - ds_a * dz_a)
        frac = _max(TAU_MIN, 1 - mu)
        tp, td = _max_step(s, ds, frac), _max_step(z, dz, frac)
        tp = self._backtrack(
            g,
            s,
            G @ dx,
            ds,
            tp,
            phi,
            ca.dot(grad, dx),
            target,
            ca.sum1(ca.fabs(rp)),
            2 * _vmax(z) + 1e-6,
            lambda gt: ca.substitute(r_g, gs, gt),
        )
        new = ca.vertcat(x + tp * dx, s + tp * ds, z + td * dz)
        measures = ca.vertcat(
            phi,
            _vmax(ca.fabs(rp)),
            _vmax(ca.fabs(rd)) / (1 + _vmax(ca.fabs(grad))),
            gap / (1 + phi),
        )
        converged = (
            (measures[1] <= PRIMAL_TOL)
            * (measures[2] <= self.opts.tol_dual)
            * (measures[3] <= self.opts.tol)
            * _finite(ca.vertcat(phi, rp, rd))
        )
        running = flag == 0
        new_flag = ca.if_else(converged, 1, ca.if_else(_finite(new), 0, 2))
        advance = running * (new_flag == 0)
        nxt = ca.vertcat(
            ca.if_else(advance, new, state[:-2]),
            ca.if_else(running, new_flag, flag),
            it + advance,
        )
        return nxt, measures


class RealtimeFunctions:
    """The CasADi functions of the solver for one model (see the module docstring).

    - ``setup(tau, K_des, q, f_prev, have_prev) -> (data, valid, f_safe)``: K_des column-major;
      ``valid`` is 0 for NaN/Inf, entries beyond ``INPUT_LIMIT`` or an asymmetric K_des;
      ``f_safe`` is f_prev when it is finite and in bounds (and have_prev), else the pretension
      (f_min + f_max) / 2.
    - ``start(data, f_prev, have_prev) -> state``: from f_prev when it is in bounds, else from
      the torque-exact forces nearest mid-range (:func:`forcedist.feasibility.midrange_forces`).
    - ``step(state, data) -> state``; ``finish(state, data) -> (f, code, need_fallback, iters)``;
      ``fallback(data) -> (f, infeasible)``.
    - ``solve(tau, K_des, q, f_prev, have_prev) -> (f, code, iters)``: all of it, unrolled to
      ``max_iter`` steps (``mapaccum``), the fallback selected by ``if_else``; for batches.
    """

    def __init__(
        self,
        model: HandModel,
        formulation: Formulation,
        fopts: StiffnessOptions,
        options: RealtimeOptions,
    ) -> None:
        if fopts.norm != "fro":
            raise UsageError("solver 'realtime' solves (7.6) with norm=fro only (not (7.10))")
        self.model, self.options = model, options
        n, m = model.n, model.m
        r = model.kernel_dim
        lo, hi = ca.DM(model.f_min), ca.DM(model.f_max)
        f_mid = ca.DM(0.5 * (model.f_min + model.f_max))
        self.ip = _BoxIP(r, m, options)
        self.fb = _BoxIP(m, m, options)

        tau, K, q = ca.SX.sym("tau", n), ca.SX.sym("K_des", n * n), ca.SX.sym("q", n)
        f_prev, have_prev = ca.SX.sym("f_prev", m), ca.SX.sym("have_prev")
        Km = ca.reshape(K, n, n)
        sym_ok = _all(ca.vec(ca.fabs(Km - Km.T) <= 1e-12 + 1e-9 * ca.fabs(Km.T)))
        valid = _within(ca.vertcat(tau, K, q), INPUT_LIMIT) * sym_ok
        prev_ok = have_prev * _in_box(f_prev, lo, hi, 0.0)
        f_safe = ca.if_else(prev_ok, f_prev, f_mid)
        if model.constant_coupling:
            pinv, W = (ca.DM(a) for a in model.torque_basis())
            data_parts = [tau, ca.vec(0.5 * (Km + Km.T)), q, pinv @ tau]
        else:
            pinv_s, W_s = kernel_basis(
                model.coupling_matrix(CASADI, q), model.coupling.block_structure
            )
            data_parts = [tau, ca.vec(0.5 * (Km + Km.T)), q, pinv_s @ tau, ca.vec(W_s)]
        data = ca.vertcat(*data_parts)
        self.data_size = data.numel()
        self.setup = _function(
            "fd_setup",
            [tau, K, q, f_prev, have_prev],
            [data, valid, f_safe],
            ["tau", "K_des", "q", "f_prev", "have_prev"],
            ["data", "valid", "f_safe"],
        )

        d = ca.SX.sym("data", self.data_size)
        sizes = np.cumsum([0, n, n * n, n, m, *([] if model.constant_coupling else [m * r])])
        parts = ca.vertsplit(d, sizes.tolist())
        basis = W if model.constant_coupling else ca.reshape(parts[4], m, r)
        params = Params(
            tau_des=parts[0],
            K_des=ca.reshape(parts[1], n, n),
            q=parts[2],
            f0=parts[3],
            basis=basis,
        )

        # (7.6) in kernel coordinates; with a symmetric weight the residual is the n (n + 1) / 2
        # unique entries of W o (K_q - K_des), off-diagonal ones times sqrt 2 (same objective)
        weight = fopts.weight_matrix(n)
        rows, cols = np.triu_indices(n) if np.allclose(weight, weight.T) else np.indices((n, n))
        rows, cols = rows.ravel().tolist(), cols.ravel().tolist()
        factor = ca.DM(
            [
                np.sqrt(2.0) if i != j and np.allclose(weight, weight.T) else 1.0
                for i, j in zip(rows, cols, strict=True)
            ]
        )

        def stiffness(f: ca.SX) -> ca.SX:
            E = formulation.terms(CASADI, model, f, params, fopts).stiffness
            return factor * ca.vertcat(*[E[i, j] for i, j in zip(rows, cols, strict=True)])

        f_s = ca.if_else(prev_ok, f_prev, f_mid)
        a0 = params.basis.T @ (f_s - params.f0)
        g0 = params.f0 + params.basis @ a0
        state0 = self.ip.initial(
            a0,
            ca.vertcat(g0 - lo, hi - g0),
            ca.if_else(prev_ok, WARM_MARGIN, COLD_MARGIN),
            ca.if_else(prev_ok, WARM_MU, COLD_MU),
        )
        self.start = _function(
            "fd_start",
            [d, f_prev, have_prev],
            [state0],
            ["data", "f_prev", "have_prev"],
            ["state"],
        )
        state = ca.SX.sym("state", self.ip.size)
        self.step = _function(
            "fd_step",
            [state, d],
            list(self.ip.step(state, params.f0, params.basis, lo, hi, stiffness)),
            ["state", "data"],
            ["next", "measures"],
        )
        alpha, _, _, flag, it = self.ip.split(state)
        f_raw = params.f0 + params.basis @ alpha
        in_bounds = _in_box(f_raw, lo, hi, PRIMAL_TOL)
        code = ca.if_else(
            flag == 1, SOLVED, ca.if_else(flag == 2, NUMERICAL_FAILURE, ITERATION_LIMIT)
        )
        need_fallback = 1 - in_bounds
        f_out = _min(_max(f_raw, lo), hi)
        self.finish = _function(
            "fd_finish",
            [state, d],
            [f_out, code, need_fallback, it],
            ["state", "data"],
            ["f", "code", "need_fallback", "iterations"],
        )

        # closest torque in bounds: min 0.5 ||(P^T f - tau) / p_max||^2, lo <= f <= hi
        P = model.coupling_matrix(CASADI, params.q)
        scale = 1.0 / ca.mmax(ca.fabs(P))
        fstate = ca.SX.sym("fstate", self.fb.size)
        fb_step = _function(
            "fd_fallback_step",
            [fstate, d],
            [
                self.fb.step(
                    fstate,
                    ca.DM.zeros(m),
                    ca.DM.eye(m),
                    lo,
                    hi,
                    lambda f: scale * (P.T @ f - params.tau_des),
                )[0]
            ],
        )
        fs0 = self.fb.initial(f_mid, ca.vertcat(f_mid - lo, hi - f_mid), 0.0, COLD_MU)
        fs = fb_step.mapaccum(options.fallback_iter)(fs0, ca.repmat(d, 1, options.fallback_iter))
        f_ls = fs[:m, -1]
        f_proj = params.f0 + params.basis @ (params.basis.T @ (f_ls - params.f0))
        proj_ok = _in_box(f_proj, lo, hi, PRIMAL_TOL)
        f_fb = _min(_max(ca.if_else(proj_ok, f_proj, f_ls), lo), hi)
        f_fb = ca.if_else(_finite(f_fb), f_fb, f_mid)
        infeasible = ca.mmax(ca.fabs(P.T @ f_fb - params.tau_des)) > TORQUE_TOL
        self.fallback = _function(
            "fd_fallback", [d], [f_fb, infeasible], ["data"], ["f", "infeasible"]
        )

        # the whole solve without early exit (identical: converged states are fixed points)
        steps = self.step.mapaccum(options.max_iter)
        state_n = steps(state, ca.repmat(d, 1, options.max_iter))[0][:, -1]
        self.solve_fixed = _function(
            "fd_solve_fixed",
            [d, state],
            list(self.finish(state_n, d)),
            ["data", "state"],
            ["f", "code", "need_fallback", "iterations"],
        )

    def run(
        self, tau: np.ndarray, K_des: np.ndarray, q: np.ndarray, f_prev: np.ndarray | None
    ) -> tuple[np.ndarray, int, int]:
        """One solve as the C driver does it: (forces, status code, iterations)."""
        have = 0.0 if f_prev is None else 1.0
        f_prev = np.zeros(self.model.m) if f_prev is None else f_prev
        data, valid, f_safe = self.setup(tau, np.ravel(K_des, order="F"), q, f_prev, have)
        if not valid:
            return np.asarray(f_safe).ravel(), INVALID_INPUT, 0
        state = self.start(data, f_prev, have)
        flag = self.ip.nx + 4 * self.model.m
        for _ in range(self.options.max_iter):
            state, measures = self.step(state, data)
            if float(state[flag]) != 0:
                break
        f, code, need_fallback, iterations = self.finish(state, data)
        code = int(code)
        if need_fallback:
            f, infeasible = self.fallback(data)
            code = INFEASIBLE if infeasible else code
        return np.asarray(f).ravel(), code, int(iterations)


@register(
    "kernel-interior-point",
    aliases=("realtime",),
    formulations=("7.6",),
    options=RealtimeOptions,
    requires=("casadi",),
    summary="(7.6) exactly: Gauss-Newton interior point in the kernel of P^T, fixed iteration cap",
)
class KernelInteriorPoint:
    def __init__(
        self,
        model: HandModel,
        formulation: Formulation,
        fopts: StiffnessOptions,
        options: RealtimeOptions,
    ) -> None:
        self.model = model
        self.functions = RealtimeFunctions(model, formulation, fopts, options)

    def solve(self, request: Request, warm_start: np.ndarray | None) -> Output:
        q = self.model.q_nominal if request.q is None else request.q
        f, code, iterations = self.functions.run(request.tau_des, request.K_des, q, warm_start)
        return Output(f=f, status=STATUS_CODES[code], iterations=iterations)
