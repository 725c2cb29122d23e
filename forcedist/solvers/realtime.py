"""The exact real-time solver of (7.6) registered as ``realtime`` and, with the active-set
local method, ``active-set`` (their aliases ``kernel-interior-point``, ``kernel-active-set``:
:data:`forcedist.solver_names.SOLVER_ALIASES`): thin adapters around
:class:`forcedist.exported.realtime.RealtimeFunctions`, the CasADi functions the code generator
also exports (method, guarantees and limits: see :mod:`forcedist.exported.realtime` and
:mod:`forcedist.exported.active_set`)."""

from __future__ import annotations

import numpy as np

from forcedist.exported.driver import STATUS_CODES, batch_arrays
from forcedist.exported.options import RealtimeOptions
from forcedist.exported.realtime import RealtimeFunctions
from forcedist.formulations.base import Formulation, StiffnessOptions
from forcedist.model import HandModel
from forcedist.problem import Request, Status
from forcedist.solvers.registry import Output, register


@register(
    "realtime",
    formulations=("7.6",),
    optimality="local",
    options=RealtimeOptions,
    requires=("casadi",),
    summary="(7.6) exactly: multi-start interior point in the kernel of P^T, fixed budget (C)",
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
        f, code, iterations = self.functions.run(request.tau_des, request.K_des, q, warm_start)
        return Output(f=f, status=STATUS_CODES[code], iterations=iterations)

    def solve_batch(self, requests: list[Request]) -> tuple[np.ndarray, list[Status]]:
        """Forces (B x m) and statuses of validated requests, cold-started, in mapped calls on
        two threads; the same answers as :meth:`solve` one at a time."""
        F, codes, _ = self.functions.run_batch(*batch_arrays(self.model, requests))
        return F, [STATUS_CODES[c] for c in codes]


@register(
    "active-set",
    formulations=("7.6",),
    optimality="local",
    options=RealtimeOptions,
    requires=("casadi",),
    summary="(7.6) exactly: multi-start primal active set in the kernel of P^T, fixed budget (C)",
)
class ActiveSet(Realtime):
    """The same solver with the active-set iteration (:mod:`forcedist.exported.active_set`)."""

    method = "active-set"


__all__ = [
    "ActiveSet",
    "Realtime",
]
