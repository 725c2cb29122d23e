"""The small set of backend-neutral operations the mathematics is written against.

Every formulation, spring law and coupling is written once against :class:`Ops` and is then
built as a CasADi SX expression graph (``CASADI``, for IPOPT and C code generation) or as a JAX
function (``JAX``, for jit/vmap/grad; JAX is imported on first use of ``JAX``). Vectors are
CasADi column vectors or 1-D JAX arrays; both support ``+ - * / @``, ``.T`` and integer
indexing, so formulation code uses those directly. :class:`Evaluator` evaluates a CasADi
function on NumPy values at a fraction of a plain call's cost.
"""

from __future__ import annotations

import functools
import hashlib
import threading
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
    atan2: Callable[[Expr, Expr], Expr]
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

    def piecewise_cubic(
        self, x: Expr, breaks: np.ndarray, coeffs: np.ndarray, derivatives: bool = False
    ) -> Any:
        """Evaluate a piecewise cubic elementwise: on [breaks[j], breaks[j+1]),
        ``sum_k coeffs[k, j] (x - breaks[j])**(3-k)`` (scipy PPoly layout). Outside, the end pieces
        extend; callers clamp ``x`` to the breakpoints and add their own extension. With
        ``derivatives``, the tuple (value, first, second derivative) from the same lookup.

        Cost O(log knots) per entry and derivative in every backend: a binary search for the
        segment, then one cubic (JAX: ``searchsorted``; CasADi: a call to one
        :func:`_casadi_segment` function per law, not inlined, so the generated C holds each
        table once, and the cubic in the caller's graph, so its exact first and second
        derivatives, by automatic differentiation or as returned here, cost no further
        lookups)."""
        if self.name == "jax":
            from forcedist._jax import jnp

            idx = jnp.clip(
                jnp.searchsorted(jnp.asarray(breaks), x, side="right") - 1, 0, len(breaks) - 2
            )
            parts = _cubic(jnp.asarray(coeffs)[:, idx], x - jnp.asarray(breaks)[idx], derivatives)
            return parts if derivatives else parts[0]
        fn = _casadi_segment(
            np.asarray(breaks, float).tobytes(), np.asarray(coeffs, float).tobytes()
        )
        xs = (
            [x]
            if isinstance(x, float | int) or x.numel() == 1
            else [x[i] for i in range(x.numel())]
        )
        out = []
        for xi in xs:
            seg = fn(xi)
            out.append(_cubic([seg[k] for k in range(4)], xi - seg[4], derivatives))
        parts = tuple(o[0] if len(out) == 1 else ca.vertcat(*o) for o in zip(*out, strict=True))
        return parts if derivatives else parts[0]


def _cubic(c: Any, d: Expr, derivatives: bool) -> tuple[Expr, ...]:
    """((c0 d + c1) d + c2) d + c3 and, with ``derivatives``, its first two derivatives in d."""
    value = ((c[0] * d + c[1]) * d + c[2]) * d + c[3]
    if not derivatives:
        return (value,)
    return value, (3.0 * c[0] * d + 2.0 * c[1]) * d + c[2], 6.0 * c[0] * d + 2.0 * c[1]


@functools.cache
def _casadi_segment(breaks_bytes: bytes, coeffs_bytes: bytes) -> ca.Function:
    """The segment lookup of :meth:`Ops.piecewise_cubic` as a CasADi function that SX graphs call
    rather than inline: x -> [the four coefficients of x's segment, its left break, x]. The
    segment j comes from ``low`` (a binary search; at a knot the piece to its right, as scipy's
    PPoly; always in [0, knots - 2], also outside the breaks and for NaN) and the five values by
    one index into the table, stored segment by segment: piecewise constant, so their
    derivatives are structurally zero and the cubic, evaluated in the caller's graph, is
    differentiated exactly there (the trailing x keeps the function's Jacobian structurally
    non-empty: CasADi 3.8 returns NaN forward sensitivities for a call whose Jacobian is empty)."""
    breaks = np.frombuffer(breaks_bytes)
    coeffs = np.frombuffer(coeffs_bytes).reshape(4, len(breaks) - 1)
    x = ca.MX.sym("x")
    # j: the last i <= segments - 1 with breaks[i] <= x, else 0 (also for NaN), by a fixed
    # sequence of comparisons (no data-dependent branch) on the breaks padded with NaN (never
    # <= x) to a power of two
    segments = len(breaks) - 1
    depth = max(1, int(np.ceil(np.log2(segments))))
    padded = np.concatenate([breaks[:-1], np.full(2**depth - segments, np.nan)])
    grid = ca.MX(ca.DM(padded))
    j = 2 ** (depth - 1) * (float(padded[2 ** (depth - 1)]) <= x)
    for step in (2**k for k in reversed(range(depth - 1))):
        j = j + step * (grid[j + step] <= x)
    table = ca.MX(ca.DM(np.vstack([coeffs, breaks[:-1]]).T.ravel()))  # 5 j .. 5 j + 4
    base = 5 * j
    out = ca.vertcat(*[table[base + k] for k in range(5)], x)
    name = "segment_" + hashlib.sha256(breaks_bytes + coeffs_bytes).hexdigest()[:12]
    return ca.Function(name, [x], [out], ["x"], ["segment"], {"never_inline": True})


def _ca_stack(xs: Sequence[Expr]) -> Expr:
    return ca.vertcat(*xs)


CASADI = Ops(
    name="casadi",
    sqrt=ca.sqrt,
    exp=ca.exp,
    log=ca.log,
    sin=ca.sin,
    cos=ca.cos,
    atan2=ca.atan2,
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


class Evaluator:
    """``fn`` evaluated on NumPy values through CasADi's function buffers (``Function.buffer``):
    the arguments copied into dense arrays allocated once per thread, the outputs returned as
    copies (a float for a 1 x 1 output, a 1-D array for a column, else a 2-D array; a tuple
    when ``fn`` has several). The same arithmetic as ``fn(*args)`` (CasADi's virtual
    machine), without its DM conversions: 0.1 us of call overhead instead of 35 us, which
    is most of a Python solve when a driver calls its step functions per iteration."""

    def __init__(self, fn: ca.Function) -> None:
        for i in range(fn.n_in()):
            if not fn.sparsity_in(i).is_dense():
                raise ValueError(f"{fn.name()}: input {fn.name_in(i)} is not dense")
        self.fn = fn
        #: per output: (its shape, the column-major positions of its nonzeros or None if dense)
        self._layout = [
            (sp.shape, None if sp.is_dense() else np.array(sp.find(), dtype=np.intp))
            for sp in (fn.sparsity_out(i) for i in range(fn.n_out()))
        ]
        self._local = threading.local()

    def __getstate__(self) -> dict[str, Any]:
        return {"fn": self.fn}  # the buffers are rebuilt where it is unpickled

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state["fn"])

    def _buffers(self) -> tuple[Any, list[np.ndarray], list[np.ndarray]]:
        local = self._local
        if not hasattr(local, "trigger"):
            fn = self.fn
            buf, local.trigger = fn.buffer()
            local.args = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
            local.res = [np.zeros(fn.nnz_out(i)) for i in range(fn.n_out())]
            # CasADi's stub lists a size argument that its binding takes from the buffer itself
            bind: Any = buf
            for i, a in enumerate(local.args):
                bind.set_arg(i, a.data)
            for i, r in enumerate(local.res):
                bind.set_res(i, r.data)
            local.buf = buf  # kept alive: the trigger evaluates into it
        return local.trigger, local.args, local.res

    def __call__(self, *args: Any) -> Any:
        trigger, ins, res = self._buffers()
        for slot, value in zip(ins, args, strict=True):
            slot[:] = np.ravel(value, order="F")
        trigger()
        out = []
        for r, ((rows, cols), nz) in zip(res, self._layout, strict=True):
            if nz is None:
                dense = r.copy()
            else:
                dense = np.zeros(rows * cols)
                dense[nz] = r
            if rows * cols == 1:
                out.append(float(dense[0]))
            else:
                out.append(dense if cols == 1 else dense.reshape((rows, cols), order="F"))
        return out[0] if len(out) == 1 else tuple(out)


def __getattr__(name: str) -> Any:
    """``JAX``, the JAX backend, built (and JAX imported) on first access (see
    :mod:`forcedist._jax`)."""
    if name == "JAX":
        from forcedist import _jax

        return _jax.JAX
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "CASADI",
    "Evaluator",
    "Expr",
    "Ops",
]
