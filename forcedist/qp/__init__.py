"""What the QP/LP solvers share: the linearised stiffness error (:mod:`.linearisation`) and the
QP backends, one module per adapter (:mod:`.proxsuite_qp`, :mod:`.clarabel_qp`,
:mod:`.cvxpy_qp`, :mod:`.qpsolvers_qp`) in one table (:mod:`.backends`). The LP, the repair that
makes forces exactly feasible and the status check on the returned forces are in
:mod:`forcedist.feasibility`.

Every QP here is a least-squares QP in the forces,

    min_f  0.5 ||J f + c||^2   s.t.   P(q)^T f = tau_des,   f_min <= f <= f_max,

and every backend receives it in this one form (:class:`LeastSquaresQp`); the backends are rows
of the data table :data:`QP_BACKENDS`, and the solvers that use a QP loop over that table.
"""

from forcedist.qp.backends import QP_BACKENDS, QpBackend, QpBackendKey, build_qp, model_qp_shape
from forcedist.qp.linearisation import StiffnessLinearisation, require_norm
from forcedist.qp.problem import LeastSquaresQp, QpShape

__all__ = [
    "QP_BACKENDS",
    "LeastSquaresQp",
    "QpBackend",
    "QpBackendKey",
    "QpShape",
    "StiffnessLinearisation",
    "build_qp",
    "model_qp_shape",
    "require_norm",
]
