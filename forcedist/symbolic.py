"""CasADi symbols for the request parameters, and their numeric packing (shared by every
CasADi-based solver and by code generation)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from forcedist.formulations.base import Params
from forcedist.model import HandModel


def casadi_params(model: HandModel) -> tuple[Params, ca.SX]:
    """Symbolic :class:`Params` and the flat parameter vector they are read from:
    [tau_des (n), vec K_des (n^2), q (n), f0 (m), vec basis (m r)], column-major."""
    n, m, r = model.n, model.m, model.kernel_dim
    p = ca.SX.sym("p", n + n * n + n + m + m * r)
    parts = ca.vertsplit(p, np.cumsum([0, n, n * n, n, m, m * r]).tolist())
    params = Params(
        tau_des=parts[0],
        K_des=ca.reshape(parts[1], n, n),
        q=parts[2],
        f0=parts[3],
        basis=ca.reshape(parts[4], m, r),
    )
    return params, p


def pack_params(p: Params) -> np.ndarray:
    """The numeric parameter vector of :func:`casadi_params`."""
    return np.concatenate(
        [
            np.ravel(p.tau_des),
            np.ravel(p.K_des, order="F"),
            np.ravel(p.q),
            np.ravel(p.f0),
            np.ravel(p.basis, order="F"),
        ]
    )


__all__ = [
    "casadi_params",
    "pack_params",
]
