"""Tendon routing in a model file, for hands without MJCF: per tendon and joint either a constant
moment arm (a pulley) or two via points, which give the moment arm of a tendon running straight
over the joint.

Via points, in the plane perpendicular to the joint axis with the axis at the origin and angles
counted in the direction of positive q (the proximal link's frame):

```
                    distal link (turns with q)
                      B = b (cos(beta + q), sin(beta + q))
                     /
                    /  straight tendon, length L(q)
       axis  O     /
            (.)---/--- q = 0 line
                 /
                A = a (cos alpha, sin alpha)
              proximal link (fixed)

    L(q)^2 = a^2 + b^2 - 2 a b cos(q + beta - alpha)
    dL/dq  = a b sin(q + beta - alpha) / L(q)                  (the moment arm)
```

so the tendon's length is ``h_i(q) = sum_j h_ij(q_j)`` with ``h_ij = r_ij q_j`` for a pulley of
signed radius r_ij and ``h_ij = L_ij(q_j)`` for via points (up to a constant per tendon, which
neither P nor K_q sees). P(q) = dh/dq and the derivative term of (7.1) come by automatic
differentiation (:class:`~forcedist.model.LengthCoupling`); with pulleys only, P is constant.
The convention is the model's (errata 1): tau = P^T f with P = dh/dq.

In TOML (``forcedist.models.table``):

```toml
joints = ["mcp", "pip"]
tendons = ["flexor", "extensor", "pip_flexor"]

[routing.flexor]
mcp = 0.008                                          # pulley: h += 0.008 q_mcp (m)
pip = { via = [[0.009, -0.6], [0.007, 0.6]] }       # [a, alpha], [b, beta] (m, rad)

[routing.extensor]
mcp = -0.008
pip = -0.006

[routing.pip_flexor]
pip = { via = [[0.009, -0.6], [0.007, 0.6]] }
```
A joint a tendon does not cross is left out of its table.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forcedist.backend import Expr, Ops
from forcedist.model import ConstantCoupling, Coupling, LengthCoupling, length_blocks


@dataclass(frozen=True)
class Pulley:
    """A constant moment arm r (m, signed): h = r q."""

    radius: float

    def length(self, ops: Ops, q: Expr) -> Expr:
        return self.radius * q


@dataclass(frozen=True)
class ViaPoints:
    """A straight tendon from A = a (cos alpha, sin alpha) on the proximal link to
    B = b (cos(beta + q), sin(beta + q)) on the distal one: L(q) of the module docstring."""

    a: float
    alpha: float
    b: float
    beta: float

    def __post_init__(self) -> None:
        if not (self.a > 0 and self.b > 0):
            raise ValueError("via point distances must be > 0")

    def length(self, ops: Ops, q: Expr) -> Expr:
        a, b = self.a, self.b
        return ops.sqrt(a * a + b * b - 2.0 * a * b * ops.cos(q + self.beta - self.alpha))

    def arm(self, q: float) -> float:
        """dL/dq, the moment arm, in closed form (for tests and documentation)."""
        a, b, phi = self.a, self.b, q + self.beta - self.alpha
        return a * b * np.sin(phi) / np.sqrt(a * a + b * b - 2.0 * a * b * np.cos(phi))


Crossing = Pulley | ViaPoints


@dataclass(frozen=True)
class Routing:
    """``crossings[i]`` maps joint index -> crossing for tendon i."""

    n: int
    crossings: tuple[dict[int, Crossing], ...]

    def lengths(self, ops: Ops, q: Expr) -> Expr:
        out = []
        for tendon in self.crossings:
            parts = [c.length(ops, q[j]) for j, c in sorted(tendon.items())]
            total = parts[0]
            for p in parts[1:]:
                total = total + p
            out.append(total)
        return ops.stack(out)

    def coupling(self) -> Coupling:
        if all(isinstance(c, Pulley) for t in self.crossings for c in t.values()):
            P = np.zeros((len(self.crossings), self.n))
            for i, t in enumerate(self.crossings):
                for j, c in t.items():
                    assert isinstance(c, Pulley)  # every crossing is (the test above)
                    P[i, j] = c.radius
            return ConstantCoupling(P)
        return LengthCoupling(self.lengths, block_structure=length_blocks(self.lengths, self.n))


__all__ = [
    "Crossing",
    "Pulley",
    "Routing",
    "ViaPoints",
]
