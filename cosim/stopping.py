"""How cosim stops: signals, the hold on a stop, and child processes that end with cosim.

The idea: a stop signal (SIGINT, SIGTERM, SIGHUP) becomes one exception in the main thread,
[`Stopped`][cosim.errors.Stopped] (a ``KeyboardInterrupt``), so whatever cleans up on Ctrl-C
cleans up on every stop, and the command's boundary ends with one line and 128 + n. This is
the one module that handles signals; as Dask keeps a child's lifetime in
``distributed/process.py`` and pytest-timeout its timer in one module, callers here only say
where a stop may not land:

- [`held`][cosim.stopping.held]: a stop that comes inside the block is kept and raised when the
  outermost held block ends (spawning a child, renaming a set of files, the tuning's storage work, a
  Dask cluster's start and close); [`allowed`][cosim.stopping.allowed] opens a window inside one (a
  trial's simulation), and [`checkpoint`][cosim.stopping.checkpoint] raises a kept stop at a safe
  point of a held loop;
- retry: Python drops an exception raised in a finalizer ("Exception ignored"), so a stop that
  lands in one is raised again [`RETRY_S`][cosim.stopping.RETRY_S] later from a timer (SIGALRM),
  until it reaches the top ([`delivered`][cosim.stopping.delivered]);
- children: a spawned child calls [`bind_child`][cosim.stopping.bind_child] in its own entry
  function (nothing is bound at import). It leaves SIGINT to the parent (a Ctrl-C reaches the whole
  process group) and a thread waits on the pipe that multiprocessing keeps open to the parent (the
  ``parent_process()`` sentinel, as Dask's AsyncProcess waits on its own pipe): once the
  parent is gone, even by ``kill -9``, the child gets SIGTERM and, after
  [`EXIT_GRACE_S`][cosim.stopping.EXIT_GRACE_S], exits. A program that is not Python (the viewer,
  bench's probe) gets SIGTERM from Linux instead ([`bound_preexec`][cosim.stopping.bound_preexec]).
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from cosim.errors import Stopped

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
RETRY_S = 0.05
"""How soon a stop dropped in a finalizer is raised again."""

EXIT_GRACE_S = 2.0
"""How long a child whose parent is gone may take to stop cleanly before it exits."""

QUIET_ON_STOP = ("optuna", "distributed", "tornado", "asyncio")
"""Loggers silenced once a stop is raised (their reports of it are the stop working)."""

_signum: int | None = None  # the stop on its way, until delivered()
_raised = False  # whether it has been raised (else it is kept, or was dropped)
_holds = 0


def install(signals: tuple[int, ...] = STOP_SIGNALS) -> None:
    """Make ``signals`` stop this (main) process; SIGINT only if it is not ignored."""
    for sig in signals:
        if sig != signal.SIGINT or signal.getsignal(sig) is signal.default_int_handler:
            signal.signal(sig, _on_signal)
    signal.signal(signal.SIGALRM, _on_signal)  # the retry timer
    sys.unraisablehook = _on_unraisable


def _on_signal(signum: int, frame: object) -> None:
    global _signum, _raised
    if signum != signal.SIGALRM:
        _signum, _raised = signum, False
    if not _holds:
        checkpoint()


def checkpoint() -> None:
    """Raise the stop that is kept (if any) here, in cosim's own code."""
    global _raised
    if _signum is not None and not _raised:
        _raised = True
        for name in QUIET_ON_STOP:
            logging.getLogger(name).setLevel(logging.CRITICAL)
        raise Stopped(_signum)


def _on_unraisable(unraisable: Any) -> None:
    """``sys.unraisablehook``: a stop dropped in a finalizer is raised again from the timer."""
    global _raised
    if isinstance(unraisable.exc_value, Stopped) and _signum is not None:
        _raised = False
        signal.setitimer(signal.ITIMER_REAL, RETRY_S)
        return
    sys.__unraisablehook__(unraisable)


def delivered() -> None:
    """The stop reached the top (the command's boundary, a child's entry): nothing to retry."""
    global _signum, _raised
    _signum, _raised = None, False
    signal.setitimer(signal.ITIMER_REAL, 0)


@contextlib.contextmanager
def held() -> Iterator[None]:
    """Keep a stop that comes inside the block; raise it when the outermost one ends."""
    global _holds
    _holds += 1
    try:
        yield
    finally:
        _holds -= 1
        if not _holds:
            checkpoint()


@contextlib.contextmanager
def allowed() -> Iterator[None]:
    """Inside a held block, a window where a stop lands at once (a kept one on entry)."""
    global _holds
    holds, _holds = _holds, 0
    try:
        checkpoint()
        yield
    finally:
        _holds = holds


def bind_child() -> None:
    """In a spawned child's entry function: leave SIGINT to the parent, end with it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=_end_with, args=(parent,), name="cosim-parent-watch",
                         daemon=True).start()


def _end_with(parent: Any) -> None:
    parent.join()  # returns when the parent's end of the pipe closes: the parent is gone
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(EXIT_GRACE_S)
    os._exit(1)


def bound_preexec() -> Callable[[], None]:
    """A ``preexec_fn`` for ``subprocess.Popen``: SIGTERM to the child when this process
    dies (Linux's ``PR_SET_PDEATHSIG``); exit 143 if it died already, during the fork."""
    parent, prctl = os.getpid(), getattr(ctypes.CDLL(None), "prctl", None)

    def preexec() -> None:
        if prctl is not None:
            prctl(1, signal.SIGTERM, 0, 0, 0)  # 1: PR_SET_PDEATHSIG
        if os.getppid() != parent:
            os._exit(128 + signal.SIGTERM)

    return preexec


def end_processes(procs: Sequence[Any], grace_s: float = 3.0) -> None:
    """SIGTERM ``procs``, wait up to ``grace_s`` in all, SIGKILL the rest (no grace: at once)."""
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate() if grace_s else p.kill()
    deadline = time.monotonic() + grace_s
    for p in procs:
        p.join(timeout=max(0.0, deadline - time.monotonic()))
        if p.is_alive():
            with contextlib.suppress(Exception):
                p.kill()
        p.join(timeout=2)
