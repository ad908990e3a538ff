"""Running a study: worker processes, progress and stopping without losing a trial.

[`optimise`][cosim.tuning.runner.optimise] runs ``jobs`` workers
([`cosim.tuning.study.run_worker`][cosim.tuning.study.run_worker]) on one study until it holds the
requested number of complete trials: in this process when ``jobs`` is 1, else in worker processes
bound to this one ([`cosim.workers.start_process`][cosim.workers.start_process]: they die with it),
with a progress display ([`cosim.progress`][cosim.progress]).

Stopping. A stop signal (Ctrl-C, SIGTERM, SIGHUP) must not leave a trial RUNNING in the
storage (a resumed study would wait for it until its heartbeat goes stale). Optuna marks a
trial FAIL when the stop is raised inside the objective; the unsafe places are the storage
reads and writes of the worker loop: Optuna's own bookkeeping inside ``Study.optimize``
(asking for a trial before the objective starts, telling its result after it returns) and
the loop's reads between trials (stale trials, counts), where a stop raised inside
SQLAlchemy cuts a query short (and SQLAlchemy logs a traceback of it).
[`StopGuard`][cosim.tuning.runner.StopGuard] knows where the worker is from two flags, set around
the worker loop by [`run_worker`][cosim.tuning.study.run_worker] and around the simulation by
[`Objective`][cosim.tuning.study.Objective]: a stop that arrives in storage work is held and
raised at the next safe point (the simulation's start, or a checkpoint of the loop).

A stop raised from a signal handler lands in whatever Python code runs at that instant; if
that is a finalizer (a ``__del__``, a weakref callback: numba's and llvmlite's caches have
them), Python prints "Exception ignored" and drops it. So until the stop has been seen to
propagate ([`StopGuard.delivered`][cosim.tuning.runner.StopGuard.delivered]), the guard raises it
again every [`RETRY_S`][cosim.workers.RETRY_S].
"""

from __future__ import annotations

import signal
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

from cosim.progress import progress
from cosim.workers import (
    RETRY_S,
    raise_interrupt,
    raise_terminated,
    signals_deferred,
    start_process,
    stop_processes,
)

if TYPE_CHECKING:  # optuna loads only when a study runs
    import optuna

    from cosim.tuning.study import TuneSetup

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
"""The signals that stop a tuning process (SIGINT: KeyboardInterrupt, else Terminated)."""

POLL_S = 0.5
"""How often the parent of worker processes refreshes the progress."""

STOP_GRACE_S = 10.0
"""How long stopped workers may take to mark their trials FAIL (a storage write that may wait
for another worker's) before they are killed; a killed worker's trial stays RUNNING until its
heartbeat goes stale."""



class StopGuard:
    """Where a stop signal may end this tuning process, from two flags: ``working``
    (inside the worker loop, its storage work included, set by
    [`run_worker`][cosim.tuning.study.run_worker]) and ``running`` (inside a trial's simulation, set
    by the objective). A stop is safe unless the process is working outside the simulation;
    an unsafe one is held in ``pending``
    and raised by [`checkpoint`][cosim.tuning.runner.StopGuard.checkpoint], which the worker loop
    and the objective call where it is safe. A stop raised from the handler is raised again every
    [`RETRY_S`][cosim.workers.RETRY_S] (a timer, SIGALRM) until
    [`delivered`][cosim.tuning.runner.StopGuard.delivered] says it propagated."""

    def __init__(self) -> None:
        self.working = False
        self.running = False
        self.pending: int | None = None
        self._unraisable = sys.unraisablehook

    @property
    def safe(self) -> bool:
        return self.running or not self.working

    def install(self, signals: tuple[int, ...] = STOP_SIGNALS) -> dict[int, Any]:
        """Handle ``signals`` in this process with ``on_signal`` (and SIGALRM, the retry
        timer, with [`on_retry`][cosim.tuning.runner.StopGuard.on_retry]); returns the handlers they
        had."""
        before: dict[int, Any] = {signal.SIGALRM: signal.signal(signal.SIGALRM, self.on_retry)}
        for sig in signals:
            before[sig] = signal.signal(sig, self.on_signal)
        self._unraisable = sys.unraisablehook
        sys.unraisablehook = self._on_unraisable
        return before

    def _on_unraisable(self, unraisable: Any) -> None:
        """A stop that a finalizer dropped is raised again
        ([`on_retry`][cosim.tuning.runner.StopGuard.on_retry]), so Python's "Exception ignored ...
        Traceback" about it is noise; anything else is printed."""
        if isinstance(unraisable.exc_value, KeyboardInterrupt) and self.pending is not None:
            return
        self._unraisable(unraisable)

    @contextmanager
    def installed(self, signals: tuple[int, ...] = STOP_SIGNALS) -> Iterator[StopGuard]:
        """The guard's handlers for the block; a stop that leaves it counts as delivered, and
        the previous handlers are back afterwards."""
        before = self.install(signals)
        try:
            yield self
        finally:  # done, or a stop (or an error) on its way out: no more retries
            self.delivered()
            for sig, handler in before.items():
                signal.signal(sig, handler)
            sys.unraisablehook = self._unraisable

    def on_signal(self, signum: int, frame: Any) -> None:
        if self.pending is None:
            self.pending = signum
        self.on_retry(signal.SIGALRM, frame)

    def on_retry(self, signum: int, frame: Any) -> None:
        """Raise the pending stop if it is safe now (and look again in
        [`RETRY_S`][cosim.workers.RETRY_S])."""
        if self.pending is None:
            return
        signal.setitimer(signal.ITIMER_REAL, RETRY_S)
        if self.safe:
            _raise(self.pending)

    def delivered(self) -> None:
        """The stop has propagated (it reached a handler of ours): stop raising it."""
        self.pending = None
        signal.setitimer(signal.ITIMER_REAL, 0)

    def checkpoint(self) -> None:
        """Raise a held stop (if any), from our own code (so it cannot be dropped)."""
        sig = self.pending
        if sig is not None:
            self.delivered()
            _raise(sig)


def _raise(sig: int) -> None:
    """KeyboardInterrupt for SIGINT, else [`Terminated`][cosim.workers.Terminated]."""
    if sig == signal.SIGINT:
        raise_interrupt(sig, None)
    raise_terminated(sig, None)


def _worker_entry(setup: TuneSetup, index: int) -> None:
    """Body of one ``--jobs`` worker process (started by
    [`cosim.workers.start_process`][cosim.workers.start_process]: it gets SIGTERM when the parent
    dies). SIGTERM stops it at the next safe point: Optuna marks its running trial FAIL (so no stale
    trial is left for a resumption to wait on) and it exits 143."""
    import optuna

    from cosim.tuning.study import run_worker

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    guard = StopGuard()
    guard.install((signal.SIGTERM,))
    try:
        run_worker(setup, index, guard=guard)
    except KeyboardInterrupt:
        guard.delivered()
        sys.exit(143)


def postfix(study: optuna.Study) -> str:
    """The progress line's tail: the best f1 and f2 so far and the recent seconds per trial."""
    from optuna.trial import TrialState

    done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if not done:
        return ""
    f1 = min(t.values[0] for t in done)
    f2 = min(t.values[1] for t in done)
    recent = [t.user_attrs.get("seconds", 0.0) for t in done[-10:]]
    return f"best f1={f1:.4g} f2={f2:.4g}, {sum(recent) / len(recent):.1f} s/trial"


def optimise(setup: TuneSetup, study: optuna.Study, jobs: int, show: bool) -> int:
    """Run ``jobs`` workers until the study holds ``setup.trials`` complete trials; 0, or 1
    if a worker process failed (said in one line on stderr)."""
    from cosim.tuning.study import count_trials, fail_running_trials_of, run_worker, worker_name

    done0, _ = count_trials(study)
    with progress(setup.trials, f"tune {setup.study_name}", "trial", show=show,
                  initial=min(done0, setup.trials)) as bar:

        def refresh(s: optuna.Study) -> None:
            bar.n = min(count_trials(s)[0], setup.trials)
            bar.set_postfix_str(postfix(s), refresh=False)
            bar.refresh()

        refresh(study)
        jobs = min(jobs, max(1, setup.trials - done0))  # no idle worker racing for the last
        if jobs == 1:  # in this process: a stop ends the running trial as FAIL
            with StopGuard().installed() as guard:
                run_worker(setup, 0, on_trial=refresh, guard=guard)
            return 0
        procs = [start_process(_worker_entry, (setup, i), name=f"tune-worker-{i}")
                 for i in range(jobs)]
        try:
            while any(pr.is_alive() for pr in procs):
                time.sleep(POLL_S)
                with signals_deferred():  # a stop is raised after the read, not inside it
                    refresh(study)
        finally:  # normally all have ended; on Ctrl-C / SIGTERM / an error: stop them now
            stop_processes(procs, grace_s=STOP_GRACE_S)
            killed = {worker_name(pr.pid) for pr in procs
                      if pr.pid is not None and pr.exitcode == -signal.SIGKILL}
            if killed:  # too slow to end their trials (a loaded machine): end them here
                fail_running_trials_of(setup, killed)
        refresh(study)
    bad = [(pr.name, pr.exitcode) for pr in procs if pr.exitcode != 0]
    if bad:
        print(f"cosim: error: tuning worker {bad[0][0]} ended with exit code {bad[0][1]}; "
              "re-run the same command to resume", file=sys.stderr)
        return 1
    return 0


def note_running(setup: TuneSetup, study: optuna.Study) -> None:
    """Say why a resumed study may wait: trials RUNNING before we started belong to other
    workers or to a killed one (given up after three missed heartbeats)."""
    from cosim.tuning.study import count_trials

    _, running = count_trials(study)
    if running:
        print(f"cosim: note: study {setup.study_name!r} has {running} running trial(s) from "
              f"before; a trial of a stopped worker is marked failed and re-run once its "
              f"heartbeat is {3 * setup.heartbeat_s} s old", file=sys.stderr)
