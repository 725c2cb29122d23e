"""The closest-torque fallback of the exported solvers (:class:`ClosestTorque`): the in-bounds
forces nearest the desired torque,

    min_f  phi(f) = 0.5 ||A f - b||^2,   A = P(q)^T / max|P|,  b = tau_des / max|P|,
    s.t.   f_min <= f <= f_max                                     (m variables, 2m bounds)

a convex box-constrained least-squares problem, by a feasible primal-dual interior point
(Mehrotra predictor-corrector; f stays strictly inside the box, duals z_l, z_u > 0 on the two
bounds; one m x m Cholesky factorisation of A^T A + diag(z_l / s_l + z_u / s_u) per iteration,
shared by predictor and corrector; one step length for primal and dual, so that the dual
residual shrinks by (1 - t) per step), from mid-range forces with the duals that make the dual
residual zero there plus a centring part. The iteration stops early at the first iterate that

- (feasible torque) projects onto the torque inside the box: f_0 + W W^T (f - f_0) within
  ``PRIMAL_TOL`` of the bounds; that projection is the answer, torque-exact; or
- (infeasible torque) is certified optimal by weak duality: with r = A f - b and c = A^T r the
  Lagrange dual at y = r bounds phi* from below, so

      phi(f) - phi*  <=  sum_i max(c_i (f_i - f_min,i), c_i (f_i - f_max,i))  =: gap

  and the iteration stops when gap <= ``GAP_TOL`` * phi(f) (the 2-norm torque error within a
  relative 0.5 ``GAP_TOL`` of the smallest), a certificate that needs no dual iterate;

and in any case after ``fallback_iter`` iterations (the fixed cap: the drivers' loop, in Python
:meth:`ClosestTorque.run`, in C the same loop in the generated driver, whose worst-case build
runs every iteration). The answer is clipped to the bounds (a change of at most
``PRIMAL_TOL``). A feasible torque that only a corner or an edge of the box reaches is met by
the interior iterates only in the limit: there the answer is polished, the forces within
``SNAP`` of a bound put on it and the others moved to the torque (least norm), kept when that,
clipped to the box, is torque-exact."""

from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from forcedist.backend import CASADI, Evaluator
from forcedist.exported.interior_point import PRIMAL_TOL, TAU_MIN
from forcedist.exported.options import RealtimeOptions
from forcedist.exported.sx import (
    cholesky,
    cholesky_solve,
    clip,
    finite,
    function,
    in_box,
    max_step,
    maximum,
    minimum,
    vmax,
)
from forcedist.feasibility import TORQUE_TOL
from forcedist.formulations.base import Params
from forcedist.model import HandModel

#: stop when the duality gap is at most this times phi (relative accuracy of phi)
GAP_TOL = 1.0e-10
#: the answer's polish: forces within this (N) of a bound are put on it
SNAP = 1.0e-4
#: the centring part of the start duals: START_MU (1 + max|gradient|) / s at mid-range forces
START_MU = 0.1


class ClosestTorque:
    """The fallback of one model as three functions, ``start(data) -> aug``,
    ``step(aug, data) -> next`` (aug = [f, z_l, z_u, done]; a done aug is returned as it is) and
    ``post(aug, data) -> (f, infeasible, failed)``, and their loop :meth:`run` (see the module
    docstring); ``data`` is :class:`.RequestData`'s per-call vector with ``params`` its symbolic
    contents."""

    def __init__(
        self,
        model: HandModel,
        params: Params,
        data: ca.SX,
        options: RealtimeOptions,
        prefix: str,
    ) -> None:
        m = model.m
        self.model, self.params = model, params
        self.lo, self.hi = ca.DM(model.f_min), ca.DM(model.f_max)
        self.f_mid = 0.5 * (self.lo + self.hi)
        self.P = model.coupling_matrix(CASADI, params.q)
        scale = 1.0 / vmax(ca.vec(ca.fabs(self.P)))
        self.A, self.b = scale * self.P.T, scale * params.tau_des
        aug = ca.SX.sym("aug", 3 * m + 1)  # [f, z_l, z_u, done]
        self.step = self._step(aug, data, prefix)
        self.start = self._start(data, prefix)
        self.post = self._post(aug, data, prefix)
        self.size, self.max_iter = 3 * m + 1, options.fallback_iter

    def _project(self, f: ca.SX | ca.DM) -> ca.SX:
        """The torque-exact forces nearest f: f_0 + W W^T (f - f_0) (7.7)."""
        W, f0 = self.params.basis, self.params.f0
        return f0 + W @ (W.T @ (f - f0))

    def _done(self, f: ca.SX | ca.DM) -> ca.SX:
        """1 when the iteration may stop at f (the two tests of the module docstring)."""
        A, b, lo, hi = self.A, self.b, self.lo, self.hi
        r = A @ f - b
        c = A.T @ r
        gap = ca.sum1(maximum(c * (f - lo), c * (f - hi)))
        return (
            in_box(self._project(f), lo, hi, PRIMAL_TOL) + (gap <= GAP_TOL * 0.5 * ca.dot(r, r)) > 0
        )

    def _step(self, aug: ca.SX, data: ca.SX, prefix: str) -> ca.Function:
        """One predictor-corrector iteration on aug = [f, z_l, z_u, done]; a done aug is
        returned as it is."""
        m, A, b, lo, hi = self.model.m, self.A, self.b, self.lo, self.hi
        f, zl, zu = aug[:m], aug[m : 2 * m], aug[2 * m : 3 * m]
        sl, su = f - lo, hi - f
        s, z = ca.vertcat(sl, su), ca.vertcat(zl, zu)
        rd = A.T @ (A @ f - b) - zl + zu
        s_inv = 1 / s
        sig = z * s_inv
        L = cholesky(A.T @ A + ca.diag(sig[:m] + sig[m:]))

        def direction(rc: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
            """(df, ds, dz) of the Newton system with complementarity right-hand side rc."""
            v = rc * s_inv
            df = cholesky_solve(L, -rd + v[:m] - v[m:])
            ds = ca.vertcat(df, -df)
            return df, ds, (rc - z * ds) * s_inv

        mu = ca.dot(s, z) / (2 * m)
        _, ds_a, dz_a = direction(-s * z)
        z_inv = 1 / z
        t_a = minimum(max_step(s_inv, ds_a, 1.0), max_step(z_inv, dz_a, 1.0))
        sigma = minimum(1.0, (ca.dot(s + t_a * ds_a, z + t_a * dz_a) / (2 * m) / mu) ** 3)
        df, ds, dz = direction(sigma * mu - s * z - ds_a * dz_a)
        frac = maximum(TAU_MIN, 1 - mu)
        t = minimum(max_step(s_inv, ds, frac), max_step(z_inv, dz, frac))
        nxt = ca.vertcat(f + t * df, z + t * dz)
        # a step that is not finite ends the iteration at the last finite iterate
        ok = finite(nxt) * (1 - aug[-1])
        return function(
            f"{prefix}_fallback_step",
            [aug, data],
            [ca.if_else(ok, ca.vertcat(nxt, self._done(nxt[:m])), ca.vertcat(aug[:-1], 1))],
            ["aug", "data"],
            ["next"],
        )

    def _start(self, data: ca.SX, prefix: str) -> ca.Function:
        """Mid-range forces, the duals on the bounds that the gradient there pushes against
        carry it (zero dual residual), plus a centring part scaled like it."""
        A, b, lo, hi, f_mid = self.A, self.b, self.lo, self.hi, self.f_mid
        c_mid = A.T @ (A @ f_mid - b)
        mu0 = START_MU * (1 + vmax(ca.fabs(c_mid)))
        s_mid = ca.vertcat(f_mid - lo, hi - f_mid)
        z0 = ca.vertcat(maximum(c_mid, 0), maximum(-c_mid, 0)) + mu0 / s_mid
        return function(
            f"{prefix}_fallback_start",
            [data],
            [ca.vertcat(f_mid, z0, self._done(f_mid))],
            ["data"],
            ["aug"],
        )

    def _post(self, aug: ca.SX, data: ca.SX, prefix: str) -> ca.Function:
        """The answer: the projection onto the torque when it is in the box; else the forces
        within SNAP of a bound put on it and the others moved (least norm) to the torque,
        clipped, when that is torque-exact (a torque that only a corner or an edge of the box
        reaches, which the interior iterates approach only in the limit); else the last
        iterate, clipped."""
        m, A, b, lo, hi, P = self.model.m, self.A, self.b, self.lo, self.hi, self.P
        tau_des = self.params.tau_des
        f_ls = aug[:m]
        f_proj = self._project(f_ls)
        free = (f_ls - lo >= SNAP) * (hi - f_ls >= SNAP)
        f_snap = ca.if_else(f_ls - lo < SNAP, lo, ca.if_else(hi - f_ls < SNAP, hi, f_ls))
        A_free = A @ ca.diag(free)
        L_free = cholesky(A_free @ A.T + 1e-12 * ca.DM.eye(self.model.n))
        f_pol = clip(f_snap + A_free.T @ cholesky_solve(L_free, b - A @ f_snap), lo, hi)
        polished = vmax(ca.fabs(P.T @ f_pol - tau_des)) <= TORQUE_TOL
        f_fb = ca.if_else(
            in_box(f_proj, lo, hi, PRIMAL_TOL),
            clip(f_proj, lo, hi),
            ca.if_else(polished, f_pol, clip(f_ls, lo, hi)),
        )
        failed = 1 - finite(f_fb)
        f_fb = ca.if_else(failed, self.f_mid, f_fb)
        infeasible = vmax(ca.fabs(P.T @ f_fb - tau_des)) > TORQUE_TOL
        return function(
            f"{prefix}_fallback_post",
            [aug, data],
            [f_fb, infeasible, failed],
            ["aug", "data"],
            ["f", "infeasible", "failed"],
        )

    def functions(self) -> list[ca.Function]:
        return [self.start, self.step, self.post]

    @cached_property
    def evaluators(self) -> dict[str, Evaluator]:
        """The functions :meth:`run` calls, on NumPy values (:class:`.Evaluator`)."""
        return {name: Evaluator(getattr(self, name)) for name in ("start", "step", "post")}

    def run(self, data: np.ndarray, full: bool = False) -> tuple[np.ndarray, float, float]:
        """(f, infeasible, failed): the drivers' loop (the C driver's is the same): at most
        ``max_iter`` steps, none once the iteration is done (unless ``full``)."""
        ev = self.evaluators
        aug = ev["start"](data)
        for _ in range(self.max_iter):
            if aug[-1] != 0 and not full:
                break
            aug = ev["step"](aug, data)
        return ev["post"](aug, data)


__all__ = [
    "GAP_TOL",
    "SNAP",
    "START_MU",
    "ClosestTorque",
]
