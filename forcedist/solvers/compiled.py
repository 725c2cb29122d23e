"""The exported solvers compiled to C and run in-process: ``c:realtime`` ((7.6), the exact
interior point), ``c:active-set`` (the same with the active-set local method) and
``c:gradient`` ((7.7), Algorithm 2). Building one generates the package
(:mod:`forcedist.codegen`), compiles it with the strict C99 flags on first use, caches it, and
loads it with ctypes; ``solve`` then is one C call (``<prefix>_solve_ws``) on buffers bound
once (:class:`~forcedist.codegen.build.CompiledLibrary`), ``solve_batch`` a chunked two-thread C
loop. The answers are the
Python drivers' (:meth:`forcedist.exported.driver.Exported.run`) to rounding; the C outputs
are always finite and in bounds (see the package README)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from forcedist.codegen.build import CompiledLibrary, compiled_package
from forcedist.exported.driver import STATUS_CODES, batch_arrays
from forcedist.exported.gradient import GradientOptions
from forcedist.exported.options import RealtimeOptions
from forcedist.formulations.base import Formulation, StiffnessOptions
from forcedist.model import HandModel
from forcedist.problem import Request, Status
from forcedist.solvers.registry import Output, register


class _Compiled:
    export = ""

    def __init__(
        self, model: HandModel, formulation: Formulation, fopts: StiffnessOptions, options: Any
    ) -> None:
        self.model = model
        self.package = compiled_package(model, self.export, fopts, options)
        self.library = CompiledLibrary(self.package)

    def solve(self, request: Request, warm_start: np.ndarray | None) -> Output:
        q = self.model.q_nominal if request.q is None else request.q
        f, code, iterations, fallback = self.library.solve(
            request.tau_des, request.K_des, q, warm_start
        )
        info: dict[str, Any] = {"used_fallback": fallback}
        if self.export != "gradient":
            certified, lower, gap = self.library.certificate()
            info["certified"] = certified
            if math.isfinite(lower):
                info.update(lower_bound=lower, gap=gap)
        return Output(f, STATUS_CODES[code], iterations, info)

    def solve_batch(self, requests: list[Request]) -> tuple[np.ndarray, list[Status]]:
        """Forces (B x m) and statuses, cold-started, in C on two threads."""
        F, codes, _ = self.library.solve_batch(*batch_arrays(self.model, requests))
        return F, [STATUS_CODES[c] for c in codes]


@register(
    "c:realtime",
    formulations=("7.6",),
    optimality="certified",
    options=RealtimeOptions,
    requires=("casadi",),
    summary="the exact solver `realtime` as generated C, compiled and cached, called via ctypes",
)
class CompiledRealtime(_Compiled):
    export = "realtime"


@register(
    "c:active-set",
    formulations=("7.6",),
    optimality="certified",
    options=RealtimeOptions,
    requires=("casadi",),
    summary="the exact solver `active-set` as generated C, compiled and cached, called via ctypes",
)
class CompiledActiveSet(_Compiled):
    export = "active-set"


@register(
    "c:gradient",
    formulations=("7.7",),
    options=GradientOptions,
    requires=("casadi",),
    summary="Algorithm 2 on (7.7) as generated C, compiled and cached, called via ctypes",
)
class CompiledGradient(_Compiled):
    export = "gradient"


__all__ = [
    "CompiledActiveSet",
    "CompiledGradient",
    "CompiledRealtime",
]
