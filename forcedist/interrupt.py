"""Ctrl-C that stops forcedist whatever the solver is doing.

Native solvers do not let a ``KeyboardInterrupt`` through: CasADi checks for signals inside
its calls and turns the interrupt into its own ``RuntimeError`` (so an interrupted IPOPT solve
looked like a numerical failure, and a loop of CasADi calls ran on), and a long native call
does not return to Python at all. So, while :func:`handling` is active, SIGINT

1. records the request (:func:`requested`), so that code catching solver errors can tell an
   interruption from a failure and re-raise it (:func:`check`), never recording a result;
2. raises ``KeyboardInterrupt`` in the main thread, as Python does;
3. starts a watchdog: if the main thread has not left :func:`handling` ``grace`` seconds
   later (a native call that does not return), it writes one line to stderr and ends the
   process with exit status 130 at once (``os._exit``: buffered, unwritten output is
   dropped, so output files keep only complete lines; they are written a line per system
   call).
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Iterator
from typing import Any

_requested = threading.Event()
#: seconds between the interrupt and the watchdog's exit
GRACE_S = 0.8


def exit_at_once(message: str = "forcedist: interrupted") -> Any:
    """Until :func:`handling` replaces it: SIGINT writes ``message`` and ends the process with
    exit status 130 at once. For start-up (importing the solver libraries takes seconds, with
    nothing written yet), where an exception raised inside a library's import is swallowed by
    some and crashes others. Returns the previous handler."""

    def handler(signum: int, frame: object) -> None:
        os.write(2, (message + "\n").encode())
        os._exit(130)

    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGINT, handler)


def requested() -> bool:
    """Whether an interrupt arrived while :func:`handling` was active."""
    return _requested.is_set()


def check() -> None:
    """Raise ``KeyboardInterrupt`` when an interrupt was requested (and swallowed below)."""
    if _requested.is_set():
        raise KeyboardInterrupt


@contextlib.contextmanager
def handling(message: str, grace: float = GRACE_S) -> Iterator[None]:
    """Install the SIGINT handler described in the module docstring (main thread only;
    elsewhere a no-op). ``message`` is the watchdog's line on stderr."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def watchdog() -> None:
        os.write(2, (message.rstrip("\n") + "\n").encode())
        os._exit(130)

    timers: list[threading.Timer] = []

    def handler(signum: int, frame: object) -> None:
        if not _requested.is_set():
            _requested.set()
            timer = threading.Timer(grace, watchdog)
            timer.daemon = True
            timer.start()
            timers.append(timer)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        # back in Python with the interrupt handled: no watchdog during the normal exit
        # (a daemon thread waking during interpreter shutdown aborts it)
        for timer in timers:
            timer.cancel()
        signal.signal(signal.SIGINT, previous)


__all__ = ["GRACE_S", "check", "exit_at_once", "handling", "requested"]
