"""The hand model: joints, tendons, force limits, spring laws and the coupling.

Conventions (errata 1): the coupling P(q) = dh/dq is m x n (m tendons, n joints), h the tendon
lengths, so the joint torque is tau = P(q)^T f and the joint stiffness of (7.1) is

    K_q(f, q) = P(q)^T K_t(f) P(q) + sum_i f_i d^2 h_i / dq^2,     K_t = diag(k_t,i(f_i)).

A positive force is a pulling tendon. The derivative term is zero for a constant coupling and
comes by automatic differentiation of h(q) (CasADi or JAX) otherwise, never by hand.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import casadi as ca
import numpy as np
import scipy.linalg

from forcedist.backend import CASADI, Evaluator, Expr, Ops
from forcedist.errors import UsageError
from forcedist.springs import Jet, SpringLaw

#: why a hand with m = rank P cannot work (``models --check`` and the kernel solvers say it)
NO_INTERNAL_FORCES = "no internal forces (m = rank P): the stiffness cannot be set"


@dataclass(frozen=True, eq=False)
class ConstantCoupling:
    """A constant m x n coupling matrix P."""

    P: np.ndarray

    def matrix(self, ops: Ops, q: Expr) -> Expr:
        return ops.const(self.P)

    def derivative_term(self, ops: Ops, f: Expr, q: Expr) -> Expr | None:
        return None


@dataclass(frozen=True, eq=False)
class LengthCoupling:
    """A coupling defined by the tendon length functions h(q), written once against :class:`Ops`.
    ``block_structure`` optionally lists (tendon indices, joint indices) blocks of P(q)."""

    lengths: Callable[[Ops, Expr], Expr]
    block_structure: tuple[tuple[tuple[int, ...], tuple[int, ...]], ...] = ()

    def matrix(self, ops: Ops, q: Expr) -> Expr:
        return ops.jacobian(lambda x: self.lengths(ops, x), q)

    def derivative_term(self, ops: Ops, f: Expr, q: Expr) -> Expr:
        # sum_i f_i d^2 h_i / dq^2 = Hessian of f^T h(q) with f held fixed
        return ops.hessian(lambda x: ops.sum(f * self.lengths(ops, x)), q)


Coupling = ConstantCoupling | LengthCoupling


def length_blocks(
    lengths: Callable[[Ops, Expr], Expr], n: int
) -> tuple[tuple[tuple[int, ...], tuple[int, ...]], ...]:
    """The blocks of P(q) = dh/dq for :class:`LengthCoupling`'s ``block_structure``, from the
    structural sparsity of the symbolic P: tendons that share a joint are one block. Empty (one
    block) when everything is connected, or when a block has no more tendons than joints."""
    q = ca.SX.sym("q", n)
    nz = np.array(ca.DM(ca.jacobian(lengths(CASADI, q), q).sparsity(), 1)) != 0
    m = nz.shape[0]
    group = list(range(m))

    def root(i: int) -> int:
        while group[i] != i:
            i = group[i]
        return i

    for j in range(n):
        rows = np.flatnonzero(nz[:, j])
        for i in rows[1:]:
            group[root(i)] = root(rows[0])
    blocks = []
    for r in sorted({root(i) for i in range(m)}):
        tendons = tuple(i for i in range(m) if root(i) == r)
        joints = tuple(int(j) for j in np.flatnonzero(nz[list(tendons)].any(axis=0)))
        if len(joints) >= len(tendons):
            return ()
        blocks.append((tendons, joints))
    return tuple(blocks) if len(blocks) > 1 else ()


@dataclass(frozen=True, eq=False)
class HandModel:
    """A tendon-driven finger. ``springs`` holds one law per tendon; ``q_nominal`` is the joint
    position used when a request gives none.

    Examples:
        >>> from forcedist import get_model
        >>> model = get_model("awiwi-index")
        >>> model.n, model.m, model.joints
        (4, 8, ('abd', 'mcp', 'pip', 'dip'))
        >>> float(model.f_min[0]), float(model.f_max[0])
        (5.0, 120.0)
    """

    name: str
    joints: tuple[str, ...]
    tendons: tuple[str, ...]
    f_min: np.ndarray
    f_max: np.ndarray
    springs: tuple[SpringLaw, ...]
    coupling: Coupling
    q_nominal: np.ndarray
    description: str = ""
    source: str = field(default="built-in")
    #: n x 2 joint ranges (rad; NaN where unlimited) when the model file gives them
    q_range: np.ndarray | None = None
    #: the MJCF file the geometry came from (checked when the model was loaded): the closed
    #: loop's MuJoCo plant is this file
    mjcf: Path | None = None

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joints)

    @property
    def m(self) -> int:
        """Number of tendons."""
        return len(self.tendons)

    @property
    def constant_coupling(self) -> bool:
        return isinstance(self.coupling, ConstantCoupling)

    # -- the symbolic definitions, one per quantity, for any backend --------------------------

    def coupling_matrix(self, ops: Ops, q: Expr) -> Expr:
        """P(q) = dh/dq, m x n."""
        return self.coupling.matrix(ops, q)

    def tendon_stiffness(self, ops: Ops, f: Expr) -> Expr:
        """k_t(f), one entry per tendon (the diagonal of K_t in (7.1))."""
        first = self.springs[0]
        if all(s is first for s in self.springs):
            return first.stiffness(ops, f)
        return ops.stack([s.stiffness(ops, f[i]) for i, s in enumerate(self.springs)])

    def tendon_stiffness_jet(self, ops: Ops, f: Expr) -> Jet:
        """(k_t(f), dk_t/df, d2k_t/df2), one entry per tendon each, every law evaluated once
        (:meth:`SpringLaw.jet`)."""
        first = self.springs[0]
        if all(s is first for s in self.springs):
            return first.jet(ops, f)
        jets = [s.jet(ops, f[i]) for i, s in enumerate(self.springs)]
        k, dk, d2k = (ops.stack([j[order] for j in jets]) for order in range(3))
        return k, dk, d2k

    def joint_torque(self, ops: Ops, f: Expr, q: Expr) -> Expr:
        """tau = P(q)^T f."""
        return self.coupling_matrix(ops, q).T @ f

    def joint_stiffness(self, ops: Ops, f: Expr, q: Expr) -> Expr:
        """K_q(f, q) of (7.1)."""
        P = self.coupling_matrix(ops, q)
        K = P.T @ (ops.diag(self.tendon_stiffness(ops, f)) @ P)
        D = self.coupling.derivative_term(ops, f, q)
        return K if D is None else K + D

    # -- numeric evaluation (compiled CasADi functions, built once per model) -----------------

    @cached_property
    def _numeric(self) -> Evaluator:
        f = ca.SX.sym("f", self.m)
        q = ca.SX.sym("q", self.n)
        P = self.coupling_matrix(CASADI, q)
        return Evaluator(
            ca.Function(
                "hand",
                [f, q],
                [ca.densify(P), P.T @ f, ca.densify(self.joint_stiffness(CASADI, f, q))],
                ["f", "q"],
                ["P", "tau", "K_q"],
            )
        )

    @cached_property
    def _numeric_P(self) -> ca.Function:
        # P alone: without the derivative term, whose second derivatives are most of the cost
        q = ca.SX.sym("q", self.n)
        return ca.Function("coupling", [q], [self.coupling_matrix(CASADI, q)], ["q"], ["P"])

    def evaluate(self, f: np.ndarray, q: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
        """(P, tau, K_q) at forces f and joint position q (default ``q_nominal``), as numpy."""
        q = self.q_nominal if q is None else q
        P, tau, K = self._numeric(f, q)
        return np.atleast_2d(P).reshape(self.m, self.n), np.atleast_1d(tau), np.atleast_2d(K)

    def P(self, q: np.ndarray | None = None) -> np.ndarray:
        """The numeric coupling matrix at q (default ``q_nominal``: computed once)."""
        if isinstance(self.coupling, ConstantCoupling):
            return self.coupling.P
        if q is None:
            return self._nominal_P
        return np.asarray(self._numeric_P(np.asarray(q, float)))

    def torque_basis(self, q: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``(pinv(P^T), W)`` at q: f = pinv(P^T) tau + W alpha gives the torque tau exactly for
        any alpha (7.7). W is an orthonormal basis of ker(P^T), of dimension m - rank(P)
        (errata 2). Computed once for a constant coupling, and at ``q_nominal`` (q None)."""
        if isinstance(self.coupling, ConstantCoupling) or q is None:
            return self._nominal_basis
        return _basis(self.P(q))

    # at q_nominal, once per model: a request without q (a closed loop's every tick) would
    # otherwise evaluate a wrapped hand's geometry for P again at each call
    @cached_property
    def _nominal_P(self) -> np.ndarray:
        P = np.asarray(self._numeric_P(np.asarray(self.q_nominal, float)))
        P.flags.writeable = False
        return P

    @cached_property
    def _nominal_basis(self) -> tuple[np.ndarray, np.ndarray]:
        return _basis(self.P())

    @property
    def kernel_dim(self) -> int:
        return self.torque_basis()[1].shape[1]

    def require_internal_forces(self) -> None:
        """A :class:`UsageError` for a hand without internal forces (kernel dimension 0 at
        q_nominal), raised where a solver in the kernel coordinates alpha of (7.7) is built
        (``realtime``, ``active-set``, their generated C, ``global``): they have no alpha."""
        if self.kernel_dim == 0:
            raise UsageError(
                f"{self.name} cannot work with a solver in the kernel of P^T: {NO_INTERNAL_FORCES}"
            )


def _basis(P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.linalg.pinv(P.T), scipy.linalg.null_space(P.T)


__all__ = [
    "NO_INTERNAL_FORCES",
    "ConstantCoupling",
    "Coupling",
    "HandModel",
    "LengthCoupling",
    "length_blocks",
]
