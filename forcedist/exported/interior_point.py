"""The primal-dual interior-point iteration of the exported solvers (:class:`BoxIP`), written
once for (7.6) in the kernel coordinates and for the closest-torque fallback, and its
tolerances (its options: :mod:`.options`; the method: :mod:`forcedist.exported.realtime`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca

from forcedist.exported.options import RealtimeOptions
from forcedist.exported.sx import (
    KernelFrame,
    Sym,
    at_least,
    cholesky,
    cholesky_solve,
    decide_above,
    finite,
    kernel_frame,
    max_step,
    maximum,
    minimum,
    product,
    ratio_step,
    vmax,
)

#: primal tolerance (N): the final clip to the bounds moves a force by at most this
PRIMAL_TOL = 1.0e-9
#: fraction to the boundary: max(TAU_MIN, 1 - mu), mu = s^T z / 2m (IPOPT's rule)
TAU_MIN = 0.995
#: the (7.6) iteration's (:class:`BoxIP`): max(KERNEL_TAU_MIN, 1 - mu / (1 + phi)), relative
#: to the objective as its gap test is; nearer 1 than TAU_MIN, so that an active bound's
#: slack may shrink 1000-fold a step: median iterations 6 -> 5 on awiwi-index's random suite
KERNEL_TAU_MIN = 0.999
#: the active set's step test (:mod:`.active_set`): its Newton step at a converged state moves
#: the forces by at most this (N, 2-norm)
STEP_TOL = 1.0e-4
#: a step of the interior point that moves the forces by at most this (N, 2-norm) and ends
#: within the gap and primal tolerances ends the iteration (flag 3: settled, the next state
#: is the answer), so no further call only finds the convergence there (flag 1). 1e-4 left
#: that call on 39 % of awiwi-index's warm trajectory ticks (3.22 step calls a tick against
#: 2.82 at 3e-2, whose settled ticks then all pass the full test; 5.57 against 5.20 a random
#: request); against 1e-4 the answers of the random and trajectory suites of awiwi-index,
#: awiwi-thumb, the sheath hand and finger-3t moved by at most 0.011 N and their (7.6)
#: objective by at most 1.2e-8 relative (1e-1: 1.3e-7), far inside the gap tolerance REL_GAP
SETTLE_STEP = 3.0e-2
#: cold start: slack margin (N) and initial complementarity s_i z_i
COLD_MARGIN, COLD_MU = 1.0, 3.0
#: warm start from the previous tick's forces
WARM_MARGIN, WARM_MU = 0.1, 1.0e-3
#: the Armijo test is made on the full step; when it fails the step is cut to this fraction
SHORT_STEP = 1.0 / 16
#: ``local(y, g) -> (r_y, p, p_g)``: a model of the residual near the forces g, as an
#: expression r_y in symbols y (the forces) and p (its parameters) with the residual's value
#: and first two derivatives at y = g, p = p_g. :meth:`BoxIP.step` differentiates r_y in y, then
#: substitutes (g, p_g): what p_g costs is paid once, and nothing in it is differentiated.
LocalResidual = Callable[[ca.SX, ca.SX], tuple[ca.SX, ca.SX, ca.SX]]


class BoxIP:
    """One interior-point iteration for min 0.5 ||r(g)||^2, g = g0 + G x, s.t. lo <= g <= hi,
    written once for both uses: (7.6) (x = alpha, g = f) and the closest-torque fallback
    (x = g = f). State [x, s (2m), z (2m)]."""

    def __init__(self, nx: int, m: int, opts: RealtimeOptions) -> None:
        self.nx, self.m, self.opts = nx, m, opts
        self.size = nx + 4 * m

    def split(self, state: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
        nx, m = self.nx, self.m
        return state[:nx], state[nx : nx + 2 * m], state[nx + 2 * m :]

    def start(
        self,
        x0: Sym,
        g0: ca.SX,
        lo: ca.DM,
        hi: ca.DM,
        warm: ca.SX,
        held: ca.SX,
        x_in: ca.SX,
        g_in: ca.SX,
    ) -> ca.SX:
        """The start at x0 (forces g0): slacks the distances to the bounds, at least a margin,
        and duals for a complementarity s_i z_i; both smaller when ``warm`` (from a previous
        tick's forces). ``held`` (the tendons expected on their bounds) and the interior point
        x_in (forces g_in) are not used: the interior point starts anywhere."""
        s0 = maximum(ca.vertcat(g0 - lo, hi - g0), ca.if_else(warm, WARM_MARGIN, COLD_MARGIN))
        return ca.vertcat(x0, s0, ca.if_else(warm, WARM_MU, COLD_MU) / s0)

    def step(
        self,
        state: ca.SX,
        g0: ca.SX | ca.DM,
        G: ca.SX | ca.DM,
        lo: ca.DM,
        hi: ca.DM,
        residual: Callable[[ca.SX], ca.SX],
        local: LocalResidual | None = None,
    ) -> tuple[ca.SX, ca.SX, ca.SX]:
        """(next, flag, measures); measures = [phi, primal, dual, gap] residuals at ``state``
        (primal: the 1-norm of c(x) - s).

        ``residual(g)`` is the residual as a function of the constrained quantity g (the
        forces), evaluated at the trial point of the Armijo test; ``local`` its Taylor model
        (:data:`LocalResidual`); the Hessian model J^T J + B^T diag(curv) B of
        :func:`residual_model`, plus the barrier terms, in the coordinates of the basis B of
        the step's :class:`.KernelFrame` (:func:`.sx.kernel_frame`: sparse for a constant
        coupling), the state's x in G's."""
        x, s, z = self.split(state)
        opts = self.opts
        frame = kernel_frame(G)
        k = BarrierSystem.at(frame, g0 + frame.B @ frame.coords(x), s, z, lo, hi, residual, local)
        dy, Gd, ds, dz, target, mu = predictor_corrector(k, opts.tol)
        frac = maximum(KERNEL_TAU_MIN, 1 - mu / (1 + k.phi))
        ratio = ds * k.s_inv  # shared by the step length and the merit's barrier term
        tp = armijo(k, dy, Gd, ratio, ratio_step(ratio, frac), target)
        td = max_step(1 / z, dz, frac)
        dx = frame.step(dy)
        s_new, z_new = s + tp * ds, z + td * dz
        nxt = ca.vertcat(x + tp * dx, s_new, z_new)
        # the primal residual's 1-norm (summed for the merit too), the others' 2-norms (no
        # comparisons, cheaper in C than max-abs; at most sqrt(2m) times larger)
        measures = ca.vertcat(
            k.phi,
            k.infeas,
            frame.norm(k.rd) / (1 + frame.norm(k.grad)),
            ca.dot(s, z) / (1 + k.phi),
        )
        converged = (
            (measures[1] <= PRIMAL_TOL)
            * (measures[2] <= opts.tol_dual)
            * (measures[3] <= opts.tol)
            * finite(ca.vertcat(k.phi, k.rp, k.rd))
        )
        # or converged at ``next``: the Newton step solved the linearised conditions, moved the
        # forces by at most SETTLE_STEP (2-norm) and leaves complementarity and feasibility in
        # tolerance
        settled = (
            (tp * tp * ca.dot(dx, dx) <= SETTLE_STEP**2)  # ||G dx|| = ||dx||: G orthonormal
            * ((1 - tp) * measures[1] <= PRIMAL_TOL)
            * (ca.dot(s_new, z_new) <= opts.tol * (1 + k.phi))
        )
        flag = ca.if_else(converged, 1, ca.if_else(finite(nxt), ca.if_else(settled, 3, 0), 2))
        return nxt, flag, measures


@dataclass(frozen=True)
class BarrierSystem:
    """The primal-dual Newton system of one interior-point iteration at the forces g, slacks
    s and duals z, in the coordinates y of the step's :class:`.KernelFrame` (basis B): the
    Gauss-Newton model of :func:`residual_model` plus the barrier terms, factorised once."""

    B: ca.SX | ca.DM
    s: ca.SX
    z: ca.SX
    phi: ca.SX  #: 0.5 ||r||^2 at g
    grad: ca.SX  #: J^T r
    rp: ca.SX  #: the primal residual [g - lo; hi - g] - s
    rd: ca.SX  #: the dual residual grad - B^T (z_lo - z_hi)
    s_inv: ca.SX
    sig: ca.SX  #: z / s
    L: list[list[ca.SX]]  #: Cholesky factor of J^T J + B^T diag(curv + sig_lo + sig_hi) B
    g: ca.SX
    r_at: Callable[[ca.SX], ca.SX] | None  #: the residual at other forces (None: no model)

    @staticmethod
    def at(
        frame: KernelFrame,
        g: ca.SX,
        s: ca.SX,
        z: ca.SX,
        lo: ca.DM,
        hi: ca.DM,
        residual: Callable[[ca.SX], ca.SX],
        local: LocalResidual | None,
    ) -> BarrierSystem:
        r, J, curv, r_at = residual_model(g, frame.B, lo, residual, local)
        phi = 0.5 * ca.dot(r, r)
        return BarrierSystem._of(frame.B, g, s, z, lo, hi, phi, J.T @ r, J.T @ J, curv, r_at)

    @staticmethod
    def separable(
        frame: KernelFrame,
        g: ca.SX,
        s: ca.SX,
        z: ca.SX,
        lo: ca.SX | ca.DM,
        hi: ca.SX | ca.DM,
        scale: ca.SX,
        grad_g: ca.SX,
        curv: ca.SX,
    ) -> BarrierSystem:
        """The system of a separable convex objective sum_i q_i(g_i) with gradient ``grad_g``
        and curvature ``curv`` >= 0 at g (the box certificate's subproblem,
        :mod:`.box_certificate`): Newton's model, no residual (``phi``: ``scale``, the size of
        the objective that floors the centring target; no trial point)."""
        grad = frame.B.T @ grad_g
        return BarrierSystem._of(frame.B, g, s, z, lo, hi, scale, grad, 0, curv, None)

    @staticmethod
    def _of(
        B: ca.SX | ca.DM,
        g: ca.SX,
        s: ca.SX,
        z: ca.SX,
        lo: ca.SX | ca.DM,
        hi: ca.SX | ca.DM,
        phi: ca.SX,
        grad: ca.SX,
        JtJ: ca.SX | int,
        curv: ca.SX,
        r_at: Callable[[ca.SX], ca.SX] | None,
    ) -> BarrierSystem:
        """The system with the Hessian model JtJ + B^T diag(curv + z / s) B."""
        m = g.numel()
        s_inv = 1 / s
        sig = z * s_inv
        L = cholesky(JtJ + B.T @ ca.diag(curv + sig[:m] + sig[m:]) @ B)
        rp = ca.vertcat(g - lo, hi - g) - s
        rd = grad - B.T @ (z[:m] - z[m:])
        return BarrierSystem(B, s, z, phi, grad, rp, rd, s_inv, sig, L, g, r_at)

    @property
    def infeas(self) -> ca.SX:
        """||rp||_1."""
        return ca.sum1(ca.fabs(self.rp))

    def direction(self, rc_s: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
        """(dy, B dy, ds, dz) for the complementarity residual rc = rc_s s."""
        m = self.g.numel()
        v = rc_s - self.sig * self.rp
        dy = cholesky_solve(self.L, -self.rd + self.B.T @ (v[:m] - v[m:]))
        Gd = self.B @ dy
        ds = ca.vertcat(Gd, -Gd) + self.rp
        return dy, Gd, ds, rc_s - self.sig * ds


def predictor_corrector(k: BarrierSystem, tol: float) -> tuple[ca.SX, ...]:
    """(dy, B dy, ds, dz, target, mu): Mehrotra's predictor-corrector direction, centred on
    the complementarity target sigma mu, sigma = (mu_affine / mu)^3."""
    s, z, m = k.s, k.z, k.g.numel()
    mu = ca.dot(s, z) / (2 * m)
    # the affine predictor: dz_a = -z (1 + ds_a / s), so both its step lengths come from the
    # one ratio ds_a / s
    ds_a = k.direction(-z)[2]
    ratio_a = ds_a * k.s_inv
    dz_a = -z * (1 + ratio_a)
    sa = s + ratio_step(ratio_a, 1.0) * ds_a
    za = z + dz_a / (1 + maximum(vmax(ratio_a), 0.0))  # ratio_step(-1 - ratio_a, 1)
    sigma = minimum(1.0, (ca.dot(sa, za) / (2 * m) / mu) ** 3)
    # the centring target stays above a tenth of the gap tolerance: driving s_i z_i far
    # below it (Mehrotra's sigma -> 0) only makes the system ill-conditioned while the
    # Gauss-Newton stationarity is still converging
    target = maximum(sigma * mu, 0.1 * tol * (1 + k.phi) / (2 * m))
    return (*k.direction((target - ds_a * dz_a) * k.s_inv - z), target, mu)


def armijo(k: BarrierSystem, dy: ca.SX, Gd: ca.SX, ratio: ca.SX, tp: ca.SX, target: ca.SX) -> ca.SX:
    """The primal step: ``tp``, or ``SHORT_STEP`` of it when it fails the Armijo test on the
    merit phi - mu sum log s + nu ||c - s||_1 (the primal residual c - s becomes (1 - t) of
    itself on a step t, so the l1 term lets steps that restore feasibility pass); the barrier
    change as one log of a product of factors in (0.005, inf) (ratio = ds / s). The full step
    passes on ~97% of iterations."""
    assert k.r_at is not None, "a residual model's system"
    nu = 2 * ca.sum1(k.z) + 1e-6  # an exact-penalty weight needs nu > max z
    slope = minimum(ca.dot(k.grad, dy) - target * ca.sum1(ratio) - nu * k.infeas, 0.0)
    r_full = k.r_at(k.g + tp * Gd)
    change = (
        0.5 * ca.dot(r_full, r_full)
        - k.phi
        - target * ca.log(product(1 + tp * ratio))
        - nu * tp * k.infeas
    )
    return ca.if_else(change <= 1e-4 * tp * slope, tp, SHORT_STEP * tp)


def residual_model(
    g: ca.SX,
    B: ca.SX | ca.DM,
    lo: ca.DM,
    residual: Callable[[ca.SX], ca.SX],
    local: LocalResidual | None,
) -> tuple[ca.SX, ca.SX, ca.SX, Callable[[ca.SX], ca.SX]]:
    """(r, J, curv, r_at) at the forces g, the Gauss-Newton model of the local iterations
    (:class:`BoxIP`, :class:`.BoxActiveSet`) in the coordinates of the basis B of the step's
    :class:`.KernelFrame`: the residual r(g), its Jacobian J = dr/dg B, the
    positive part curv of the diagonal of sum_i r_i d^2 r_i / dg^2 (the convex part of the
    second-order term, so the Hessian model J^T J + B^T diag(curv) B is exact Newton where
    that curvature is >= 0, as for the concave spring law under too little stiffness where
    plain Gauss-Newton overshoots (the thumb), and Gauss-Newton where it is not; for K_q of
    (7.1) the second-order term is diagonal in f: k_t acts per tendon and the derivative term
    is linear in f), and ``r_at(h)``, the plain
    residual at other forces h (the trial point of an Armijo test). Value, Jacobian and
    curvature come from ``local`` if given (:data:`LocalResidual`, so no spring law is
    differentiated), else from ``residual``.

    Both are taken at the forces held at f_min from below (``lo``; :func:`.sx.at_least`: g
    itself in the force range), where a spring law's branches for lower forces are decided
    away (:func:`.sx.decide_above`): only an iterate that is not yet primal feasible (an
    infeasible start) has a force below f_min, and its model is then that of the nearest
    forces >= f_min."""
    gs, u = ca.SX.sym("g", B.shape[0]), ca.SX.sym("u", B.shape[0])
    g_lo = at_least(g, lo)
    # residual(gs), not of g: its derivative term differentiates in q with f held fixed,
    # and g or the trial point may depend on q through the data
    r_plain = decide_above(residual(gs), gs, lo)
    if local is None:
        r_g, p, p_g = r_plain, ca.SX(0, 1), ca.SX(0, 1)
    else:
        r_g, p, p_u = local(gs, u)
        p_g = ca.substitute(decide_above(p_u, u, lo), u, g_lo)
    rr = ca.SX.sym("r", r_g.numel())
    curv_g = ca.substitute(ca.diag(ca.hessian(ca.dot(rr, r_g), gs)[0]), rr, r_g)
    r, dr_dg, curv = ca.substitute(
        [r_g, ca.jacobian(r_g, gs), curv_g], [ca.vertcat(gs, p)], [ca.vertcat(g_lo, p_g)]
    )
    return (
        r,
        dr_dg @ B,
        maximum(curv, 0.0),
        lambda h: ca.substitute(r_plain, gs, at_least(h, lo)),
    )


__all__ = [
    "COLD_MARGIN",
    "COLD_MU",
    "KERNEL_TAU_MIN",
    "PRIMAL_TOL",
    "SETTLE_STEP",
    "SHORT_STEP",
    "STEP_TOL",
    "TAU_MIN",
    "WARM_MARGIN",
    "WARM_MU",
    "BarrierSystem",
    "BoxIP",
    "LocalResidual",
    "armijo",
    "predictor_corrector",
    "residual_model",
]
