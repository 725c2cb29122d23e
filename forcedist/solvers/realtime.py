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

(c: the convex part of the second-order term, see :meth:`_BoxIP.step`) shared by the predictor
and the corrector; fraction-to-boundary steps (s, z stay > 0); one Armijo test of the full step
on a barrier merit; and an infeasible start (s is a separate variable: the primal residual
c(alpha) - s shrinks with each step and vanishes after the first full one, the rows being
linear).

The iteration is written once, as CasADi SX functions built per model:

- ``setup(tau, K_des, q, f_prev, have_prev) -> (data, valid, f_safe)``: input check (NaN, Inf,
  |entry| > ``INPUT_LIMIT`` or an asymmetric K_des are invalid) and the per-call data: f_0 =
  pinv(P^T) tau, and for a position-dependent coupling W from the blocks of P(q) without an SVD
  (:func:`kernel_basis`); for a constant coupling W and pinv(P^T) are constants of the model.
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
- ``fallback(data) -> (f, infeasible, failed)``: the in-bounds forces closest to the torque
  (2-norm), by the same interior-point step on the box in f, a fixed number of iterations (an
  MX ``fold``, a loop in C); torque-exact forces when the torque is feasible.

:meth:`Exported.run` is the driver (input check, start, at most ``max_iter`` steps with the
test, finish, fallback); the exported C driver of :mod:`forcedist.codegen` is the same loop
around the same functions. ``solve_batch`` maps a fixed-count ``fold`` of the same step with the
driver's stopping rule folded in (:func:`_stepper`), so its answers are those of the loop.

Guarantees: exact torque (to rounding) and hard bounds on every answer, in at most ``max_iter``
iterations of fixed size. Not guaranteed: the global optimum (a local method; (7.6) is unimodal on
the built-in models in every measurement so far). The max-norm (7.10) is not handled
(``norm = "max"`` is refused). An infeasible torque returns the in-bounds forces minimising the
2-norm torque error (the LP of :mod:`forcedist.feasibility` minimises the max-abs error; the QP
is what fits in fixed-size generated code).
"""

from __future__ import annotations

from collections.abc import Callable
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

#: the integer status codes of the drivers (Python and C)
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
#: fraction to the boundary: max(TAU_MIN, 1 - mu), mu = s^T z / 2m (IPOPT's rule)
TAU_MIN = 0.995
#: a step that moves the forces by at most this (N, 2-norm) and ends within the gap and
#: primal tolerances ends the iteration (flag 3)
STEP_TOL = 1.0e-4
#: the Armijo test is made on the full step; when it fails the step is cut to this fraction
SHORT_STEP = 1.0 / 16
#: cold start: slack margin (N) and initial complementarity s_i z_i
COLD_MARGIN, COLD_MU = 1.0, 3.0
#: warm start from the previous tick's forces
WARM_MARGIN, WARM_MU = 0.1, 1.0e-3


@dataclass(frozen=True)
class RealtimeOptions:
    max_iter: int = 30  #: cap on interior-point iterations: the bounded worst case
    #: converged when s^T z <= tol (1 + phi), ||dual residual|| <= tol_dual (1 + ||J^T r||) and
    #: ||primal residual|| <= PRIMAL_TOL (2-norms)
    tol: float = 1.0e-10
    tol_dual: float = 1.0e-6
    fallback_iter: int = 30  #: fixed iteration count of the closest-torque QP

    def __post_init__(self) -> None:
        if self.max_iter < 1 or self.fallback_iter < 1:
            raise ValueError("max_iter and fallback_iter must be >= 1")
        if not (self.tol > 0 and self.tol_dual > 0):
            raise ValueError("tol and tol_dual must be > 0")


# -- small SX helpers ------------------------------------------------------------------------
# min and max as comparisons (inlined in C, unlike libm's fmin/fmax); where NaN matters the
# callers test finiteness separately


def _broadcast(a, b) -> tuple[ca.SX, ca.SX]:
    a, b = ca.SX(a), ca.SX(b)
    size = max(a.numel(), b.numel())
    return ca.repmat(a, size // a.numel(), 1), ca.repmat(b, size // b.numel(), 1)


def _min(a, b) -> ca.SX:
    a, b = _broadcast(a, b)
    return ca.if_else(a < b, a, b)


def _max(a, b) -> ca.SX:
    a, b = _broadcast(a, b)
    return ca.if_else(a > b, a, b)


def _vmax(x: ca.SX) -> ca.SX:
    out = x[0]
    for i in range(1, x.numel()):
        out = _max(x[i], out)
    return out


def _product(x: ca.SX) -> ca.SX:
    out = x[0]
    for i in range(1, x.numel()):
        out = out * x[i]
    return out


def _within(x: ca.SX, limit: float) -> ca.SX:
    """1 when every |entry| <= limit; 0 for NaN (NaN compares false)."""
    return _product(ca.fabs(x) <= limit)


def _finite(x: ca.SX) -> ca.SX:
    """1 when the sum of x is finite (NaN and Inf propagate through the sum)."""
    return ca.fabs(ca.sum1(ca.vec(x))) <= 1e300


def _in_box(f: ca.SX, lo: ca.DM, hi: ca.DM, tol: float) -> ca.SX:
    return _product(f >= lo - tol) * _product(f <= hi + tol)


def _clip(f: ca.SX, lo: ca.DM, hi: ca.DM) -> ca.SX:
    return _min(_max(f, lo), hi)


def _max_step(x_inv: ca.SX, dx: ca.SX, frac: ca.SX) -> ca.SX:
    """Largest t in (0, 1] with x + t dx >= (1 - frac) x, for x > 0 given as 1/x."""
    return frac / _max(frac, _vmax(-dx * x_inv))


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


def _function(name: str, inputs: list, outputs: list, *names: list[str]) -> ca.Function:
    """A CasADi Function with common subexpressions merged (each residual evaluation rebuilds
    the model's P(q) and derivative term; ``cse`` shares them)."""
    return ca.Function(name, inputs, outputs, *names, {"cse": True})


def kernel_basis(P: ca.SX, blocks: tuple) -> tuple[ca.SX, ca.SX]:
    """(pinv(P^T), W) for a symbolic m x n P without an SVD. Per block (tendons T, joints J) of a
    block-diagonal P: pinv(B^T) = B (B^T B)^-1 and the projector N = I - B (B^T B)^-1 B^T onto
    ker B^T; W's columns come from N by Gram-Schmidt, pivoting on the largest remaining diagonal
    (a rank-k projector on R^|T| has trace k, so the pivot is >= 1/|T|: never small). ``blocks``
    empty means one block, the whole matrix. B must have full column rank."""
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
        N = ca.SX.eye(len(tendons)) - Bp @ B.T
        for _ in range(len(tendons) - len(joints)):
            col, best = N[:, 0], N[0, 0]
            for i in range(1, len(tendons)):
                better = N[i, i] > best
                col = ca.if_else(better, N[:, i], col)
                best = ca.if_else(better, N[i, i], best)
            w = col / ca.sqrt(best)
            N = N - w @ w.T
            full = ca.SX.zeros(m, 1)
            for a, i in enumerate(tendons):
                full[i] = w[a]
            cols.append(full)
    return pinv, ca.horzcat(*cols)


class _BoxIP:
    """One interior-point iteration for min 0.5 ||r(g)||^2, g = g0 + G x, s.t. lo <= g <= hi,
    written once for both uses: (7.6) (x = alpha, g = f) and the closest-torque fallback
    (x = g = f). State [x, s (2m), z (2m)]."""

    def __init__(self, nx: int, m: int, opts: RealtimeOptions) -> None:
        self.nx, self.m, self.opts = nx, m, opts
        self.size = nx + 4 * m

    def split(self, state: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
        nx, m = self.nx, self.m
        return state[:nx], state[nx : nx + 2 * m], state[nx + 2 * m :]

    def initial(self, x0: ca.SX, c0: ca.SX, margin: ca.SX, mu0: ca.SX) -> ca.SX:
        s0 = _max(c0, margin)
        return ca.vertcat(x0, s0, mu0 / s0)

    def step(
        self, state: ca.SX, g0: ca.SX, G: ca.SX, lo: ca.DM, hi: ca.DM, residual: Callable
    ) -> tuple[ca.SX, ca.SX, ca.SX]:
        """(next, flag, measures); measures = [phi, primal, dual, gap] residuals at ``state``.

        ``residual(g)`` is the residual as a function of the constrained quantity g (the
        forces). The Hessian model is J^T J + G^T diag(c) G with c the positive part of the
        diagonal of sum_i r_i d^2 r_i / dg^2: exact Newton where that curvature is >= 0 (the
        concave spring law under too little stiffness, where plain Gauss-Newton overshoots, as on
        the thumb), Gauss-Newton where it is not. For K_q of (7.1) this second-order term is
        diagonal in f (k_t acts per tendon; the derivative term is linear in f)."""
        x, s, z = self.split(state)
        m, opts = self.m, self.opts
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
        s_inv, z_inv = 1 / s, 1 / z
        sig = z * s_inv
        L = _cholesky(J.T @ J + G.T @ ca.diag(curv + sig[:m] + sig[m:]) @ G)

        def direction(rc: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
            v = rc * s_inv - sig * rp
            dx = _cholesky_solve(L, -rd + G.T @ (v[:m] - v[m:]))
            Gd = G @ dx
            ds = ca.vertcat(Gd, -Gd) + rp
            return dx, ds, (rc - z * ds) * s_inv

        gap = ca.dot(s, z)
        mu = gap / (2 * m)
        _, ds_a, dz_a = direction(-s * z)
        sa = s + _max_step(s_inv, ds_a, 1.0) * ds_a
        za = z + _max_step(z_inv, dz_a, 1.0) * dz_a
        sigma = _min(1.0, (ca.dot(sa, za) / (2 * m) / mu) ** 3)
        # the centring target stays above a tenth of the gap tolerance: driving s_i z_i far
        # below it (Mehrotra's sigma -> 0) only makes the system ill-conditioned while the
        # Gauss-Newton stationarity is still converging
        target = _max(sigma * mu, 0.1 * opts.tol * (1 + phi) / (2 * m))
        dx, ds, dz = direction(target - s * z - ds_a * dz_a)
        frac = _max(TAU_MIN, 1 - mu)
        tp = _max_step(s_inv, ds, frac)
        td = _max_step(z_inv, dz, frac)
        # Armijo on the merit phi - mu sum log s + nu ||c - s||_1 (the primal residual c - s
        # becomes (1 - t) of itself on a step t, so the l1 term lets steps that restore
        # feasibility pass); the barrier change as one log of a product of factors in
        # (0.005, inf). The full step passes on ~97% of iterations.
        ratio = ds * s_inv
        infeas = ca.sum1(ca.fabs(rp))
        nu = 2 * ca.sum1(z) + 1e-6  # an exact-penalty weight needs nu > max z
        slope = _min(ca.dot(grad, dx) - target * ca.sum1(ratio) - nu * infeas, 0.0)
        r_full = ca.substitute(r_g, gs, g + tp * (G @ dx))
        change = (
            0.5 * ca.dot(r_full, r_full)
            - phi
            - target * ca.log(_product(1 + tp * ratio))
            - nu * tp * infeas
        )
        tp = ca.if_else(change <= 1e-4 * tp * slope, tp, SHORT_STEP * tp)
        nxt = ca.vertcat(x + tp * dx, s + tp * ds, z + td * dz)
        # 2-norms (no comparisons, cheaper in C than max-abs; at most sqrt(2m) times larger)
        measures = ca.vertcat(
            phi,
            ca.norm_2(rp),
            ca.norm_2(rd) / (1 + ca.norm_2(grad)),
            gap / (1 + phi),
        )
        converged = (
            (measures[1] <= PRIMAL_TOL)
            * (measures[2] <= opts.tol_dual)
            * (measures[3] <= opts.tol)
            * _finite(ca.vertcat(phi, rp, rd))
        )
        # or converged at ``next``: the Newton step solved the linearised conditions, moved the
        # forces by at most STEP_TOL (2-norm) and leaves complementarity and feasibility in
        # tolerance
        s_new, z_new = s + tp * ds, z + td * dz
        settled = (
            (tp * tp * ca.dot(dx, dx) <= STEP_TOL**2)  # ||G dx|| = ||dx||: G orthonormal
            * ((1 - tp) * measures[1] <= PRIMAL_TOL)
            * (ca.dot(s_new, z_new) <= opts.tol * (1 + phi))
        )
        flag = ca.if_else(converged, 1, ca.if_else(_finite(nxt), ca.if_else(settled, 3, 0), 2))
        return nxt, flag, measures


def _stepper(step: ca.Function, max_iter: int, size: int, name: str) -> ca.Function:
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
    return _function(name, [aug, d], [out], ["aug", "data"], ["next"])


class RequestData:
    """What every exported solver shares: the ``setup`` function (input check, the per-call
    data [tau, vec K_des (symmetrised), q, f_0, vec W (position-dependent coupling only)] and
    the safe forces), the symbolic :class:`Params` read back from a data vector ``d``, the start
    forces, and the closest-torque ``fallback`` (see the module docstring)."""

    def __init__(self, model: HandModel, prefix: str) -> None:
        self.model, self.prefix = model, prefix
        n, m, r = model.n, model.m, model.kernel_dim
        self.lo, self.hi = ca.DM(model.f_min), ca.DM(model.f_max)
        self.f_mid = ca.DM(0.5 * (model.f_min + model.f_max))
        tau, K, q = ca.SX.sym("tau", n), ca.SX.sym("K_des", n * n), ca.SX.sym("q", n)
        self.f_prev, self.have_prev = ca.SX.sym("f_prev", m), ca.SX.sym("have_prev")
        Km = ca.reshape(K, n, n)
        symmetric = _product(ca.vec(ca.fabs(Km - Km.T) <= 1e-12 + 1e-9 * ca.fabs(Km.T)))
        valid = _within(ca.vertcat(tau, K, q), INPUT_LIMIT) * symmetric
        #: the previous forces are used (warm start, safe output) only when in bounds
        self.prev_ok = (self.have_prev != 0) * _in_box(self.f_prev, self.lo, self.hi, 0.0)
        parts = [tau, ca.vec(0.5 * (Km + Km.T)), q]
        if model.constant_coupling:
            pinv, W = (ca.DM(a) for a in model.torque_basis())
            parts.append(pinv @ tau)
        else:
            pinv_q, W_q = kernel_basis(
                model.coupling_matrix(CASADI, q), model.coupling.block_structure
            )
            parts += [pinv_q @ tau, ca.vec(W_q)]
        data = ca.vertcat(*parts)
        self.size = data.numel()
        self.setup = _function(
            f"{prefix}_setup",
            [tau, K, q, self.f_prev, self.have_prev],
            [data, valid, ca.if_else(self.prev_ok, self.f_prev, self.f_mid)],
            ["tau", "K_des", "q", "f_prev", "have_prev"],
            ["data", "valid", "f_safe"],
        )
        self.d = ca.SX.sym("data", self.size)
        split = np.cumsum([0, n, n * n, n, m, *([] if model.constant_coupling else [m * r])])
        p = ca.vertsplit(self.d, split.tolist())
        self.params = Params(
            tau_des=p[0],
            K_des=ca.reshape(p[1], n, n),
            q=p[2],
            f0=p[3],
            basis=W if model.constant_coupling else ca.reshape(p[4], m, r),
        )
        #: the start forces: the previous ones when in bounds, else mid-range (projected onto
        #: the torque by the callers: midrange_forces of :mod:`forcedist.feasibility`)
        self.f_start = ca.if_else(self.prev_ok, self.f_prev, self.f_mid)

    def forces(self, alpha: ca.SX) -> ca.SX:
        """f = f_0 + W alpha (7.7)."""
        return self.params.f0 + self.params.basis @ alpha

    def fallback(self, options: RealtimeOptions) -> ca.Function:
        """``fallback(data) -> (f, infeasible, failed)``: min 0.5 ||(P^T f - tau) / max|P|||^2
        s.t. f_min <= f <= f_max by ``fallback_iter`` interior-point iterations from mid-range,
        then projected onto the torque when that stays in bounds."""
        model, params, m = self.model, self.params, self.model.m
        lo, hi, f_mid, d = self.lo, self.hi, self.f_mid, self.d
        ip = _BoxIP(m, m, options)
        P = model.coupling_matrix(CASADI, params.q)
        scale = 1.0 / _vmax(ca.vec(ca.fabs(P)))
        fstate = ca.SX.sym("fstate", ip.size)
        fb_step = _function(
            f"{self.prefix}_fallback_step",
            [fstate, d],
            list(
                ip.step(
                    fstate,
                    ca.DM.zeros(m),
                    ca.DM.eye(m),
                    lo,
                    hi,
                    lambda f: scale * (P.T @ f - params.tau_des),
                )
            ),
        )
        iterate = _stepper(fb_step, options.fallback_iter, ip.size, f"{self.prefix}_fallback_it")
        f_ls = ca.SX.sym("f_ls", m)
        f_proj = self.forces(params.basis.T @ (f_ls - params.f0))
        f_fb = _clip(ca.if_else(_in_box(f_proj, lo, hi, PRIMAL_TOL), f_proj, f_ls), lo, hi)
        failed = 1 - _finite(f_fb)
        f_fb = ca.if_else(failed, f_mid, f_fb)
        infeasible = _vmax(ca.fabs(P.T @ f_fb - params.tau_des)) > TORQUE_TOL
        post = _function(f"{self.prefix}_fallback_post", [f_ls, d], [f_fb, infeasible, failed])
        # an MX graph, so that the fixed-count fold stays a loop in the generated C
        d_mx = ca.MX.sym("data", self.size)
        aug0 = ca.DM(ca.vertcat(ip.initial(f_mid, ca.vertcat(f_mid - lo, hi - f_mid), 0, 1), 0, 0))
        n_calls = options.fallback_iter + 1
        aug = iterate.fold(n_calls)(aug0, ca.repmat(d_mx, 1, n_calls))
        return ca.Function(
            f"{self.prefix}_fallback",
            [d_mx],
            post(aug[:m], d_mx),
            ["data"],
            ["f", "infeasible", "failed"],
        )


class Exported:
    """The protocol of an exportable solver, and its driver :meth:`run` (the exported C driver
    is the same loop). Subclasses set ``model``, ``max_iter``, ``state_size``, ``data_size`` and
    the functions ``setup``, ``start(data, f_prev, have_prev) -> state``,
    ``step(state, data) -> (next, flag, ...)`` (flag 0 go on, 1 converged: ``state`` is the
    answer, 3 converged: ``next`` is the answer, 2 ``next`` not finite),
    ``finish(state, data) -> (f, need_fallback, solved)``
    (``solved``: the solver's own final test, for solvers without an early convergence test)
    and ``fallback(data) -> (f, infeasible, failed)``."""

    model: HandModel
    max_iter: int
    state_size: int
    data_size: int
    setup: ca.Function
    start: ca.Function
    step: ca.Function
    finish: ca.Function
    fallback: ca.Function

    def functions(self) -> list[ca.Function]:
        """The functions the C driver calls."""
        return [self.setup, self.start, self.step, self.finish, self.fallback]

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
            if k == self.max_iter:
                break
            if flag == 2:
                code = NUMERICAL_FAILURE
                break
            state, k = nxt, k + 1
            if flag == 3:
                code = SOLVED
                break
        f, need_fallback, solved = self.finish(state, data)
        f, code = self._conclude(
            data, np.asarray(f).ravel(), code, bool(need_fallback), bool(solved)
        )
        return f, code, k

    def _conclude(
        self, data: ca.DM, f: np.ndarray, code: int, need_fallback: bool, solved: bool
    ) -> tuple[np.ndarray, int]:
        """The status from the loop's code and the final test; the fallback when needed."""
        if solved and code == ITERATION_LIMIT:
            code = SOLVED
        if need_fallback:
            f, infeasible, failed = (np.asarray(a).ravel() for a in self.fallback(data))
            if failed[0]:
                code = NUMERICAL_FAILURE
            elif infeasible[0]:
                code = INFEASIBLE
            elif code == SOLVED:
                code = ITERATION_LIMIT
        return f, code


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
        self.ip = _BoxIP(model.kernel_dim, model.m, options)
        self.state_size, self.data_size = self.ip.size, rd.size
        d, params, lo, hi = rd.d, rd.params, rd.lo, rd.hi
        self.setup = rd.setup

        a0 = params.basis.T @ (rd.f_start - params.f0)
        g0 = rd.forces(a0)
        self.start = _function(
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
        stiffness = _stiffness_residual(model, formulation, fopts, params)
        self.step = _function(
            f"{prefix}_step",
            [state, d],
            list(self.ip.step(state, params.f0, params.basis, lo, hi, stiffness)),
            ["state", "data"],
            ["next", "flag", "measures"],
        )
        f_raw = rd.forces(self.ip.split(state)[0])
        self.finish = _function(
            f"{prefix}_finish",
            [state, d],
            [_clip(f_raw, lo, hi), 1 - _in_box(f_raw, lo, hi, PRIMAL_TOL), 0],
            ["state", "data"],
            ["f", "need_fallback", "solved"],
        )
        self.fallback = rd.fallback(options)
        self.iterate = _stepper(self.step, options.max_iter, self.ip.size, f"{prefix}_iterate")
        aug = ca.SX.sym("aug", self.ip.size + 2)
        n_calls = options.max_iter + 1
        self.iterate_all = _function(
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
        codes = np.where(
            flags == 1, SOLVED, np.where(flags == 2, NUMERICAL_FAILURE, ITERATION_LIMIT)
        )
        f, need_fallback, _ = self.finish.map(B, "thread", threads)(aug[:size], data)
        F = np.asarray(f).T.copy()
        data_np = np.asarray(data)
        for i in np.flatnonzero(np.asarray(need_fallback).ravel()):  # rare: one by one
            F[i], codes[i] = self._conclude(data_np[:, i], F[i], codes[i], True, False)
        bad = np.flatnonzero(np.asarray(valid).ravel() == 0)
        F[bad], codes[bad], ks[bad] = np.asarray(f_safe).T[bad], INVALID_INPUT, 0
        return F, codes, ks


def _stiffness_residual(
    model: HandModel, formulation: Formulation, fopts: StiffnessOptions, params: Params
) -> Callable[[ca.SX], ca.SX]:
    """r(f) with 0.5 ||r||^2 the (7.6) objective: the formulation's W o (K_q - K_des); with a
    symmetric weight only the n (n + 1) / 2 unique entries, off-diagonal ones times sqrt 2."""
    weight = fopts.weight_matrix(model.n)
    symmetric = np.allclose(weight, weight.T)
    rows, cols = np.triu_indices(model.n) if symmetric else np.indices((model.n,) * 2)
    pairs = list(zip(rows.ravel().tolist(), cols.ravel().tolist(), strict=True))
    factor = ca.DM([np.sqrt(2.0) if symmetric and i != j else 1.0 for i, j in pairs])

    def residual(f: ca.SX) -> ca.SX:
        E = formulation.terms(CASADI, model, f, params, fopts).stiffness
        return factor * ca.vertcat(*[E[i, j] for i, j in pairs])

    return residual


@register(
    "kernel-interior-point",
    aliases=("realtime",),
    formulations=("7.6",),
    options=RealtimeOptions,
    requires=("casadi",),
    summary="(7.6) exactly: interior point in the kernel of P^T, fixed iteration cap (C export)",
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

    def solve_batch(self, requests: list[Request]) -> tuple[np.ndarray, list[Status]]:
        """Forces (B x m) and statuses of validated requests, cold-started, in mapped calls on
        two threads; the same answers as :meth:`solve` one at a time."""
        F, codes, _ = self.functions.run_batch(*batch_arrays(self.model, requests))
        return F, [STATUS_CODES[c] for c in codes]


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
