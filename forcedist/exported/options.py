"""The options of the exported solvers' iterations: :class:`RealtimeOptions`, shared by the
interior point (:mod:`.interior_point`) and the active set (:mod:`.active_set`) of the exact
real-time solver and by the closest-torque fallback, and the iteration caps every exported
solver's options are checked against."""

from __future__ import annotations

from dataclasses import dataclass

#: the most iterations an option of an exported solver may ask for (``max_iter``,
#: ``start_iter``, ``fallback_iter``, the gradient's ``iterations``): the C driver counts them
#: in an ``int`` (the total over the 1 + 2r starts, checked against :data:`C_INT_MAX`, is then
#: far below it for every hand of up to 256 tendons), and writing a package runs its test
#: vectors to the cap in Python (about 0.1 ms an iteration each)
MAX_ITERATIONS = 100_000
#: the most boxes the certificate's search may take (the C driver's queue holds boxes + 1)
MAX_BOXES = 4096
#: the C driver's iteration counter is an ``int`` (32 bits on every target of the package)
C_INT_MAX = 2**31 - 1


def check_iterations(options: object, *names: str) -> None:
    """A :class:`ValueError` naming the first of these iteration-count fields of ``options``
    that is not from 1 to :data:`MAX_ITERATIONS`."""
    for name in names:
        value = getattr(options, name)
        if not 1 <= value <= MAX_ITERATIONS:
            raise ValueError(f"{name} must be from 1 to {MAX_ITERATIONS}, got {value}")


@dataclass(frozen=True)
class RealtimeOptions:
    #: cap on the interior-point iterations of the first start (the previous tick, or the
    #: mid-range point): a 3-tendon request of the multimodality issue needs 37
    max_iter: int = 40
    #: the further 2r structured starts (:mod:`forcedist.exported.realtime`); False: the first
    #: start only (the single-start solver)
    multistart: bool = True
    #: iterations each further start adds to the total budget (with what earlier starts left,
    #: which the joins of :mod:`.driver` make most of it): 3 to 8 reached the same shares at the
    #: certified optimum on every suite (benchmarks/tools/check_realtime.py); 4 keeps a margin
    start_iter: int = 4
    #: converged when s^T z <= tol (1 + phi), ||dual residual|| <= tol_dual (1 + ||J^T r||) and
    #: ||primal residual|| <= PRIMAL_TOL (2-norms; the interior point's primal measure is the
    #: 1-norm its line search sums)
    tol: float = 1.0e-10
    tol_dual: float = 1.0e-6
    fallback_iter: int = 30  #: iteration cap of the closest-torque fallback (.closest_torque)
    #: interior-point boxes of the certificate's search on the first start's answer at most,
    #: after its corner bounds (:mod:`.box_certificate`); 0: no search, the Lagrangian bound
    #: alone. The corner bounds certify awiwi-index's random and stress requests with none;
    #: on 40 random awiwi-thumb requests 4, 8, 16 and 32 boxes certified 12, 13, 17 and 17
    #: single-start answers, on 40 sheath-hand ones 22, 26, 27 and 28
    boxes: int = 16

    def __post_init__(self) -> None:
        check_iterations(self, "max_iter", "start_iter", "fallback_iter")
        if not 0 <= self.boxes <= MAX_BOXES:
            raise ValueError(f"boxes must be from 0 to {MAX_BOXES}, got {self.boxes}")
        if not (self.tol > 0 and self.tol_dual > 0):
            raise ValueError("tol and tol_dual must be > 0")


__all__ = [
    "C_INT_MAX",
    "MAX_BOXES",
    "MAX_ITERATIONS",
    "RealtimeOptions",
    "check_iterations",
]
