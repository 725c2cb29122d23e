"""The two built-in models: an Awiwi-like index finger and thumb.

Representative numbers chosen for this toolkit, not DLR data: the geometry and the spring law
have the shape and magnitude of the Awiwi Hand's fingers so that the benchmark is realistic.
"""

from __future__ import annotations

import numpy as np

from forcedist.backend import Expr, Ops
from forcedist.model import ConstantCoupling, HandModel, LengthCoupling
from forcedist.springs import QuadraticSpring

#: Every tendon of both built-in models: f(h) = 1000 h + 4e6 h^2 (N, m).
AWIWI_SPRING = QuadraticSpring(k0=1000.0, c=4.0e6)
F_MIN, F_MAX = 5.0, 120.0

INDEX_COUPLING = np.array(
    [
        [0.006, 0.009, 0.0, 0.0],
        [-0.006, 0.009, 0.0, 0.0],
        [0.006, -0.009, 0.0, 0.0],
        [-0.006, -0.009, 0.0, 0.0],
        [0.0, 0.009, 0.007, 0.0],
        [0.0, -0.009, -0.007, 0.0],
        [0.0, 0.009, 0.007, 0.005],
        [0.0, -0.009, -0.007, -0.005],
    ]
)


def _finger(name: str, joints: list[str], coupling, description: str) -> HandModel:
    m = 8
    return HandModel(
        name=name,
        joints=tuple(joints),
        tendons=tuple(f"t{i + 1}" for i in range(m)),
        f_min=np.full(m, F_MIN),
        f_max=np.full(m, F_MAX),
        springs=(AWIWI_SPRING,) * m,
        coupling=coupling,
        q_nominal=np.zeros(len(joints)),
        description=description,
    )


def awiwi_index() -> HandModel:
    """Awiwi-like index finger: joints [abd, mcp, pip, dip], tendons t1..t8, constant coupling
    (the matrix above, m), quadratic springs k_t(f) = sqrt(k0^2 + 4 c f), forces in [5, 120] N.
    Representative numbers, not DLR data."""
    return _finger(
        "awiwi-index",
        ["abd", "mcp", "pip", "dip"],
        ConstantCoupling(INDEX_COUPLING),
        "Awiwi-like index finger, constant coupling (representative numbers, not DLR data)",
    )


# Thumb geometry. The base (joints cmc_abd = q0 about x, cmc_flex = q1 about y) is a universal
# joint; tendon i (i = 0..3) runs straight from a fixed anchor b_i = (rho cos phi_i, rho sin phi_i,
# -d) below the joint to an attachment a_i = (rho cos phi_i, rho sin phi_i, l) on the moving link,
# phi_i = 45 + 90 i degrees. Its length |R(q0, q1) a_i - b_i| gives moment arms of about
# rho / sqrt(2) = 5.7 mm at q = 0 that change with q (so dP/dq != 0). The distal pair (mcp = q2,
# ip = q3) has constant routing over pulleys of radii r2, r3, like the index's pip/dip.
THUMB_RHO, THUMB_L, THUMB_D = 0.008, 0.020, 0.030
THUMB_R2, THUMB_R3 = 0.008, 0.005
_PHI = np.deg2rad([45.0, 135.0, 225.0, 315.0])


def thumb_lengths(ops: Ops, q: Expr) -> Expr:
    """Tendon lengths h(q) of the thumb (m), up to a constant offset per tendon."""
    c0, s0, c1, s1 = ops.cos(q[0]), ops.sin(q[0]), ops.cos(q[1]), ops.sin(q[1])
    lengths = []
    for phi in _PHI:
        x, y, z = THUMB_RHO * np.cos(phi), THUMB_RHO * np.sin(phi), THUMB_L
        # R = R_y(q1) R_x(q0) applied to a_i
        y0, z0 = c0 * y - s0 * z, s0 * y + c0 * z
        x1, z1 = c1 * x + s1 * z0, -s1 * x + c1 * z0
        dx, dy, dz = x1 - x, y0 - y, z1 + THUMB_D
        lengths.append(ops.sqrt(dx * dx + dy * dy + dz * dz))
    r2, r3 = THUMB_R2, THUMB_R3
    lengths += [r2 * q[2], -r2 * q[2], r2 * q[2] + r3 * q[3], -r2 * q[2] - r3 * q[3]]
    return ops.stack(lengths)


def awiwi_thumb() -> HandModel:
    """Awiwi-like thumb: joints [cmc_abd, cmc_flex, mcp, ip]; a 2-joint base driven by t1..t4
    whose moment arms depend on q (straight tendons over a universal joint, see
    :func:`thumb_lengths`) and a distal pair t5..t8 with constant routing, hence the
    block-diagonal P(q) the source describes. Same springs and limits as the index.
    Representative numbers, not DLR data."""
    return _finger(
        "awiwi-thumb",
        ["cmc_abd", "cmc_flex", "mcp", "ip"],
        LengthCoupling(
            thumb_lengths, block_structure=(((0, 1, 2, 3), (0, 1)), ((4, 5, 6, 7), (2, 3)))
        ),
        "Awiwi-like thumb, position-dependent block-diagonal coupling "
        "(representative numbers, not DLR data)",
    )


__all__ = [
    "AWIWI_SPRING",
    "F_MAX",
    "F_MIN",
    "INDEX_COUPLING",
    "THUMB_D",
    "THUMB_L",
    "THUMB_R2",
    "THUMB_R3",
    "THUMB_RHO",
    "awiwi_index",
    "awiwi_thumb",
    "thumb_lengths",
]
