"""Compiling a generated package, caching it, and calling it in-process through ctypes.

Both files, the driver and the CasADi-generated one, are compiled with ``cc -std=c99 -O2 -Wall
-Wextra -Werror -pedantic`` (:data:`forcedist.codegen.firmware.STRICT_CFLAGS`). Packages are
cached under ``$FORCEDIST_CACHE`` (default ``~/.cache/forcedist``) in
``c/<model>-<solver>-<hash>``, the hash of the generated sources, so a changed model, option or
solver yields a new package and an unchanged one is compiled once.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from forcedist.codegen.firmware import STRICT_CFLAGS
from forcedist.codegen.package import Package, package_files, write
from forcedist.errors import UsageError
from forcedist.exported import build_export
from forcedist.model import HandModel


def compiler() -> str:
    """``$CC`` or ``cc``, or a :class:`UsageError` saying how to get one."""
    cc = os.environ.get("CC", "cc")
    if shutil.which(cc) is None:
        raise UsageError(f"no C compiler {cc!r} found: install gcc (or clang) or set CC")
    return cc


def cache_root() -> Path:
    return Path(os.environ.get("FORCEDIST_CACHE", Path.home() / ".cache" / "forcedist")) / "c"


def compile_library(pkg: Package) -> Path:
    """Compile the package into ``lib<prefix>.so`` with the strict flags; a compiler message
    is a :class:`UsageError` carrying its output."""
    cc, d, p = compiler(), pkg.directory, pkg.prefix
    steps = [
        [cc, *STRICT_CFLAGS, "-fPIC", "-c", f"{p}_casadi.c", "-o", f"{p}_casadi.pic.o"],
        [cc, *STRICT_CFLAGS, "-fPIC", "-c", f"{p}.c", "-o", f"{p}.pic.o"],
        [cc, "-shared", f"{p}.pic.o", f"{p}_casadi.pic.o", "-lm", "-o", f"lib{p}.so"],
    ]
    for cmd in steps:
        run = subprocess.run(cmd, cwd=d, capture_output=True, text=True)
        if run.returncode != 0:
            raise UsageError(f"compiling {d} failed: {' '.join(cmd)}\n{run.stderr.strip()}")
    return d / f"lib{p}.so"


def compiled_package(
    model: HandModel, key: str, fopts: Any, options: Any, prefix: str = "fd"
) -> Package:
    """The generated and compiled package of export ``key`` for ``model`` with these option
    dataclasses, from the cache when its sources are unchanged."""
    fns = build_export(model, key, fopts, options, prefix)
    root = cache_root()
    root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix="gen-", dir=root))
    try:
        write(fns, key, tmp, prefix, model.name)
        digest = hashlib.sha256()
        for name in package_files(prefix):
            digest.update(name.encode() + b"\0" + (tmp / name).read_bytes())
        final = root / f"{_slug(model.name)}-{key}-{digest.hexdigest()[:16]}"
        if not (final / f"lib{prefix}.so").is_file():
            compile_library(Package(tmp, prefix, model, key, fns))
            if final.exists():
                shutil.rmtree(final)
            tmp.rename(final)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
    return Package(final, prefix, model, key, fns)


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)


_DOUBLE_P = ctypes.POINTER(ctypes.c_double)
_INT_P = ctypes.POINTER(ctypes.c_int)


class _Info(ctypes.Structure):
    _fields_ = (
        ("status", ctypes.c_int),
        ("iterations", ctypes.c_int),
        ("used_fallback", ctypes.c_int),
    )


def _ptr(a: np.ndarray) -> Any:
    return a.ctypes.data_as(_DOUBLE_P)


class CompiledLibrary:
    """A compiled package loaded in-process. :meth:`solve` calls ``<prefix>_solve_ws``;
    :meth:`solve_batch` calls ``<prefix>_solve_batch`` on ``threads`` slices at once (ctypes
    releases the GIL during a call; each thread has its own workspace)."""

    def __init__(self, pkg: Package) -> None:
        self.package, self.model = pkg, pkg.model
        self.lib = ctypes.CDLL(str(pkg.directory / f"lib{pkg.prefix}.so"))
        p = pkg.prefix
        self._solve = getattr(self.lib, f"{p}_solve_ws")
        self._solve.restype = ctypes.c_int
        self._solve.argtypes = [*([_DOUBLE_P] * 5), ctypes.POINTER(_Info), ctypes.c_void_p]
        self._batch = getattr(self.lib, f"{p}_solve_batch")
        self._batch.restype = ctypes.c_int
        self._batch.argtypes = [ctypes.c_int, *([_DOUBLE_P] * 4), _INT_P, _INT_P, ctypes.c_void_p]
        size = getattr(self.lib, f"{p}_workspace_size")
        size.restype = ctypes.c_ulong
        self._ws_size = int(size())
        self._ws = ctypes.create_string_buffer(self._ws_size)

    def solve(
        self, tau: np.ndarray, K_des: np.ndarray, q: np.ndarray, f_prev: np.ndarray | None
    ) -> tuple[np.ndarray, int, int, bool]:
        """(forces, status code, iterations, used_fallback) of one call."""
        m = self.model.m
        tau = np.ascontiguousarray(tau, float)
        K = np.ascontiguousarray(np.asarray(K_des, float).T)  # column-major
        q = np.ascontiguousarray(q, float)
        f = np.empty(m)
        info = _Info()
        prev = None if f_prev is None else np.ascontiguousarray(f_prev, float)
        code = self._solve(
            _ptr(tau),
            _ptr(K),
            _ptr(q),
            None if prev is None else _ptr(prev),
            _ptr(f),
            ctypes.byref(info),
            self._ws,
        )
        return f, int(code), info.iterations, bool(info.used_fallback)

    def solve_batch(
        self, tau: np.ndarray, K_des: np.ndarray, q: np.ndarray, threads: int = 2
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Cold solves of B requests (tau, q: B x n, K_des: B x n x n): (F, codes, iterations)."""
        B, m = len(tau), self.model.m
        tau = np.ascontiguousarray(tau, float)
        K = np.ascontiguousarray(np.transpose(np.asarray(K_des, float), (0, 2, 1)))
        q = np.ascontiguousarray(q, float)
        F, codes, its = np.empty((B, m)), np.empty(B, np.intc), np.empty(B, np.intc)
        bounds = np.linspace(0, B, max(1, min(threads, B)) + 1).astype(int)

        def part(lo: int, hi: int) -> None:
            ws = ctypes.create_string_buffer(self._ws_size)
            self._batch(
                hi - lo,
                _ptr(tau[lo:hi]),
                _ptr(K[lo:hi]),
                _ptr(q[lo:hi]),
                _ptr(F[lo:hi]),
                codes[lo:hi].ctypes.data_as(_INT_P),
                its[lo:hi].ctypes.data_as(_INT_P),
                ws,
            )

        with ThreadPoolExecutor(len(bounds) - 1) as pool:
            list(pool.map(part, bounds[:-1], bounds[1:]))
        return F, codes.astype(int), its.astype(int)
