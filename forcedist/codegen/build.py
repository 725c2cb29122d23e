"""Compiling a generated package, caching it, and calling it in-process through ctypes.

Both files, the driver and the CasADi-generated one, are compiled with ``cc -std=c99 -O2 -Wall
-Wextra -Werror -pedantic`` (:data:`forcedist.codegen.firmware.STRICT_CFLAGS`). Packages are
cached under ``$FORCEDIST_CACHE`` (default ``~/.cache/forcedist``) in
``c/<model>-<solver>-<hash>``, the hash of what the package's manifest records
(:func:`.manifest.describe`: the model's definition, the solver, every option, the prefix, the
versions of forcedist, its source and CasADi, the flags) and of the compiler (path and
``--version``), so a changed model, option, solver or compiler yields a new package and an
unchanged one is generated and compiled once: a cached package is reloaded without running
CasADi's code generation (see :func:`compiled_package` for publication, clean-up and the check
before loading). A package not used for :data:`UNUSED_S` (30 days) is removed when another is
built: each source change or upgrade keys new packages, and the old ones would pile up.

The SHA-256 recorded beside each library is a corruption check (a truncated or half-written
file is rebuilt), not a security boundary: whoever can write the cache folder can write a
library and its hash alike, and no place the user's own processes write is out of their reach.
The cache is trusted as the user's own files are (the created folder is private, mode 0700);
point ``$FORCEDIST_CACHE`` only at a folder no one else can write.
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import errno
import functools
import hashlib
import os
import shutil
import subprocess
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from forcedist.codegen import manifest
from forcedist.codegen.firmware import STRICT_CFLAGS
from forcedist.codegen.package import LIBRARY_HASH, Package, write
from forcedist.errors import UsageError
from forcedist.exported import build_export
from forcedist.model import HandModel
from forcedist.validate import slug


def compiler() -> str:
    """``$CC`` or ``cc``, or a :class:`UsageError` saying how to get one."""
    cc = os.environ.get("CC", "cc")
    if shutil.which(cc) is None:
        raise UsageError(f"no C compiler {cc!r} found: install gcc (or clang) or set CC")
    return cc


def make_command(*args: str) -> list[str]:
    """``make`` on the package's own ``Makefile``: never on a ``GNUmakefile`` or ``makefile``
    beside it, which a plain ``make`` would prefer."""
    return ["make", "-s", "-f", "Makefile", *args]


def cache_root() -> Path:
    return Path(os.environ.get("FORCEDIST_CACHE", Path.home() / ".cache" / "forcedist")) / "c"


def compile_library(pkg: Package) -> Path:
    """Compile the package into ``lib<prefix>.so`` with the strict flags and record its
    SHA-256 in :data:`~forcedist.codegen.package.LIBRARY_HASH`; a compiler message is a
    :class:`UsageError` carrying its output."""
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
    lib = d / f"lib{p}.so"
    (d / LIBRARY_HASH).write_text(_sha256(lib) + "\n")  # checked before every load
    return lib


#: a temporary build folder older than this (s) is a leftover of a killed process
STALE_S = 3600.0
#: a published package not used for this long (s; its folder's time, set at each use) is removed
UNUSED_S = 30 * 86400.0


@functools.cache
def compiler_identity(cc: str) -> str:
    """What the cache key records of the compiler: its resolved path and ``--version``."""
    path = shutil.which(cc) or cc
    try:
        version = subprocess.run(
            [path, "--version"], capture_output=True, text=True, timeout=30
        ).stdout
    except (OSError, subprocess.SubprocessError):
        version = ""
    return f"{os.path.realpath(path)}\n{version.strip()}"


def compiled_package(
    model: HandModel, key: str, fopts: Any, options: Any, prefix: str = "fd"
) -> Package:
    """The generated and compiled package of export ``key`` for ``model`` with these option
    dataclasses, from the cache when what its manifest records and the compiler are unchanged:
    then nothing is generated, and the Python side (:attr:`.Package.functions`) is built only
    when asked for.

    The cache is safe under concurrency and kills: a package is built in a temporary folder
    ``gen-<pid>-*`` and published by one ``rename`` (a process that loses the race uses the
    winner's package); temporary folders of dead processes, or older than :data:`STALE_S`, are
    removed; the library's SHA-256 is recorded next to it and checked before every load (a
    mismatch, e.g. a truncated file, is rebuilt)."""
    description = manifest.describe(model, key, fopts, options, prefix)
    digest = manifest.cache_key(description, compiler_identity(compiler()))
    root = cache_root()
    final = root / f"{slug(model.name)}-{key}-{digest[:16]}"
    build = functools.partial(build_export, model, key, fopts, options, prefix)
    if _verified(final, prefix):
        with contextlib.suppress(OSError):
            os.utime(final)  # used now: kept by the clean-up
        return Package(final, prefix, model, key, build)
    root.mkdir(mode=0o700, parents=True, exist_ok=True)
    _clean_stale(root)
    tmp = Path(tempfile.mkdtemp(prefix=f"gen-{os.getpid()}-", dir=root))
    try:
        pkg = write(build(), key, tmp, prefix, model.name)
        compile_library(pkg)
        _publish(tmp, final, prefix)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return dataclasses.replace(pkg, directory=final)


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _verified(folder: Path, prefix: str) -> bool:
    """Whether ``folder`` holds a library whose hash matches its manifest."""
    lib, manifest = folder / f"lib{prefix}.so", folder / LIBRARY_HASH
    try:
        return lib.is_file() and manifest.read_text().strip() == _sha256(lib)
    except OSError:
        return False


def _publish(tmp: Path, final: Path, prefix: str) -> None:
    """Rename the built folder into place. When another process published first, its package
    is used (if it verifies); a corrupted one is moved aside and replaced."""
    for _ in range(3):
        try:
            os.rename(tmp, final)
            return
        except OSError as e:
            if e.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                raise
        if _verified(final, prefix):
            return  # a racer won: use theirs
        aside = final.with_name(f"gen-{os.getpid()}-old-{final.name}")
        with contextlib.suppress(FileNotFoundError):
            os.rename(final, aside)
        shutil.rmtree(aside, ignore_errors=True)
    raise UsageError(f"cannot publish the compiled package {final}")


def _clean_stale(root: Path) -> None:
    """Remove ``gen-<pid>-*`` folders of processes that are gone, or too old, and packages not
    used for :data:`UNUSED_S`."""
    now = time.time()
    for path in root.iterdir():
        try:
            age = now - path.stat().st_mtime
        except OSError:
            continue
        if path.name.startswith("gen-"):
            pid = path.name.split("-")[1]
            stale = not (pid.isdigit() and _alive(int(pid)) and age < STALE_S)
        else:
            stale = path.is_dir() and age > UNUSED_S
        if stale:
            shutil.rmtree(path, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class _Info(ctypes.Structure):
    _fields_ = (
        ("status", ctypes.c_int),
        ("iterations", ctypes.c_int),
        ("used_fallback", ctypes.c_int),
        ("certified", ctypes.c_int),
        ("lower_bound", ctypes.c_double),
        ("gap", ctypes.c_double),
    )


def _address(a: np.ndarray) -> int:
    return a.ctypes.data


class CompiledLibrary:
    """A compiled package loaded in-process through ctypes.

    :meth:`solve` is the lean single call (issue 14): the argument types are bound once and the
    inputs are copied into buffers allocated once (tau, K_des column-major, q, f_prev), whose
    addresses, with those of the forces, info and workspace, are passed as prepared integers.
    Nothing else is converted per call: the C driver checks the values itself (NaN, Inf, beyond
    the input limit, an asymmetric K_des: status invalid input, safe forces).

    :meth:`solve_batch` runs ``<prefix>_solve_batch`` on chunks of the batch from a persistent
    pool of threads (ctypes releases the GIL during a call), each thread on a workspace of its
    own (``<prefix>_solve_ws`` is reentrant). One instance holds one set of buffers: call it
    from one thread at a time."""

    def __init__(self, pkg: Package) -> None:
        self.package, self.model = pkg, pkg.model
        if not _verified(pkg.directory, pkg.prefix):
            raise UsageError(
                f"the compiled library in {pkg.directory} does not match its recorded hash; "
                "remove that folder to rebuild it"
            )
        self.lib = ctypes.CDLL(str(pkg.directory / f"lib{pkg.prefix}.so"))
        p, n, m = pkg.prefix, pkg.model.n, pkg.model.m
        self._solve = getattr(self.lib, f"{p}_solve_ws")
        self._solve.restype = ctypes.c_int
        self._solve.argtypes = [ctypes.c_void_p] * 7
        self._batch = getattr(self.lib, f"{p}_solve_batch")
        self._batch.restype = ctypes.c_int
        self._batch.argtypes = [ctypes.c_int, *([ctypes.c_void_p] * 7)]
        size = getattr(self.lib, f"{p}_workspace_size")
        size.restype = ctypes.c_ulong
        self._ws_size = int(size())
        self._ws = ctypes.create_string_buffer(self._ws_size)
        self._info = _Info()
        self._tau, self._q, self._prev, self._f = np.empty(n), np.empty(n), np.empty(m), np.empty(m)
        self._K = np.empty((n, n), order="F")  # column-major, as the driver reads it
        inputs = (_address(self._tau), _address(self._K), _address(self._q))
        outputs = (_address(self._f), ctypes.addressof(self._info), ctypes.addressof(self._ws))
        self._cold = (*inputs, None, *outputs)
        self._warm = (*inputs, _address(self._prev), *outputs)
        self._pool: ThreadPoolExecutor | None = None
        self._workspaces: list[Any] = []

    def solve(
        self, tau: np.ndarray, K_des: np.ndarray, q: np.ndarray, f_prev: np.ndarray | None
    ) -> tuple[np.ndarray, int, int, bool]:
        """(forces, status code, iterations, used_fallback) of one call."""
        self._tau[:] = tau
        self._K[:] = K_des
        self._q[:] = q
        if f_prev is None:
            code = self._solve(*self._cold)
        else:
            self._prev[:] = f_prev
            code = self._solve(*self._warm)
        info = self._info
        return self._f.copy(), code, info.iterations, info.used_fallback != 0

    def certificate(self) -> tuple[bool, float, float]:
        """(certified, lower bound, gap) of the last :meth:`solve` (the C info's fields)."""
        info = self._info
        return info.certified != 0, info.lower_bound, info.gap

    def solve_batch(
        self, tau: np.ndarray, K_des: np.ndarray, q: np.ndarray, threads: int = 2, chunk: int = 64
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Cold solves of B requests (tau, q: B x n, K_des: B x n x n): (F, codes, iterations).
        ``threads`` workers take chunks of ``chunk`` requests in turn, so that the slow ones
        (the fallback) do not leave a core idle."""
        B, m = len(tau), self.model.m
        arrays = (
            np.ascontiguousarray(tau, float),
            np.ascontiguousarray(np.transpose(np.asarray(K_des, float), (0, 2, 1))),
            np.ascontiguousarray(q, float),
            np.empty((B, m)),
            np.empty(B, np.intc),
            np.empty(B, np.intc),
        )
        bases = [(_address(a), a.strides[0]) for a in arrays]
        starts, lock = iter(range(0, B, chunk)), threading.Lock()

        def work(ws: int) -> None:
            while True:
                with lock:
                    lo = next(starts, None)
                if lo is None:
                    return
                self._batch(min(chunk, B - lo), *(a + s * lo for a, s in bases), ws)

        workers = max(1, min(threads, -(-B // chunk)))
        if self._pool is None or len(self._workspaces) != workers:
            if self._pool is not None:
                self._pool.shutdown()
            self._pool = ThreadPoolExecutor(workers, thread_name_prefix="fd-batch")
            self._workspaces = [ctypes.create_string_buffer(self._ws_size) for _ in range(workers)]
        list(self._pool.map(work, [ctypes.addressof(ws) for ws in self._workspaces]))
        F, codes, its = arrays[3:]
        return F, codes.astype(int), its.astype(int)


__all__ = [
    "CompiledLibrary",
    "cache_root",
    "compile_library",
    "compiled_package",
    "compiler",
    "make_command",
]
