"""The small set of backend-neutral operations the mathematics is written against.

Every formulation, spring law and coupling is written once against :class:`Ops` and is then
built as a CasADi SX expression graph (``CASADI``, for IPOPT and C code generation) or as a JAX
function (``JAX``, for jit/vmap/grad; JAX is imported on first use of ``JAX``). Vectors are
CasADi column vectors or 1-D JAX arrays; both support ``+ - * / @``, ``.T`` and integer
indexing, so formulation code uses those directly.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

Expr = Any  # a CasADi SX/DM or a JAX array


@dataclass(frozen=True)
class Ops:
    """One backend: elementwise maths, reductions, constants and automatic differentiation."""

    name: str
    sqrt: Callable[[Expr], Expr]
    exp: Callable[[Expr], Expr]
    log: Callable[[Expr], Expr]
    sin: Callable[[Expr], Expr]
    cos: Callable[[Expr], Expr]
    abs: Callable[[Expr], Expr]
    maximum: Callable[[Expr, Expr], Expr]
    minimum: Callable[[Expr, Expr], Expr]
    where: Callable[[Expr, Expr, Expr], Expr]
    sum: Callable[[Expr], Expr]
    max: Callable[[Expr], Expr]
    diag: Callable[[Expr], Expr]
    stack: Callable[[Sequence[Expr]], Expr]
    const: Callable[[Any], Expr]
    jacobian: Callable[[Callable[[Expr], Expr], Expr], Expr]
    hessian: Callable[[Callable[[Expr], Expr], Expr], Expr]

    def piecewise_cubic(self, x: Expr, breaks: np.ndarray, coeffs: np.ndarray) -> Expr:
        """Evaluate a piecewise cubic elementwise: on [breaks[j], breaks[j+1]),
        ``sum_k coeffs[k, j] (x - breaks[j])**(3-k)`` (scipy PPoly layout). Outside, the end pieces
        extend; callers clamp ``x`` to the breakpoints and add their own extension."""
        if self.name == "jax":
            from forcedist._jax import jnp

            idx = jnp.clip(
                jnp.searchsorted(jnp.asarray(breaks), x, side="right") - 1, 0, len(breaks) - 2
            )
            c = jnp.asarray(coeffs)[:, idx]
            d = x - jnp.asarray(breaks)[idx]
            return ((c[0] * d + c[1]) * d + c[2]) * d + c[3]
        out = None
        for j in range(len(breaks) - 1):
            d = x - breaks[j]
            piece = ((coeffs[0, j] * d + coeffs[1, j]) * d + coeffs[2, j]) * d + coeffs[3, j]
            out = piece if out is None else ca.if_else(x >= breaks[j], piece, out)
        return out


def _ca_stack(xs: Sequence[Expr]) -> Expr:
    return ca.vertcat(*xs)


CASADI = Ops(
    name="casadi",
    sqrt=ca.sqrt,
    exp=ca.exp,
    log=ca.log,
    sin=ca.sin,
    cos=ca.cos,
    abs=ca.fabs,
    maximum=ca.fmax,
    minimum=ca.fmin,
    where=ca.if_else,
    sum=lambda x: ca.sum1(ca.sum2(x)),
    max=ca.mmax,
    diag=ca.diag,
    stack=_ca_stack,
    const=lambda a: ca.DM(np.asarray(a, dtype=float)),
    jacobian=lambda fn, q: ca.jacobian(fn(q), q),
    hessian=lambda fn, q: ca.hessian(fn(q), q)[0],
)


def __getattr__(name: str) -> Any:
    """``JAX``, the JAX backend, built (and JAX imported) on first access (see
    :mod:`forcedist._jax`)."""
    if name == "JAX":
        from forcedist import _jax

        return _jax.JAX
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
