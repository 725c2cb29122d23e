"""(7.5): weighted stiffness and torque errors, forces bounded.

    min_f  beta_1 0.5 ||W o (K_q(f) - K_des)||^2 + beta_2 ||P^T f - tau_des||^2
    s.t.   f_min <= f <= f_max

The torque is only approximated: this is the formulation the source rejects for stability.
"""

from __future__ import annotations

from dataclasses import dataclass

from forcedist.backend import Expr, Ops
from forcedist.formulations.base import (
    Formulation,
    Params,
    StiffnessOptions,
    Terms,
    stiffness_residual,
)
from forcedist.model import HandModel


@dataclass(frozen=True)
class Options(StiffnessOptions):
    beta1: float = 1.0
    #: torque error weight, per Nm^2; large so that the torque error is small
    beta2: float = 1.0e3


def terms(ops: Ops, model: HandModel, f: Expr, p: Params, opts: Options) -> Terms:
    e = model.joint_torque(ops, f, p.q) - p.tau_des
    return Terms(
        forces=f,
        stiffness=stiffness_residual(ops, model, f, p, opts),
        stiffness_weight=opts.beta1,
        penalty=opts.beta2 * ops.sum(e * e),
        torque_equality=False,
        hard_bounds=True,
    )


FORMULATION = Formulation(
    key="7.5",
    name="weighted",
    summary="weighted stiffness + torque error, hard force bounds",
    variable="f",
    options=Options,
    terms=terms,
)

__all__ = [
    "FORMULATION",
    "Options",
    "terms",
]
