"""What every exported solver shares (:class:`RequestData`): the input check, the per-call
data, the start forces and the closest-torque fallback."""

from __future__ import annotations

import casadi as ca
import numpy as np

from forcedist.backend import CASADI
from forcedist.exported.driver import stepper
from forcedist.exported.interior_point import PRIMAL_TOL, BoxIP, RealtimeOptions
from forcedist.exported.sx import (
    clip,
    finite,
    function,
    in_box,
    kernel_basis,
    product,
    vmax,
    within,
)
from forcedist.feasibility import TORQUE_TOL
from forcedist.formulations.base import Params
from forcedist.model import ConstantCoupling, HandModel

#: an input entry of larger magnitude (or NaN/Inf) is invalid input
INPUT_LIMIT = 1.0e12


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
        symmetric = product(ca.vec(ca.fabs(Km - Km.T) <= 1e-12 + 1e-9 * ca.fabs(Km.T)))
        valid = within(ca.vertcat(tau, K, q), INPUT_LIMIT) * symmetric
        #: the previous forces are used (warm start, safe output) only when in bounds
        self.prev_ok = (self.have_prev != 0) * in_box(self.f_prev, self.lo, self.hi, 0.0)
        parts = [tau, ca.vec(0.5 * (Km + Km.T)), q]
        coupling = model.coupling
        if isinstance(coupling, ConstantCoupling):
            pinv, W = (ca.DM(a) for a in model.torque_basis())
            parts.append(pinv @ tau)
        else:
            pinv_q, W_q = kernel_basis(model.coupling_matrix(CASADI, q), coupling.block_structure)
            parts += [pinv_q @ tau, ca.vec(W_q)]
        data = ca.vertcat(*parts)
        self.size = data.numel()
        self.setup = function(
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
        ip = BoxIP(m, m, options)
        P = model.coupling_matrix(CASADI, params.q)
        scale = 1.0 / vmax(ca.vec(ca.fabs(P)))
        fstate = ca.SX.sym("fstate", ip.size)
        fb_step = function(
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
        iterate = stepper(fb_step, options.fallback_iter, ip.size, f"{self.prefix}_fallback_it")
        f_ls = ca.SX.sym("f_ls", m)
        f_proj = self.forces(params.basis.T @ (f_ls - params.f0))
        f_fb = clip(ca.if_else(in_box(f_proj, lo, hi, PRIMAL_TOL), f_proj, f_ls), lo, hi)
        failed = 1 - finite(f_fb)
        f_fb = ca.if_else(failed, f_mid, f_fb)
        infeasible = vmax(ca.fabs(P.T @ f_fb - params.tau_des)) > TORQUE_TOL
        post = function(f"{self.prefix}_fallback_post", [f_ls, d], [f_fb, infeasible, failed])
        # an MX graph, so that the fixed-count fold stays a loop in the generated C
        d_mx = ca.MX.sym("data", self.size)
        aug0 = ca.DM(ca.vertcat(ip.initial(f_mid, ca.vertcat(f_mid - lo, hi - f_mid), 0, 1), 0, 0))
        n_calls = options.fallback_iter + 1
        aug = iterate.fold(n_calls)(aug0, ca.repmat(d_mx, 1, n_calls))
        return ca.Function(
            f"{self.prefix}_fallback",
            [d_mx],
            post.call([aug[:m], d_mx]),
            ["data"],
            ["f", "infeasible", "failed"],
        )


__all__ = [
    "INPUT_LIMIT",
    "RequestData",
]
