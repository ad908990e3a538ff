"""Worker processes that die with their parent and stop promptly when cosim is cancelled.

Every process cosim starts for parallel work goes through this module:

- [`run_parallel`][cosim.workers.run_parallel] maps a picklable function over tasks in a pool of
  ``spawn``-ed worker processes (``cosim run --jobs``), reports results and fine-grained progress as
  they come, and on any exception in the parent (Ctrl-C, SIGTERM, an error) cancels the queued tasks
  and kills the workers before re-raising: nothing keeps computing after cosim has given up.
- [`start_process`][cosim.workers.start_process] starts one long-lived worker process (``cosim tune
  --jobs``) with the same lifetime guarantees; [`stop_processes`][cosim.workers.stop_processes] ends
  a group of them.
- [`effective_jobs`][cosim.workers.effective_jobs] caps a ``--jobs`` request at the CPUs this
  process may use.
- [`Terminated`][cosim.workers.Terminated] is what SIGTERM (and SIGHUP) raise in cosim (see
  [`cosim.cli`][cosim.cli]).

Lifetime: each worker asks the Linux kernel to send it SIGTERM when its parent dies
(``prctl(PR_SET_PDEATHSIG)``, via ctypes) and also runs a watch thread that notices a
changed parent pid (the fallback on other systems, or if the signal is ignored); so a
``kill -9`` of cosim leaves no worker behind. Workers ignore SIGINT: a Ctrl-C at a terminal
reaches the whole process group, and the parent alone decides how to stop them.

Progress: inside a [`run_parallel`][cosim.workers.run_parallel] task,
[`report_progress`][cosim.workers.report_progress] sends an amount to the parent's ``on_progress``
callback (it does nothing outside a worker), so a long task shows progress before it ends.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import multiprocessing
import os
import queue
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, TypeVar

T = TypeVar("T")
R = TypeVar("R")

PR_SET_PDEATHSIG = 1
WATCH_S = 0.5
"""How often a worker's watch thread checks that its parent is still alive."""

EXIT_GRACE_S = 2.0
"""After its parent died, how long a worker may take to stop cleanly before it exits hard."""

POLL_S = 0.1
"""How often the parent wakes to forward progress and notice signals."""

PARENT_ENV = "COSIM_WORKER_PARENT"
"""Environment variable naming the pid of the cosim process that starts workers."""

_progress_queue: Any = None  # set in pool workers by _init_pool_worker
_bound = False


class Terminated(KeyboardInterrupt):
    """Raised in the main thread by SIGTERM/SIGHUP; a KeyboardInterrupt, so everything that
    cleans up on Ctrl-C (temporary folders, Optuna marking a running trial FAIL) does so."""

    def __init__(self, signum: int) -> None:
        super().__init__(int(signum))  # args stay (signum,): SimPy re-creates exceptions
        self.signum = int(signum)

    def __str__(self) -> str:
        return signal.Signals(self.signum).name


QUIET_ON_STOP = {"optuna": "ERROR", "distributed": "CRITICAL", "tornado": "CRITICAL",
                 "asyncio": "CRITICAL"}
"""Loggers silenced (down to the level given) once cosim is being stopped: Optuna's 'Trial
failed' warnings about the trial being stopped, and Dask's tracebacks about a cluster torn
down while it starts (closed comms, heartbeats), are the stop working, not errors."""


def _quiet_optuna() -> None:
    """Once cosim is cancelled, silence the loggers of
    [`QUIET_ON_STOP`][cosim.workers.QUIET_ON_STOP]."""
    import logging

    for name, level in QUIET_ON_STOP.items():
        logging.getLogger(name).setLevel(getattr(logging, level))


_deferring = 0
_pending_stop: int | None = None

RETRY_S = 0.05
"""How soon a stop that has not propagated is raised again: one dropped in a finalizer
(``_on_unraisable``), or one the tuning's StopGuard holds."""

_in_flight: int | None = None
"""The signal of the stop cosim's handlers raised, until it reaches the top
([`stop_reached`][cosim.workers.stop_reached])."""


def _raise_stop(signum: int) -> None:
    global _in_flight
    _in_flight = int(signum)
    _quiet_optuna()
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise Terminated(signum)


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold a stop (SIGINT, SIGTERM, SIGHUP through cosim's handlers) until the block ends,
    then raise it. For starting a worker process: a stop raised while ``spawn`` writes the
    child's start-up data would cut it off, and the half-started child, not yet known to
    the pool, would print an ``EOFError`` traceback on its way out."""
    global _deferring, _pending_stop
    _deferring += 1
    try:
        yield
    finally:
        _deferring -= 1
        if _deferring == 0 and _pending_stop is not None:
            sig, _pending_stop = _pending_stop, None
            _raise_stop(sig)


def raise_terminated(signum: int, frame: object) -> None:
    """Signal handler: raise [`Terminated`][cosim.workers.Terminated] (install it for SIGTERM,
    SIGHUP); held until the end of a [`signals_deferred`][cosim.workers.signals_deferred] block."""
    global _pending_stop
    if _deferring:
        _pending_stop = int(signum)
        return
    _raise_stop(signum)


def raise_interrupt(signum: int, frame: object) -> None:
    """Signal handler for SIGINT: Python's KeyboardInterrupt, without Optuna's tracebacks;
    held until the end of a [`signals_deferred`][cosim.workers.signals_deferred] block."""
    global _pending_stop
    if _deferring:
        _pending_stop = int(signum)
        return
    _raise_stop(signal.SIGINT)


def _retry_stop(signum: int, frame: object) -> None:
    """SIGALRM handler: raise again the stop that a finalizer dropped."""
    global _pending_stop
    if _in_flight is None:
        return
    if _deferring:
        _pending_stop = _in_flight
        return
    _raise_stop(_in_flight)


def _on_unraisable(unraisable: Any) -> None:
    """``sys.unraisablehook``. A signal handler's exception is raised in whatever Python code
    runs when the signal arrives; if that is a finalizer or a weakref callback (importlib's
    module locks have one), Python prints "Exception ignored in ..." and drops it, and the
    stop is lost (seen in a loop of suite runs: a SIGTERM at start-up landed in importlib's
    callback and the run went on to its end). Such a stop is raised again from a timer in
    [`RETRY_S`][cosim.workers.RETRY_S], in ordinary code; any other unraisable exception is printed
    as Python would."""
    if isinstance(unraisable.exc_value, KeyboardInterrupt) and _in_flight is not None:
        signal.signal(signal.SIGALRM, _retry_stop)
        signal.setitimer(signal.ITIMER_REAL, RETRY_S)
        return
    sys.__unraisablehook__(unraisable)


def install_stop_handlers() -> None:
    """cosim's stops in this (main) process: SIGTERM and SIGHUP raise
    [`Terminated`][cosim.workers.Terminated], SIGINT a KeyboardInterrupt (unless SIGINT is ignored),
    and a stop dropped by a finalizer is raised again (``_on_unraisable``)."""
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, raise_terminated)
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, raise_interrupt)
    sys.unraisablehook = _on_unraisable


def stop_reached() -> None:
    """The stop reached cosim's top level: nothing to raise again."""
    global _in_flight
    if _in_flight is not None:
        _in_flight = None
        signal.setitimer(signal.ITIMER_REAL, 0)


def available_cpus() -> int:
    """CPUs this process may run on (its affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def effective_jobs(jobs: int | None, flag: str = "--jobs", warn: bool = True) -> int:
    """``jobs`` capped at [`available_cpus`][cosim.workers.available_cpus]; says so in one line on
    stderr if capped. ``None`` (the commands' default) is every available CPU."""
    cpus = available_cpus()
    if jobs is None:
        return cpus
    if jobs > cpus:
        if warn:
            print(f"cosim: note: {flag} {jobs} capped at {cpus}, the CPUs available here",
                  file=sys.stderr)
        return cpus
    return jobs


_libc: Any = None


def _load_libc() -> Any:
    """libc, loaded once (in the parent: ``find_library`` starts processes of its own, which
    must not happen between a fork and an exec)."""
    global _libc
    if _libc is None and sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            _libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    return _libc


def _set_pdeathsig(sig: int = signal.SIGTERM) -> None:
    """Ask Linux to send ``sig`` to this process when its parent dies (no-op elsewhere)."""
    libc = _load_libc()
    if libc is not None:
        with contextlib.suppress(Exception):
            libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0)


def _watch_parent(parent: int) -> None:
    """Thread body: once the parent is gone, SIGTERM this process, then exit hard."""
    while os.getppid() == parent:
        time.sleep(WATCH_S)
    with contextlib.suppress(Exception):
        os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(EXIT_GRACE_S)
    os._exit(1)


def bind_to_parent(parent: int) -> None:
    """In a freshly started child: die with ``parent`` (PDEATHSIG + watch thread), leave
    SIGINT to the parent. Once per process."""
    global _bound
    if _bound:
        return
    _bound = True
    _set_pdeathsig(signal.SIGTERM)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if os.getppid() != parent:  # the parent died before we got here
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), name="cosim-parent-watch",
                     daemon=True).start()


def bind_early() -> None:
    """Called when ``cosim`` is imported: in a worker that ``spawn`` is still starting
    (it re-imports the parent's main module, which can take seconds), bind to the parent at
    once, so a parent killed meanwhile does not leave the half-started worker behind."""
    parent = os.environ.get(PARENT_ENV, "")
    if parent.isdigit() and getattr(multiprocessing.current_process(), "_inheriting", False):
        pid = int(parent)
        if os.getppid() != pid and _alive(pid):
            return  # the mark of a cosim further up (inherited through a program it ran)
        bind_to_parent(pid)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _announce_parent() -> None:
    os.environ[PARENT_ENV] = str(os.getpid())


def pdeathsig_preexec() -> None:
    """``preexec_fn`` for ``subprocess.Popen``: the child gets SIGTERM when we die.
    Prefer [`bound_preexec`][cosim.workers.bound_preexec], which also covers a parent killed during
    the fork."""
    _set_pdeathsig(signal.SIGTERM)


def bound_preexec() -> Callable[[], None]:
    """A ``preexec_fn`` for ``subprocess.Popen`` binding the child to this process: it
    gets SIGTERM when this process dies (PR_SET_PDEATHSIG), and exits at once if this
    process died already between the fork and the ``prctl`` (the one gap PDEATHSIG has),
    with code 143 (128 + SIGTERM, as if the signal had come)."""
    parent = os.getpid()
    _load_libc()

    def preexec() -> None:
        _set_pdeathsig(signal.SIGTERM)
        if os.getppid() != parent:
            os._exit(128 + signal.SIGTERM)

    return preexec


def _init_pool_worker(parent: int, progress: Any) -> None:
    global _progress_queue
    bind_to_parent(parent)
    _progress_queue = progress


def report_progress(amount: float) -> None:
    """From inside a [`run_parallel`][cosim.workers.run_parallel] task: add ``amount`` to the
    parent's progress."""
    if _progress_queue is not None:
        with contextlib.suppress(Exception):
            _progress_queue.put_nowait(amount)


def _drain(q: Any, on_progress: Callable[[float], None] | None) -> None:
    while True:
        try:
            amount = q.get_nowait()
        except (queue.Empty, OSError, EOFError, ValueError):
            return
        if on_progress is not None:
            on_progress(amount)


_default_excepthook = threading.excepthook


def _quiet_pool_threads(args: Any) -> None:
    """threading.excepthook: the executor's manager thread may trip over the workers we have
    just killed (a traceback about a broken pool); that is the cancel working, not an error."""
    from concurrent.futures import process

    if isinstance(args.thread, getattr(process, "_ExecutorManagerThread", ())):
        return
    _default_excepthook(args)


def _kill_pool(pool: ProcessPoolExecutor, futures: Iterable[Future]) -> None:
    threading.excepthook = _quiet_pool_threads
    for f in futures:
        f.cancel()
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for p in procs:
        with contextlib.suppress(Exception):
            p.kill()
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(timeout=2)


def run_parallel(fn: Callable[[T], R], tasks: Sequence[T], jobs: int,
                 on_result: Callable[[int, R], None] | None = None,
                 on_progress: Callable[[float], None] | None = None) -> list[R]:
    """``[fn(t) for t in tasks]`` computed by up to ``jobs`` worker processes.

    ``fn`` and the tasks must be picklable (``fn`` a module-level function). ``on_result(i,
    result)`` is called in the parent as each task ``i`` finishes (in completion order);
    ``on_progress(amount)`` receives what tasks send with
    [`report_progress`][cosim.workers.report_progress]. The returned list is in task order. ``jobs``
    is capped (silently) at the number of tasks; cap it at the CPUs first with
    [`effective_jobs`][cosim.workers.effective_jobs]. If the parent is interrupted
    (KeyboardInterrupt, [`Terminated`][cosim.workers.Terminated]) or a task raises, queued tasks are
    cancelled and every worker is killed before the exception propagates, typically within a second.
    """
    if jobs < 1:
        raise ValueError("jobs must be >= 1")
    n = len(tasks)
    results: list[Any] = [None] * n
    if n == 0:
        return results
    _announce_parent()
    ctx = multiprocessing.get_context("spawn")
    progress = ctx.Queue() if on_progress is not None else None
    pool = ProcessPoolExecutor(max_workers=min(jobs, n), mp_context=ctx,
                               initializer=_init_pool_worker, initargs=(os.getpid(), progress))
    futures: dict[Future, int] = {}
    try:
        with signals_deferred():  # submit() spawns the workers
            futures = {pool.submit(fn, t): i for i, t in enumerate(tasks)}
        pending = set(futures)
        while pending:
            done, pending = wait(pending, timeout=POLL_S, return_when=FIRST_COMPLETED)
            if progress is not None:
                _drain(progress, on_progress)
            for f in sorted(done, key=futures.__getitem__):
                i = futures[f]
                results[i] = f.result()
                if on_result is not None:
                    on_result(i, results[i])
        pool.shutdown(wait=True)  # workers flush their progress messages as they exit
        if progress is not None:
            _drain(progress, on_progress)  # what arrived after the last result
    except BaseException:
        _kill_pool(pool, futures)
        raise
    finally:
        if progress is not None:
            progress.close()
            progress.cancel_join_thread()
    return results


def _process_main(parent: int, target: Callable[..., Any], args: tuple[Any, ...]) -> None:
    bind_to_parent(parent)
    target(*args)


def start_process(target: Callable[..., Any], args: tuple[Any, ...] = (),
                  name: str | None = None) -> multiprocessing.process.BaseProcess:
    """Start ``target(*args)`` in a new ``spawn``-ed process bound to this one (it gets
    SIGTERM when this process dies and ignores SIGINT); returns the started process."""
    _announce_parent()
    ctx = multiprocessing.get_context("spawn")
    proc = ctx.Process(target=_process_main, args=(os.getpid(), target, args), name=name)
    with signals_deferred():
        proc.start()
    return proc


def stop_processes(procs: Sequence[multiprocessing.process.BaseProcess],
                   grace_s: float = 3.0) -> None:
    """SIGTERM the processes still running, wait up to ``grace_s`` in all, then SIGKILL."""
    for p in procs:
        if p.is_alive():
            with contextlib.suppress(Exception):
                p.terminate()
    deadline = time.monotonic() + grace_s
    for p in procs:
        p.join(timeout=max(0.0, deadline - time.monotonic()))
    for p in procs:
        if p.is_alive():
            with contextlib.suppress(Exception):
                p.kill()
            p.join(timeout=2)
