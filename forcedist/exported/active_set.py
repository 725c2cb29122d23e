"""The primal active-set iteration of the exported solvers (:class:`BoxActiveSet`), the
alternative to the interior point :class:`.BoxIP` for (7.6) in the kernel coordinates:

    min_x 0.5 ||r(g)||^2,  g = g0 + G x  (G orthonormal),  lo <= g <= hi

State [x, w, mu]: w (m entries in {-1, 0, +1}) is the working set, tendon i held at its lower
bound (-1), free (0) or held at its upper bound (+1); mu the multipliers of the held rows. One
iteration, fixed size (masks and ``if_else``, no data-dependent loops):

1. the Gauss-Newton model of :func:`.residual_model` (H = J^T J + G^T diag(curv) G, computed
   in the step's sparse :class:`.KernelFrame` as :meth:`.BoxIP.step` does, gradient
   J^T r) and the Newton step with the held rows moved onto their bounds, (G dx)_i = b_i
   (b_i the held tendon's distance to its bound: 0 once there; the rows are linear, so a full
   step meets them, and an infeasible start holds its violated tendons, a phase 1), by an
   augmented Lagrangian on the held rows: one r x r Cholesky solve of
   H + rho G^T diag(held) G with the previous multipliers; at its fixed point the held rows are
   met exactly (rho = ``RHO`` times the model's scale leaves them about lambda / rho off after
   a tendon is added, met on the next iteration);
2. the multipliers lambda_i = -w_i mu_i (>= 0 at a KKT point): the held tendon on its bound
   of the most negative one is released, without a step (not waiting for a stationary point
   of the working set: measured, that takes fewer iterations, and no cycling was seen on the
   bench's suites);
3. a ratio test on the free tendons (the first bound the step meets joins the working set)
   and an Armijo test of phi + nu ||b||_1 on the step (cut to ``SHORT_STEP`` when it fails,
   then no tendon is added).

Flags as for :meth:`.BoxIP.step`. Converged at ``state`` (1): in bounds, the held tendons on
their bounds (``PRIMAL_TOL``, 1-norm), ||grad - G^T mu|| <= tol_dual (1 + ||grad||), every
lambda >= -tol_dual (1 + ||grad||) (the KKT conditions with the held tendons as the active
bounds) and a Newton step of at most ``STEP_TOL`` (where the model is flat a small gradient
can be far from the stationary point: the thumb). Converged at ``next`` (3): a full step of
at most ``STEP_TOL`` that meets the held rows, nothing released or added, every lambda in
tolerance. When the held rows cannot be met (the step leaves them where they are:
inconsistent), the held tendons inside their bounds are released, without a step (a guess of
the working set that does not fit, such as a degenerate vertex of the previous tick); when
only violated ones are left (an infeasible torque, as a rule) the iteration stops (2) at
``state``, which is not primal feasible, so the driver runs the closest-torque fallback at
once instead of spending the budget. Flag 2 also when ``next`` is not finite.

The starts (:meth:`BoxActiveSet.start`) begin in bounds where they can (moved towards the
mid-range point by a ratio test) and hold the tendons expected on their bounds: on a
trajectory the previous tick's (measured on the first 300 ticks of awiwi-index's trajectory
suite: a median of three step evaluations a tick, two steps and the final test, against six
cold); for a further
start the tendons bounding its ray, so that each further start explores a face of the force
polytope of its own (without that, the thumb's multimodal suite missed one optimum in 60).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca

from forcedist.exported.interior_point import (
    PRIMAL_TOL,
    SHORT_STEP,
    STEP_TOL,
    LocalResidual,
    residual_model,
)
from forcedist.exported.options import RealtimeOptions
from forcedist.exported.sx import (
    KernelFrame,
    Sym,
    argmin,
    cholesky,
    cholesky_solve,
    finite,
    in_box,
    kernel_frame,
    maximum,
    minimum,
    vmax,
)

#: relative regularisation of the Hessian model (J^T J can be singular on the working set's
#: null space)
REG = 1.0e-12
#: the penalty of the held rows relative to the Hessian model's trace
RHO = 1.0e10


class BoxActiveSet:
    """One primal active-set iteration for min 0.5 ||r(g)||^2, g = g0 + G x, lo <= g <= hi
    (see the module docstring). State [x, w (m), mu (m)]."""

    def __init__(self, nx: int, m: int, opts: RealtimeOptions) -> None:
        self.nx, self.m, self.opts = nx, m, opts
        self.size = nx + 2 * m

    def split(self, state: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
        nx, m = self.nx, self.m
        return state[:nx], state[nx : nx + m], state[nx + m :]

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
        """The start at x0 (forces g0), moved towards x_in (forces g_in, the mid-range point)
        just far enough to be in bounds when x_in is (a ratio test); holding the tendons still
        out of bounds there (phase 1) and those where ``held`` is -1 (at f_min) or +1 (at
        f_max), the tendons expected on their bounds (the previous tick's working set, or the
        face a further start lies near); mu = 0."""
        low, high = g0 < lo, g0 > hi
        gap = ca.if_else(low, lo - g0, ca.if_else(high, g0 - hi, 0.0))
        toward = ca.if_else(low, g_in - g0, ca.if_else(high, g0 - g_in, 1.0))
        theta = vmax(ca.if_else(low + high, gap / ca.if_else(toward > 0, toward, 1.0), 0.0))
        theta = ca.if_else(in_box(g_in, lo, hi, 0.0) * (theta <= 1), theta, 0.0)
        x = x0 + theta * (x_in - x0)
        g = g0 + theta * (g_in - g0)
        below = ca.if_else(g < lo, 1, held < 0)
        above = ca.if_else(g > hi, 1, held > 0)
        return ca.vertcat(x, above * (1 - below) - below, ca.SX.zeros(self.m))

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
        """(next, flag, measures); measures = [phi, primal, dual, min lambda] at ``state``
        (``residual`` and ``local`` as for :meth:`.BoxIP.step`)."""
        x, w, mu = self.split(state)
        frame = kernel_frame(G)
        n = newton_step(frame, g0 + frame.B @ frame.coords(x), w, mu, lo, hi, residual, local)
        scale = 1 + frame.norm(n.grad)
        tol_lam = -self.opts.tol_dual * scale
        worst, pick, release = release_test(n, w, tol_lam)
        t, add = ratio_test(n, lo, hi)
        reset, stalled, violated = inconsistency(n, lo, hi, release)
        keep = 1 - release - reset
        t = ca.if_else(keep, t, 0.0)
        accept = armijo(n, t)
        index = ca.DM(range(self.m))
        w_next = ca.if_else(
            (index == pick) * release + reset * (1 - violated),
            0.0,
            ca.if_else((index == add) * accept * keep, ca.if_else(n.Gd > 0, 1.0, -1.0), w),
        )
        t_taken = ca.if_else(accept, t, SHORT_STEP * t)
        nxt = ca.vertcat(
            x + t_taken * frame.step(n.dy),
            w_next,
            ca.if_else((w_next == 0) + reset, 0.0, n.mu),
        )
        primal, dual = kkt_residuals(frame, n, lo, hi, scale)
        small = ca.dot(frame.step(n.dy), frame.step(n.dy)) <= STEP_TOL**2
        # the step bound too: where the model is flat a small gradient can still be far from
        # the stationary point (the thumb)
        converged = (
            (primal <= PRIMAL_TOL)
            * (dual <= self.opts.tol_dual)
            * small
            * (worst >= tol_lam)
            * finite(ca.vertcat(n.phi, n.grad))
        )
        # converged at next: a full step, nothing released or added, of at most STEP_TOL,
        # that meets the held rows (mu settled)
        settled = (
            accept
            * (t_taken == 1)
            * keep
            * small
            * (ca.sum1(ca.fabs(n.held * (n.b - n.Gd))) <= 0.1 * PRIMAL_TOL)
            * (worst >= tol_lam)
        )
        flag = ca.if_else(
            converged, 1, ca.if_else(finite(nxt) * (1 - stalled), ca.if_else(settled, 3, 0), 2)
        )
        return nxt, flag, ca.vertcat(n.phi, primal, dual, worst)


@dataclass(frozen=True)
class NewtonStep:
    """The model and the Newton step of one active-set iteration (step 1 of the module
    docstring), in the coordinates y of the step's :class:`.KernelFrame`."""

    g: ca.SX  #: the forces
    phi: ca.SX  #: 0.5 ||r||^2 at g
    grad: ca.SX  #: J^T r
    held: ca.SX  #: 1 for the tendons of the working set
    b: ca.SX  #: the held tendons' distances to their bounds
    dy: ca.SX  #: the step
    Gd: ca.SX  #: the forces' change B dy
    mu: ca.SX  #: the held rows' multipliers after the step
    r_at: Callable[[ca.SX], ca.SX]  #: the residual at other forces


def newton_step(
    frame: KernelFrame,
    g: ca.SX,
    w: ca.SX,
    mu: ca.SX,
    lo: ca.DM,
    hi: ca.DM,
    residual: Callable[[ca.SX], ca.SX],
    local: LocalResidual | None,
) -> NewtonStep:
    """The Gauss-Newton step at the forces g with the held rows by an augmented Lagrangian:
    the penalty rho on the held rows' residual and the multipliers mu of the previous
    iteration; at a fixed point the new multipliers equal mu, so the held rows are met
    exactly and they are the multipliers."""
    B = frame.B
    r, J, curv, r_at = residual_model(g, B, lo, residual, local)
    grad = J.T @ r
    held = w * w
    b = held * (ca.if_else(w < 0, lo, hi) - g)
    JJ = J.T @ J
    size = 1 + frame.trace(JJ)
    rho = RHO * (size + ca.sum1(curv))
    L = cholesky(JJ + B.T @ ca.diag(curv + REG * size + rho * held) @ B)
    dy = cholesky_solve(L, B.T @ (held * (mu + rho * b)) - grad)
    Gd = B @ dy
    mu_new = held * (mu + rho * (b - Gd))
    return NewtonStep(g, 0.5 * ca.dot(r, r), grad, held, b, dy, Gd, mu_new, r_at)


def kkt_residuals(
    frame: KernelFrame, n: NewtonStep, lo: ca.DM, hi: ca.DM, scale: ca.SX
) -> tuple[ca.SX, ca.SX]:
    """(primal, dual): the held tendons' distances to their bounds plus the bound violations
    (1-norm), and the KKT residual with the new multipliers (= H dy of the model without rho)
    relative to ``scale``."""
    primal = ca.sum1(ca.fabs(n.b) + maximum(lo - n.g, 0.0) + maximum(n.g - hi, 0.0))
    return primal, frame.norm(frame.B.T @ n.mu - n.grad) / scale


def armijo(n: NewtonStep, t: ca.SX) -> ca.SX:
    """1 when the step t passes the Armijo test of phi + nu ||b||_1 (b becomes (1 - t) b on a
    step t)."""
    infeas = ca.sum1(ca.fabs(n.b))
    nu = 2 * ca.sum1(ca.fabs(n.mu)) + 1e-6
    slope = minimum(ca.dot(n.grad, n.dy) - nu * infeas, 0.0)
    r_trial = n.r_at(n.g + t * n.Gd)
    change = 0.5 * ca.dot(r_trial, r_trial) - n.phi - nu * t * infeas
    return change <= 1e-4 * t * slope


def release_test(n: NewtonStep, w: ca.SX, tol_lam: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(worst, pick, release): the most negative multiplier lambda_i = -w_i mu_i of a held
    tendon on its bound, its index, and whether it is below ``tol_lam``, so that tendon is
    released (without a step this iteration)."""
    lam = ca.if_else(ca.fabs(n.b) <= PRIMAL_TOL, -w * n.mu, 0.0)
    worst, pick = argmin(lam, 0.0)
    return worst, pick, worst < tol_lam


def ratio_test(n: NewtonStep, lo: ca.DM, hi: ca.DM) -> tuple[ca.SX, ca.SX]:
    """(t, add): the longest step in (0, 1] that keeps the free tendons in bounds, and the
    tendon whose bound it meets (-1: none)."""
    room = ca.if_else(n.Gd < 0, lo - n.g, hi - n.g)
    t_row = ca.if_else(n.held + (ca.fabs(n.Gd) <= 1e-14), 2.0, maximum(room / n.Gd, 0.0))
    return argmin(t_row, 1.0)


def inconsistency(
    n: NewtonStep, lo: ca.DM, hi: ca.DM, release: ca.SX
) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(reset, stalled, violated) when the held rows are not met and the step cannot meet
    them (they are inconsistent): the held tendons inside their bounds are released (reset:
    a guess of the working set that does not fit, e.g. the previous tick's degenerate
    vertex), no step; when only violated ones are left (an infeasible torque, as a rule) the
    iteration stops (stalled, flag 2) at ``state``, which is not primal feasible, so the
    driver runs the fallback at once. ``violated``: the held tendons out of bounds."""
    infeas = ca.sum1(ca.fabs(n.b))
    inconsistent = (
        (infeas > PRIMAL_TOL)
        * (ca.sum1(ca.fabs(n.b - n.held * n.Gd)) > 1e-3 * infeas + 10 * PRIMAL_TOL)
        * (1 - release)
    )
    violated = n.held * ((n.g < lo - PRIMAL_TOL) + (n.g > hi + PRIMAL_TOL))
    reset = inconsistent * (ca.sum1(n.held - violated) > 0)
    return reset, inconsistent * (1 - reset), violated


__all__ = [
    "REG",
    "RHO",
    "BoxActiveSet",
    "NewtonStep",
    "armijo",
    "inconsistency",
    "kkt_residuals",
    "newton_step",
    "ratio_test",
    "release_test",
]
