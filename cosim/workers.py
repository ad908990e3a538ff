"""Worker processes for parallel work: a pool for ``cosim run --jobs``, processes for tune.

- [`run_parallel`][cosim.workers.run_parallel] maps a picklable function over tasks in a pool of
  ``spawn``-ed worker processes (``cosim run --jobs``), reports results and fine-grained progress as
  they come, and on any exception in the parent (a stop, an error) cancels the queued tasks and
  kills the workers before re-raising: nothing keeps computing after cosim has given up.
- [`start_process`][cosim.workers.start_process] starts one long-lived worker process (``cosim tune
  --jobs``), which SIGTERM stops (exit 143);
  [`cosim.stopping.end_processes`][cosim.stopping.end_processes] ends a group of them.
- [`effective_jobs`][cosim.workers.effective_jobs] caps a ``--jobs`` request at the CPUs this
  process may use.

Every worker binds itself to cosim in its entry function
([`cosim.stopping.bind_child`][cosim.stopping.bind_child]): it ends when cosim ends, even by ``kill
-9``, and leaves SIGINT to cosim. Inside a [`run_parallel`][cosim.workers.run_parallel] task,
[`report_progress`][cosim.workers.report_progress] sends an amount to the parent's ``on_progress``
callback (it does nothing outside a worker).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import queue
import signal
import sys
import threading
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, TypeVar

from cosim import stopping
from cosim.errors import Stopped

T = TypeVar("T")
R = TypeVar("R")

POLL_S = 0.1
"""How often the parent wakes to forward progress and notice signals."""

_progress_queue: Any = None  # set in pool workers by _start_pool_worker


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


def _start_pool_worker(progress: Any) -> None:
    global _progress_queue
    stopping.bind_child()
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
    stopping.end_processes(list((getattr(pool, "_processes", None) or {}).values()), 0)
    pool.shutdown(wait=False, cancel_futures=True)


def run_parallel(fn: Callable[[T], R], tasks: Sequence[T], jobs: int,
                 on_result: Callable[[int, R], None] | None = None,
                 on_progress: Callable[[float], None] | None = None) -> list[R]:
    """``[fn(t) for t in tasks]`` computed by up to ``jobs`` worker processes.

    ``fn`` and the tasks must be picklable (``fn`` a module-level function). ``on_result(i,
    result)`` is called in the parent as each task ``i`` finishes (in completion order);
    ``on_progress(amount)`` receives what tasks send with
    [`report_progress`][cosim.workers.report_progress]. The returned list is in task order. ``jobs``
    is capped (silently) at the number of tasks; cap it at the CPUs first with
    [`effective_jobs`][cosim.workers.effective_jobs]. If the parent is interrupted (a stop) or a
    task raises, queued tasks are cancelled and every worker is killed before the exception
    propagates, typically within a second.
    """
    if jobs < 1:
        raise ValueError("jobs must be >= 1")
    n = len(tasks)
    results: list[Any] = [None] * n
    if n == 0:
        return results
    ctx = multiprocessing.get_context("spawn")
    progress = ctx.Queue() if on_progress is not None else None
    pool = ProcessPoolExecutor(max_workers=min(jobs, n), mp_context=ctx,
                               initializer=_start_pool_worker, initargs=(progress,))
    futures: dict[Future, int] = {}
    try:
        with stopping.held():  # submit() spawns the workers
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


def _process_main(target: Callable[..., Any], args: tuple[Any, ...]) -> None:
    stopping.bind_child()
    stopping.install((signal.SIGTERM,))
    try:
        target(*args)
    except Stopped as exc:
        sys.exit(exc.exit_code)


def start_process(target: Callable[..., Any], args: tuple[Any, ...] = (),
                  name: str | None = None) -> multiprocessing.process.BaseProcess:
    """Start ``target(*args)`` in a new ``spawn``-ed process bound to this one, which SIGTERM
    stops with exit code 143; returns the started process."""
    ctx = multiprocessing.get_context("spawn")
    proc = ctx.Process(target=_process_main, args=(target, args), name=name)
    with stopping.held():
        proc.start()
    return proc
