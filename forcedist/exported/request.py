"""What every exported solver shares (:class:`RequestData`): the input check, the per-call
data, the start forces, the proof that a torque is infeasible (:func:`proves_infeasible`) and
the closest-torque fallback.

For a position-dependent coupling the per-call data also hold the tendon geometry at the
request's q, computed once by ``setup``: P(q) and the derivative-term matrix S(q) of (7.1)
(:class:`RequestCoupling`). The iteration functions read them as numbers through
:attr:`RequestData.hand`, so their generated code contains no geometry (on a wrapped hand the
tangent points and their second derivatives were most of each step)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from forcedist.backend import CASADI, Expr, Ops
from forcedist.exported.closest_torque import ClosestTorque
from forcedist.exported.interior_point import PRIMAL_TOL
from forcedist.exported.options import RealtimeOptions
from forcedist.exported.sx import (
    clip,
    function,
    in_box,
    kernel_basis,
    maximum,
    minimum,
    product,
    within,
)
from forcedist.formulations.base import Params
from forcedist.model import ConstantCoupling, HandModel

#: an input entry of larger magnitude (or NaN/Inf) is invalid input
INPUT_LIMIT = 1.0e12
#: ``infeasible`` proves that no torque-exact forces lie within this (N) of the bounds: twice
#: the primal tolerance of the finish's test (``need_fallback``), so that no rounding makes a
#: proof where that test would pass
INFEASIBLE_TOL = 2 * PRIMAL_TOL


def proves_infeasible(
    y: ca.SX | ca.DM, f0: ca.SX | ca.DM, W: ca.SX | ca.DM, lo: ca.DM, hi: ca.DM, tol: float
) -> ca.SX:
    """1 when the multipliers y (m) prove that no forces f = f0 + W x (W orthonormal) lie within
    ``tol`` of [lo, hi] (Farkas' lemma, the error of y not being in ker W^T bounded): for such f,

        y^T f >= sum_i min(y_i (lo_i - tol), y_i (hi_i + tol)) =: floor,
        y^T f = y^T f0 + (W^T y)^T x <= y^T f0 + ||W^T y|| R,

    as ||x|| = ||f - f0|| <= R = ||max(hi + tol - f0, f0 - lo + tol)||; so
    floor - y^T f0 > ||W^T y|| R leaves no such f. Any y gives a valid test; 0 when it proves
    nothing."""
    floor = ca.sum1(minimum(y * (lo - tol), y * (hi + tol)))
    margin = floor - ca.dot(y, f0)
    reach = maximum(hi + tol - f0, f0 - lo + tol)
    return (margin > 0) * (margin > ca.norm_2(W.T @ y) * ca.norm_2(reach))


@dataclass(frozen=True, eq=False)
class RequestCoupling:
    """A position-dependent coupling at one request's q, from the per-call data: P (m x n) and
    S (n^2 x m) with vec(sum_i f_i d^2 h_i / dq^2) = S f (the derivative term is linear in f).
    Both ignore the q they are given: it is the request's."""

    P: ca.SX
    S: ca.SX

    def matrix(self, ops: Ops, q: Expr) -> ca.SX:
        return self.P

    def derivative_term(self, ops: Ops, f: Expr, q: Expr) -> ca.SX:
        n = self.P.shape[1]
        return ca.reshape(self.S @ f, n, n)


def varying_entries(expr: ca.SX) -> tuple[ca.SX, Callable[[ca.SX], ca.SX]]:
    """(the structural nonzeros of ``expr`` that are not constants, as a column; a function
    rebuilding ``expr`` from a column of their values): what the data must carry of ``expr``,
    its sparsity and constant entries kept in the functions that read it."""
    entries = [expr.nz[i] for i in range(expr.nnz())]
    varying = [i for i, e in enumerate(entries) if not e.is_constant()]

    def rebuild(values: ca.SX) -> ca.SX:
        nz = list(entries)
        for k, i in enumerate(varying):
            nz[i] = values[k]
        return ca.SX(expr.sparsity(), ca.vertcat(*nz))

    return ca.vertcat(ca.SX(0, 1), *(entries[i] for i in varying)), rebuild


def request_geometry(
    model: HandModel, q: ca.SX
) -> tuple[ca.SX, ca.SX, Callable[[ca.SX], RequestCoupling]]:
    """For a position-dependent coupling: (P(q); the column of the varying entries of P(q)
    and then of the derivative-term matrix S(q) of (7.1); the :class:`RequestCoupling` read
    from a column of their values), so that a solver holds the geometry as numbers per request
    and its iterations evaluate no tangent points (the exported solvers' data, IPOPT's
    parameters)."""
    f = ca.SX.sym("f", model.m)
    P_q = model.coupling_matrix(CASADI, q)
    D = model.coupling.derivative_term(CASADI, f, q)
    n = model.n
    S_q = ca.jacobian(ca.vec(ca.SX.zeros(n, n) if D is None else D), f)
    (P_values, P_of), (S_values, S_of) = varying_entries(P_q), varying_entries(S_q)
    size = P_values.numel()

    def read(values: ca.SX) -> RequestCoupling:
        return RequestCoupling(P_of(values[:size]), S_of(values[size:]))

    return P_q, ca.vertcat(P_values, S_values), read


def _coupling_parts(
    model: HandModel, tau: ca.SX, q: ca.SX
) -> tuple[list[ca.SX], ca.SX | ca.DM, Callable[[ca.SX], RequestCoupling] | None]:
    """The data's entries that depend on the coupling, W, and the geometry's reader:
    f_0 = pinv(P^T) tau (7.7); for a position-dependent coupling also vec W and the geometry
    (:func:`request_geometry`)."""
    coupling = model.coupling
    if isinstance(coupling, ConstantCoupling):
        W: ca.SX | ca.DM = ca.DM(model.torque_basis()[1])
        return [ca.DM(model.torque_basis()[0]) @ tau], W, None
    P_q, values, read = request_geometry(model, q)
    pinv_q, W_q = kernel_basis(P_q, coupling.block_structure)
    return [pinv_q @ tau, ca.vec(W_q), values], W_q, read


class RequestData:
    """What every exported solver shares: the ``setup`` function (input check, the per-call
    data [tau, vec K_des (symmetrised), q, f_0, for a position-dependent coupling vec W and
    the varying entries of P(q) and S(q), and ``infeasible``] and the safe forces), the
    symbolic :class:`Params` read back from a data vector ``d``, ``hand`` (the model whose
    coupling is read from ``d``: what the iteration functions evaluate), the start forces,
    ``infeasible`` (1 when the torque is proven infeasible), and the closest-torque
    ``fallback`` (see the module docstring).

    ``infeasible`` (with ``prove_infeasible``, else 0) is :func:`proves_infeasible` with
    y = clip(a) - a, a = f_0 + W W^T f_mid the torque-exact forces nearest mid-range (f_0 is
    the least-norm solution, so W^T f_0 = 0; for a constant coupling W W^T f_mid is a constant):
    the direction from a to the force box, which is the Farkas direction when a is the
    torque-exact point nearest the box (on awiwi-index it proves 120 of 120 infeasible random
    torques, on awiwi-thumb 53 of 120; a torque it does not prove is left to the iteration and
    the fallback, as before)."""

    def __init__(self, model: HandModel, prefix: str, prove_infeasible: bool = False) -> None:
        self.model, self.prefix = model, prefix
        n, m = model.n, model.m
        self.lo, self.hi = ca.DM(model.f_min), ca.DM(model.f_max)
        self.f_mid = ca.DM(0.5 * (model.f_min + model.f_max))
        tau, K, q = ca.SX.sym("tau", n), ca.SX.sym("K_des", n * n), ca.SX.sym("q", n)
        self.f_prev, self.have_prev = ca.SX.sym("f_prev", m), ca.SX.sym("have_prev")
        Km = ca.reshape(K, n, n)
        symmetric = product(ca.vec(ca.fabs(Km - Km.T) <= 1e-12 + 1e-9 * ca.fabs(Km.T)))
        valid = within(ca.vertcat(tau, K, q), INPUT_LIMIT) * symmetric
        #: the previous forces are used (warm start, safe output) only when in bounds
        self.prev_ok = (self.have_prev != 0) * in_box(self.f_prev, self.lo, self.hi, 0.0)
        coupling_parts, W, read_geometry = _coupling_parts(model, tau, q)
        parts = [tau, ca.vec(0.5 * (Km + Km.T)), q, *coupling_parts]
        f0 = parts[3]
        a = f0 + W @ (W.T @ self.f_mid)
        y = clip(a, self.lo, self.hi) - a
        proof = proves_infeasible(y, f0, W, self.lo, self.hi, INFEASIBLE_TOL)
        parts.append(proof if prove_infeasible else ca.SX(0))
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
        self._read_data(read_geometry)
        #: the start forces: the previous ones when in bounds, else mid-range (projected onto
        #: the torque by the callers: midrange_forces of :mod:`forcedist.feasibility`)
        self.f_start = ca.if_else(self.prev_ok, self.f_prev, self.f_mid)

    def _read_data(self, read_geometry: Callable[[ca.SX], RequestCoupling] | None) -> None:
        """``params``, ``infeasible`` and ``hand`` read back from the data vector ``d``
        (its last entry ``infeasible``, the geometry's values before it)."""
        model = self.model
        n, m, r = model.n, model.m, model.kernel_dim
        sizes = [n, n * n, n, m, *([] if model.constant_coupling else [m * r])]
        offsets = np.cumsum([0, *sizes]).tolist()
        if read_geometry is not None:
            offsets.append(self.size - 1)
        p = ca.vertsplit(self.d, [*offsets, self.size])
        #: 1 when setup proved the torque infeasible: no start can be primal feasible
        self.infeasible = p[-1]
        self.params = Params(
            tau_des=p[0],
            K_des=ca.reshape(p[1], n, n),
            q=p[2],
            f0=p[3],
            basis=ca.DM(model.torque_basis()[1])
            if model.constant_coupling
            else ca.reshape(p[4], m, r),
        )
        #: the model the iteration functions evaluate: for a position-dependent coupling, P(q)
        #: and S(q) read from ``d`` (numbers per request, not expressions of q)
        self.hand = model
        if read_geometry is not None:
            self.hand = replace(model, coupling=read_geometry(p[len(sizes)]))

    def forces(self, alpha: ca.SX) -> ca.SX:
        """f = f_0 + W alpha (7.7)."""
        return self.params.f0 + self.params.basis @ alpha

    def fallback(self, options: RealtimeOptions) -> ClosestTorque:
        """The closest-torque fallback: the in-bounds forces closest to the torque, torque-exact
        when the torque is feasible, in at most ``fallback_iter`` interior-point iterations
        (:mod:`.closest_torque`)."""
        return ClosestTorque(self.hand, self.params, self.d, options, self.prefix)


__all__ = [
    "INFEASIBLE_TOL",
    "INPUT_LIMIT",
    "RequestCoupling",
    "RequestData",
    "proves_infeasible",
    "request_geometry",
    "varying_entries",
]
