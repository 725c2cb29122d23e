"""The exported solvers: sets of CasADi functions with one driver protocol, evaluated in Python
by the registered solvers and written to C by :mod:`forcedist.codegen`. This layer sits below
both :mod:`forcedist.solvers` and :mod:`forcedist.codegen` and imports neither.

- :mod:`.sx`: SX building blocks (comparisons, reductions, Cholesky, the kernel basis);
- :mod:`.interior_point`: the primal-dual interior-point iteration, its options and tolerances;
- :mod:`.active_set`: the primal active-set iteration, the alternative local method of (7.6);
- :mod:`.driver`: the driver protocol :class:`Exported`, its loop and the status codes;
- :mod:`.request`: the input check, per-call data and closest-torque fallback they share;
- :mod:`.realtime`: (7.6) exactly, :class:`RealtimeFunctions`;
- :mod:`.gradient`: Algorithm 2 on (7.7), :class:`GradientFunctions` (and its loop body).

:data:`EXPORTS` names them; :func:`resolve_export` turns a solver name and option values into
what builds them, :func:`build_export` builds them.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

from forcedist.errors import UsageError
from forcedist.exported.driver import STATUS_CODES, Exported
from forcedist.exported.gradient import GradientFunctions, GradientOptions
from forcedist.exported.options import RealtimeOptions
from forcedist.exported.realtime import RealtimeFunctions
from forcedist.formulations import get_formulation
from forcedist.formulations.base import StiffnessOptions
from forcedist.model import HandModel
from forcedist.options import split_options
from forcedist.solver_names import canonical_solver


@dataclass(frozen=True)
class Export:
    name: str  #: its key in :data:`EXPORTS`: the solver that runs the same functions in Python
    options: type  #: its options dataclass
    formulation: str
    builder: Any
    title: str  #: for the generated files
    method: str  #: one paragraph for the package README


#: the exportable solvers, by their canonical names (``forcedist codegen --solver`` takes these
#: and their aliases, :data:`forcedist.solver_names.SOLVER_ALIASES`)
EXPORTS: dict[str, Export] = {
    "realtime": Export(
        "realtime",
        RealtimeOptions,
        "7.6",
        RealtimeFunctions,
        "the exact real-time solver of (7.6)",
        "The exact solver of (7.6): the stiffness error 0.5 ||K_q(f) - K_des||_F^2 minimised with "
        "the torque exact (f = f_0(tau) + W alpha, W a basis of ker P^T) and the force bounds "
        "hard, by a primal-dual interior point in the kernel coordinates alpha (one small "
        "Cholesky solve per iteration) from 1 + 2r structured starts (the previous tick or the "
        "mid-range point, and points towards the force polytope's boundary along the kernel "
        "axes), the best kept, within one fixed iteration budget.",
    ),
    "active-set": Export(
        "active-set",
        RealtimeOptions,
        "7.6",
        functools.partial(RealtimeFunctions, method="active-set"),
        "the exact real-time solver of (7.6), active-set iteration",
        "The exact solver of (7.6) as `realtime` (torque exact in the kernel coordinates alpha, "
        "force bounds hard, the same 1 + 2r structured starts and fixed iteration budget), "
        "each start a primal active-set iteration: Gauss-Newton steps with the tendons of the "
        "working set held on their bounds (a Schur complement on the held rows), a ratio test "
        "adding the first bound met, the held tendon of the most negative multiplier released.",
    ),
    "gradient": Export(
        "gradient",
        GradientOptions,
        "7.7",
        GradientFunctions,
        "the projected gradient search of (7.7) (Algorithm 2)",
        "Algorithm 2 of the source: a gradient search on (7.7) in the kernel of P^T (exact "
        "torque) with boundary potentials for the force limits, a fixed number of iterations; "
        "an answer outside the limits is replaced by the closest-torque forces (status "
        "iteration limit).",
    ),
}


def export_key(solver: str) -> str:
    """The key of :data:`EXPORTS` for a solver name, alias or ``c:<name>``; else a
    :class:`UsageError` listing what can be exported."""
    key = canonical_solver(solver.removeprefix("c:"))
    if key in EXPORTS:
        return key
    raise UsageError(f"solver {solver!r} cannot be exported to C; exportable: {', '.join(EXPORTS)}")


@dataclass(frozen=True)
class ResolvedExport:
    key: str  #: in :data:`EXPORTS`
    formulation_options: StiffnessOptions
    options: Any  #: the solver's options dataclass


def resolve_export(solver: str, options: dict[str, Any] | None = None) -> ResolvedExport:
    """The export of ``solver`` (a name, alias or ``c:<name>``) with ``options`` (the solver's
    and the formulation's mixed, as for :func:`forcedist.solve.make_solver`) sorted into their
    dataclasses; a :class:`UsageError` for a solver that is not exported or an unknown option."""
    key = export_key(solver)
    spec = EXPORTS[key]
    solver_opts, form_opts = split_options(
        spec, get_formulation(spec.formulation), dict(options or {})
    )
    return ResolvedExport(key, form_opts, solver_opts)


def build_export(
    model: HandModel, key: str, fopts: StiffnessOptions, options: Any, prefix: str = "fd"
) -> Exported:
    """The exported functions of ``EXPORTS[key]`` from option dataclasses."""
    spec = EXPORTS[key]
    return spec.builder(model, get_formulation(spec.formulation), fopts, options, prefix)


def exported(
    model: HandModel, solver: str, options: dict[str, Any] | None = None, prefix: str = "fd"
) -> Exported:
    """The exported functions of ``solver`` for ``model``; ``options`` as for
    :func:`resolve_export`."""
    r = resolve_export(solver, options)
    return build_export(model, r.key, r.formulation_options, r.options, prefix)


__all__ = [
    "EXPORTS",
    "STATUS_CODES",
    "Export",
    "Exported",
    "GradientFunctions",
    "GradientOptions",
    "RealtimeFunctions",
    "RealtimeOptions",
    "ResolvedExport",
    "build_export",
    "export_key",
    "exported",
    "resolve_export",
]
