"""One base exception; the CLI prints any :class:`ForcedistError` as one line and exits 2."""

from __future__ import annotations


class ForcedistError(Exception):
    """Base class of every error forcedist raises on purpose (user errors, not bugs)."""


class UsageError(ForcedistError):
    """A bad command line, option or file: the message says what to change."""


class UnknownNameError(UsageError):
    """An unknown model, formulation or solver name; the message lists the known ones."""

    def __init__(self, kind: str, name: str, known: list[str]) -> None:
        super().__init__(f"unknown {kind} {name!r}; known: {', '.join(sorted(known))}")


class FieldError(UsageError):
    """A field of a model file, request or option is invalid: ``field`` names it."""

    def __init__(self, field: str, problem: str, source: str = "") -> None:
        self.field = field
        self.problem = problem
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{field}: {problem}")


class SolverUnavailableError(UsageError):
    """The solver's backend package is not installed; the message gives the install command."""


__all__ = [
    "FieldError",
    "ForcedistError",
    "SolverUnavailableError",
    "UnknownNameError",
    "UsageError",
]
