"""JAX in float64 without changing the importer's global JAX configuration.

forcedist never flips ``jax_enable_x64`` globally; every JAX entry point of the package runs
inside :func:`float64` (a decorator over ``jax.enable_x64(True)``), so arrays it builds and jitted
functions it traces are double precision while the user's own JAX code keeps its settings.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import ParamSpec, TypeVar

import jax
import jax.numpy as jnp

__all__ = ["float64", "jax", "jnp"]

_P = ParamSpec("_P")
_R = TypeVar("_R")


def float64(fn: Callable[_P, _R]) -> Callable[_P, _R]:
    """Run ``fn`` with JAX in double precision (see the module docstring)."""

    @functools.wraps(fn)
    def wrapper(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        with jax.enable_x64(True):
            return fn(*args, **kwargs)

    return wrapper
