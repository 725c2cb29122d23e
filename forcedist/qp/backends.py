"""The QP backends as rows of one table (:data:`QP_BACKENDS`): key, summary, the modules each
imports, and how to build it for a :class:`~forcedist.qp.problem.QpShape`."""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING, Literal

from forcedist.errors import SolverUnavailableError
from forcedist.model import HandModel
from forcedist.qp.clarabel_qp import ClarabelQp
from forcedist.qp.cvxpy_qp import CvxpyQp
from forcedist.qp.problem import LeastSquaresQp, QpShape
from forcedist.qp.proxsuite_qp import ProxsuiteQp
from forcedist.qp.qpsolvers_qp import QPSOLVERS, QpsolversQp


@dataclass(frozen=True)
class QpBackend:
    key: str  #: the solver-name suffix and the value of the ``backend`` options
    summary: str
    requires: tuple[str, ...]  #: modules it imports
    build: Callable[[QpShape], LeastSquaresQp]

    @property
    def installed(self) -> bool:
        return all(importlib.util.find_spec(mod) is not None for mod in self.requires)

    def check_installed(self) -> None:
        missing = [mod for mod in self.requires if importlib.util.find_spec(mod) is None]
        if missing:
            raise SolverUnavailableError(
                f"QP backend {self.key!r} needs {', '.join(missing)}, which is not installed: "
                f"pip install {' '.join(missing)}"
            )


QP_BACKENDS: dict[str, QpBackend] = {
    b.key: b
    for b in (
        QpBackend(
            "proxsuite",
            "ProxQP dense (proxsuite API, updated in place)",
            ("proxsuite",),
            ProxsuiteQp,
        ),
        QpBackend(
            "clarabel", "Clarabel (own API, data updated in place)", ("clarabel",), ClarabelQp
        ),
        QpBackend(
            "cvxpy",
            "cvxpy + Clarabel (DPP parameters, compiled once)",
            ("cvxpy", "clarabel"),
            CvxpyQp,
        ),
        *(
            QpBackend(
                key,
                f"{name} through qpsolvers",
                ("qpsolvers", module),
                partial(QpsolversQp, name=name, settings=settings, warm=warm),
            )
            for name, key, module, warm, settings in QPSOLVERS
        ),
    )
}

if TYPE_CHECKING:  # statically a name; the names are data (QP_BACKENDS)
    QpBackendKey = str
else:
    #: the ``backend`` option of the solvers that take one: a Literal of the table's keys, so
    #: that an option value is checked against them when coerced
    QpBackendKey = Literal[tuple(QP_BACKENDS)]


def build_qp(key: str, shape: QpShape) -> LeastSquaresQp:
    """The backend ``key`` built for ``shape``; a :class:`SolverUnavailableError` if missing."""
    backend = QP_BACKENDS[key]
    backend.check_installed()
    return backend.build(shape)


def model_qp_shape(model: HandModel, rows: int) -> QpShape:
    """The QP shape of (7.6) on ``model``: m forces, n torque equalities, the force bounds."""
    return QpShape(rows, model.m, model.n, model.f_min, model.f_max)


__all__ = [
    "QP_BACKENDS",
    "QpBackend",
    "QpBackendKey",
    "build_qp",
    "model_qp_shape",
]
