"""Torque-only baselines: what cable-robot toolkits offer. They ignore K_des; the judge reports
the stiffness error of (7.6) they leave, the reference point for "what does stiffness cost".

Each returns forces for P(q)^T f = tau_des (errata 1) within [f_min, f_max], or says it failed:
the status is decided from the returned forces (torque to 1e-9 Nm, every force in bounds
exactly), never from the method's own word, so a violating answer is never ``solved`` (it is
``numerical_failure`` with ``info["reason"]``, or ``iteration_limit`` for Dykstra; the bound
solver turns either into ``infeasible_torque`` when the torque is infeasible).

- ``torque-closed-form``: f = f_mid + pinv(P^T)(tau_des - P^T f_mid), f_mid the mid-range
  forces: the torque-exact forces nearest (2-norm) to mid-range. One matrix product; fails
  whenever that point leaves the bounds, which large torques or internal forces make common.
- ``torque-improved``: the improved closed form: the free tendon that violates its bound most
  is fixed at the bound and the closed form is recomputed on the others, until all are in
  bounds. At most m rounds; it can fail on feasible torques (the free tendons lose rank after
  fixing tendons that a different choice would have kept free): it is not complete.
- ``torque-min2-qp``: min ||f||_2 subject to the torque and the bounds, one QP (``backend``).
  Finds in-bounds forces whenever the torque is feasible, up to the backend: quadprog fails on
  degenerate QPs (2 and 3 of 20 torques at the corners of the force box, index and thumb).
- ``torque-mininf-lp``: min max_i f_i subject to the torque and the bounds, one LP (HiGHS):
  the smallest peak tendon force. Complete like the QP; its minimiser need not be unique.
- ``torque-dykstra``: Dykstra's alternating projections onto {P^T f = tau_des} and the box,
  started at f_mid (a warm start replaces it); it converges to the in-bounds torque-exact forces
  nearest f_mid. Stops when the box iterate has the torque to 1e-9 Nm, so the answer is in
  bounds by construction; after ``iterations`` it reports ``iteration_limit`` (convergence is
  linear, slow when the feasible set is thin).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from forcedist.feasibility import (
    TORQUE_TOL,
    checked_status,
    fix_saturated,
    midrange_forces,
    minimise_max_abs,
    repair,
)
from forcedist.formulations.base import Formulation, StiffnessOptions
from forcedist.model import HandModel
from forcedist.problem import Request, Status
from forcedist.qp import QP_BACKENDS, QpBackendKey, build_qp, model_qp_shape
from forcedist.solvers.registry import Output, register

_FORMS = ("7.6",)


@dataclass(frozen=True)
class NoOptions:
    """This baseline has no options."""


class _Baseline:
    def __init__(
        self, model: HandModel, formulation: Formulation, fopts: StiffnessOptions, options: Any
    ) -> None:
        self.model, self.options = model, options
        self.f_mid = 0.5 * (model.f_min + model.f_max)

    def output(
        self, request: Request, f: np.ndarray, claimed: Status, iterations: int, reason: str
    ) -> Output:
        """The forces with the status they allow; ``reason`` goes in info when they fail."""
        P = self.model.P(request.q)
        status = checked_status(self.model, P, request.tau_des, f, claimed)
        info = {} if status == Status.SOLVED else {"reason": reason}
        return Output(f=f, status=status, iterations=iterations, info=info)

    def repaired(self, request: Request, x: np.ndarray | None) -> np.ndarray | None:
        """A QP/LP answer made exactly feasible."""
        if x is None:
            return None
        q, model = request.q, self.model
        return repair(model, model.P(q), request.tau_des, x, model.torque_basis(q)[0])


@register(
    "torque-closed-form",
    formulations=_FORMS,
    options=NoOptions,
    summary="torque only: pseudo-inverse around mid-range forces (may leave the bounds)",
)
class ClosedForm(_Baseline):
    def solve(self, request: Request, warm_start: np.ndarray | None) -> Output:
        model = self.model
        f = midrange_forces(model, request.tau_des, request.q)
        violation = max(0.0, float(np.max(model.f_min - f)), float(np.max(f - model.f_max)))
        reason = f"the closed form leaves the bounds by {violation:.3g} N"
        return self.output(request, f, Status.SOLVED, 1, reason)


@register(
    "torque-improved",
    formulations=_FORMS,
    options=NoOptions,
    summary="torque only: improved closed form (fix saturated tendons, redistribute)",
)
class ImprovedClosedForm(_Baseline):
    def solve(self, request: Request, warm_start: np.ndarray | None) -> Output:
        model, q = self.model, request.q
        P, pinv = model.P(q), model.torque_basis(q)[0]
        f, rounds = fix_saturated(P, request.tau_des, self.f_mid, model.f_min, model.f_max, pinv)
        if f is None:
            f = midrange_forces(model, request.tau_des, q)
            return self.output(
                request, f, Status.NUMERICAL_FAILURE, rounds, "the free tendons lost rank"
            )
        return self.output(request, f, Status.SOLVED, rounds, "")


@dataclass(frozen=True)
class QpOptions:
    backend: QpBackendKey = "proxsuite"  #: the QP backend


@register(
    "torque-min2-qp",
    formulations=_FORMS,
    options=QpOptions,
    summary="torque only: minimum 2-norm forces in bounds (one QP)",
    requires=QP_BACKENDS["proxsuite"].requires,
)
class MinNormQp(_Baseline):
    def __init__(
        self, model: HandModel, formulation: Formulation, fopts: StiffnessOptions, options: Any
    ) -> None:
        super().__init__(model, formulation, fopts, options)
        self.qp = build_qp(options.backend, model_qp_shape(model, model.m))
        self.eye, self.zero = np.eye(model.m), np.zeros(model.m)

    def solve(self, request: Request, warm_start: np.ndarray | None) -> Output:
        P = self.model.P(request.q)
        x0 = self.f_mid if warm_start is None else warm_start
        x = self.repaired(request, self.qp.solve(self.eye, self.zero, P.T, request.tau_des, x0))
        if x is None:
            return self.output(request, self.f_mid, Status.NUMERICAL_FAILURE, 1, "QP failed")
        return self.output(request, x, Status.SOLVED, 1, "")


@register(
    "torque-mininf-lp",
    formulations=_FORMS,
    options=NoOptions,
    summary="torque only: minimum peak force in bounds (one LP, HiGHS)",
)
class MinPeakLp(_Baseline):
    def solve(self, request: Request, warm_start: np.ndarray | None) -> Output:
        model = self.model
        P, m = model.P(request.q), model.m
        x = minimise_max_abs(np.eye(m), np.zeros(m), P.T, request.tau_des, model.f_min, model.f_max)
        x = self.repaired(request, x)
        if x is None:
            return self.output(request, self.f_mid, Status.NUMERICAL_FAILURE, 1, "LP failed")
        return self.output(request, x, Status.SOLVED, 1, "")


@dataclass(frozen=True)
class DykstraOptions:
    iterations: int = 20_000  #: at most this many pairs of projections

    def __post_init__(self) -> None:
        if self.iterations < 1:
            raise ValueError("iterations must be >= 1")


@register(
    "torque-dykstra",
    formulations=_FORMS,
    options=DykstraOptions,
    summary="torque only: Dykstra's projections onto the torque plane and the force box",
)
class Dykstra(_Baseline):
    def solve(self, request: Request, warm_start: np.ndarray | None) -> Output:
        model, tau = self.model, request.tau_des
        P, pinv = model.P(request.q), model.torque_basis(request.q)[0]
        x = self.f_mid if warm_start is None else np.asarray(warm_start, float)
        p = np.zeros_like(x)  # Dykstra's corrections, one per set
        r = np.zeros_like(x)
        for k in range(1, self.options.iterations + 1):
            z = x + p
            y = z - pinv @ (P.T @ z - tau)  # onto {P^T f = tau}
            p = z - y
            z = y + r
            x = np.clip(z, model.f_min, model.f_max)  # onto the box
            r = z - x
            if np.max(np.abs(P.T @ x - tau)) <= TORQUE_TOL:
                return self.output(request, x, Status.SOLVED, k, "")
        return self.output(
            request,
            x,
            Status.ITERATION_LIMIT,
            self.options.iterations,
            "torque not reached in the iterations",
        )


__all__ = [
    "ClosedForm",
    "Dykstra",
    "DykstraOptions",
    "ImprovedClosedForm",
    "MinNormQp",
    "MinPeakLp",
    "NoOptions",
    "QpOptions",
]
