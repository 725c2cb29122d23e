"""What every exported solver shares (:class:`RequestData`): the input check, the per-call
data, the start forces and the closest-torque fallback."""

from __future__ import annotations

import casadi as ca
import numpy as np

from forcedist.backend import CASADI
from forcedist.exported.closest_torque import ClosestTorque
from forcedist.exported.options import RealtimeOptions
from forcedist.exported.sx import (
    function,
    in_box,
    kernel_basis,
    product,
    within,
)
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
            parts.append(ca.DM(model.torque_basis()[0]) @ tau)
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
            basis=ca.DM(model.torque_basis()[1])
            if model.constant_coupling
            else ca.reshape(p[4], m, r),
        )
        #: the start forces: the previous ones when in bounds, else mid-range (projected onto
        #: the torque by the callers: midrange_forces of :mod:`forcedist.feasibility`)
        self.f_start = ca.if_else(self.prev_ok, self.f_prev, self.f_mid)

    def forces(self, alpha: ca.SX) -> ca.SX:
        """f = f_0 + W alpha (7.7)."""
        return self.params.f0 + self.params.basis @ alpha

    def fallback(self, options: RealtimeOptions) -> ClosestTorque:
        """The closest-torque fallback: the in-bounds forces closest to the torque, torque-exact
        when the torque is feasible, in at most ``fallback_iter`` interior-point iterations
        (:mod:`.closest_torque`)."""
        return ClosestTorque(self.model, self.params, self.d, options, self.prefix)


__all__ = [
    "INPUT_LIMIT",
    "RequestData",
]
