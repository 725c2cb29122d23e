"""One name per solver: the canonical name of every solver is its registered name, the key of
its C export (:data:`forcedist.exported.EXPORTS`) and, as ``c:<name>``, the name of its compiled
form; every other name it is known by is an alias in :data:`SOLVER_ALIASES`, the one table that
``make_solver``, ``solve --solver``, ``bench --solvers``, ``codegen --solver`` and ``c:`` names
resolve through (:func:`canonical_solver`) and ``forcedist solvers`` prints."""

from __future__ import annotations

#: alias -> canonical name; ``c:<alias>`` is ``c:<canonical name>`` (the compiled form)
SOLVER_ALIASES: dict[str, str] = {
    # the registered names of the exact real-time solvers before one name per solver
    "kernel-interior-point": "realtime",
    "kernel-active-set": "active-set",
    # the local iteration of ``realtime``: RealtimeFunctions(method=...)
    "interior-point": "realtime",
    "branch-and-bound": "global",
}

#: what marks the compiled form of a solver
COMPILED_PREFIX = "c:"


def canonical_solver(name: str) -> str:
    """The canonical name of a solver name or alias (``c:<alias>`` gives ``c:<canonical>``);
    a name that is neither is returned as it is (the caller says it is unknown)."""
    base = name.removeprefix(COMPILED_PREFIX)
    return name[: len(name) - len(base)] + SOLVER_ALIASES.get(base, base)


def aliases_of(name: str) -> tuple[str, ...]:
    """The aliases of the canonical name ``name`` (``c:`` ones for a compiled form)."""
    base = name.removeprefix(COMPILED_PREFIX)
    prefix = name[: len(name) - len(base)]
    return tuple(prefix + alias for alias, canonical in SOLVER_ALIASES.items() if canonical == base)


__all__ = [
    "COMPILED_PREFIX",
    "SOLVER_ALIASES",
    "aliases_of",
    "canonical_solver",
]
