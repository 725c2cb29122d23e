"""(7.6): stiffness error subject to the exact torque and hard force bounds.

    min_f  0.5 ||W o (K_q(f) - K_des)||_F^2      (or max_ij |W o (K_q - K_des)|, (7.10))
    s.t.   P(q)^T f = tau_des                     (errata 1: the text prints P f)
           f_min <= f <= f_max

W is the element-wise weight (errata 6). This is the problem every benchmark measures against.
"""

from __future__ import annotations

from forcedist.backend import Expr, Ops
from forcedist.formulations.base import (
    Formulation,
    Params,
    StiffnessOptions,
    Terms,
    stiffness_residual,
)
from forcedist.model import HandModel


def terms(ops: Ops, model: HandModel, f: Expr, p: Params, opts: StiffnessOptions) -> Terms:
    return Terms(
        forces=f,
        stiffness=stiffness_residual(ops, model, f, p, opts),
        stiffness_weight=1.0,
        penalty=0.0,
        torque_equality=True,
        hard_bounds=True,
    )


FORMULATION = Formulation(
    key="7.6",
    name="constrained",
    summary="stiffness error, exact torque, hard force bounds",
    variable="f",
    options=StiffnessOptions,
    terms=terms,
)

__all__ = [
    "FORMULATION",
    "terms",
]
