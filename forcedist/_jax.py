"""JAX in float64 without changing the importer's global JAX configuration, imported on first use.

forcedist never flips ``jax_enable_x64`` globally; every JAX entry point of the package runs
inside :func:`float64` (a decorator over ``jax.enable_x64(True)``), so arrays it builds and jitted
functions it traces are double precision while the user's own JAX code keeps its settings.

JAX itself is imported only when used: on the first access to ``_jax.jax``, ``_jax.jnp`` or
``_jax.JAX`` (the JAX backend of :mod:`forcedist.backend`), or the first call of a
:func:`float64` function. Importing JAX builds its backend (about a second), which the commands
and solvers that do not use JAX never pay.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, ParamSpec, TypeVar

from forcedist.backend import Ops

__all__ = ["float64"]  # and, on first access, jax, jnp and JAX

_P = ParamSpec("_P")
_R = TypeVar("_R")


def float64(fn: Callable[_P, _R]) -> Callable[_P, _R]:
    """Run ``fn`` with JAX in double precision (see the module docstring)."""

    @functools.wraps(fn)
    def wrapper(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        import jax

        with jax.enable_x64(True):
            return fn(*args, **kwargs)

    return wrapper


def __getattr__(name: str) -> Any:
    if name == "jax":
        import jax

        return jax
    if name == "jnp":
        import jax.numpy as jnp

        return jnp
    if name == "JAX":
        return _ops()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@functools.cache
def _ops() -> Ops:
    import jax
    import jax.numpy as jnp

    return Ops(
        name="jax",
        sqrt=jnp.sqrt,
        exp=jnp.exp,
        log=jnp.log,
        sin=jnp.sin,
        cos=jnp.cos,
        atan2=jnp.arctan2,
        abs=jnp.abs,
        maximum=jnp.maximum,
        minimum=jnp.minimum,
        where=jnp.where,
        sum=jnp.sum,
        max=jnp.max,
        diag=jnp.diag,
        stack=lambda xs: jnp.stack(list(xs)),
        const=lambda a: jnp.asarray(a, dtype=jnp.float64),
        jacobian=lambda fn, q: jax.jacfwd(fn)(q),
        hessian=lambda fn, q: jax.hessian(fn)(q),
    )
