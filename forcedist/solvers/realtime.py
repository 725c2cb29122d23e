"""The exact real-time solver of (7.6) registered as ``realtime`` and, with the active-set
local method, ``active-set`` (their aliases ``kernel-interior-point``, ``kernel-active-set``:
:data:`forcedist.solver_names.SOLVER_ALIASES`): thin adapters around
:class:`forcedist.exported.realtime.RealtimeFunctions`, the CasADi functions the code generator
also exports (method, guarantees and limits: see :mod:`forcedist.exported.realtime` and
:mod:`forcedist.exported.active_set`)."""

from __future__ import annotations

import math

import numpy as np

from forcedist.exported.driver import STATUS_CODES, Answer, batch_arrays
from forcedist.exported.options import RealtimeOptions
from forcedist.exported.realtime import RealtimeFunctions
from forcedist.formulations.base import Formulation, StiffnessOptions
from forcedist.model import HandModel
from forcedist.problem import Request, Status
from forcedist.solvers.registry import Output, register


@register(
    "realtime",
    formulations=("7.6",),
    optimality="certified",
    options=RealtimeOptions,
    requires=("casadi",),
    summary="(7.6) exactly: certify, else multi-start interior point in the kernel of P^T (C)",
)
class Realtime:
    method = "realtime"

    def __init__(
        self,
        model: HandModel,
        formulation: Formulation,
        fopts: StiffnessOptions,
        options: RealtimeOptions,
    ) -> None:
        self.model = model
        self.functions = RealtimeFunctions(model, formulation, fopts, options, method=self.method)

    def solve(self, request: Request, warm_start: np.ndarray | None) -> Output:
        q = self.model.q_nominal if request.q is None else request.q
        a = self.functions.run(request.tau_des, request.K_des, q, warm_start)
        return Output(a.f, STATUS_CODES[a.code], a.iterations, certificate(a))

    def solve_batch(self, requests: list[Request]) -> tuple[np.ndarray, list[Status]]:
        """Forces (B x m) and statuses of validated requests, cold-started, in mapped calls on
        two threads; the same answers as :meth:`solve` one at a time."""
        F, codes, *_ = self.functions.run_batch(*batch_arrays(self.model, requests))
        return F, [STATUS_CODES[c] for c in codes]


def certificate(a: Answer) -> dict:
    """The answer's certificate as :class:`Output` info (the keys of ``global``'s): the label
    ``certified`` and, where the starts reached a bound, ``lower_bound`` and ``gap``."""
    info: dict = {"certified": bool(a.certified)}
    if math.isfinite(a.lower_bound):
        info.update(lower_bound=float(a.lower_bound), gap=float(a.gap))
    return info


@register(
    "active-set",
    formulations=("7.6",),
    optimality="certified",
    options=RealtimeOptions,
    requires=("casadi",),
    summary="(7.6) exactly: certify, else multi-start primal active set in the kernel (C)",
)
class ActiveSet(Realtime):
    """The same solver with the active-set iteration (:mod:`forcedist.exported.active_set`)."""

    method = "active-set"


__all__ = [
    "ActiveSet",
    "Realtime",
]
