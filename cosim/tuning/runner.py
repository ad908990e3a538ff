"""Running a study: worker processes, progress and stopping without losing a trial.

[`optimise`][cosim.tuning.runner.optimise] runs ``jobs`` workers
([`cosim.tuning.study.run_worker`][cosim.tuning.study.run_worker]) on one study until it holds the
requested number of complete trials: in this process when ``jobs`` is 1, else in worker processes
bound to this one ([`cosim.workers.start_process`][cosim.workers.start_process]: they die with it),
with a progress display ([`cosim.progress`][cosim.progress]); or, given a Dask client, with the
trials' simulations on its cluster ([`cosim.tuning.cluster`][cosim.tuning.cluster]).

Stopping. A stop signal (Ctrl-C, SIGTERM, SIGHUP) must not leave a trial RUNNING in the
storage (a resumed study would wait for it until its heartbeat goes stale). Optuna marks a
trial FAIL when the stop is raised inside the objective; the unsafe places are the storage
reads and writes of the worker loop (Optuna's asking for a trial and telling its result, the
loop's reads between trials), where a stop raised inside SQLAlchemy cuts a query short. So
[`run_worker`][cosim.tuning.study.run_worker] holds a stop
([`cosim.stopping.held`][cosim.stopping.held]) except inside a trial's simulation
([`cosim.stopping.allowed`][cosim.stopping.allowed]), and raises a kept one at the loop's
checkpoints and at the objective's start.
"""

from __future__ import annotations

import signal
import sys
import time
from typing import TYPE_CHECKING, Any

from cosim import stopping
from cosim.progress import progress
from cosim.workers import start_process

if TYPE_CHECKING:  # optuna loads only when a study runs
    import optuna

    from cosim.tuning.study import TuneSetup

POLL_S = 0.5
"""How often the parent of worker processes refreshes the progress."""

STOP_GRACE_S = 10.0
"""How long stopped workers may take to mark their trials FAIL (a storage write that may wait
for another worker's) before they are killed; a killed worker's trial stays RUNNING until its
heartbeat goes stale."""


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


def optimise(setup: TuneSetup, study: optuna.Study, jobs: int, show: bool,
             client: Any = None) -> int:
    """Run ``jobs`` workers until the study holds ``setup.trials`` complete trials; 0, or 1
    if a worker process failed (said in one line on stderr). With a Dask ``client``, the
    trials run on its cluster instead, ``jobs`` at once
    ([`cosim.tuning.cluster`][cosim.tuning.cluster])."""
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
        if client is not None:  # this process keeps the study; trials on the cluster
            from cosim.tuning.cluster import optimise_on_cluster

            optimise_on_cluster(setup, client, jobs, on_trial=refresh)
            return 0
        if jobs == 1:  # in this process: a stop ends the running trial as FAIL
            run_worker(setup, 0, on_trial=refresh)
            return 0
        procs = [start_process(run_worker, (setup, i), name=f"tune-worker-{i}")
                 for i in range(jobs)]
        try:
            while any(pr.is_alive() for pr in procs):
                time.sleep(POLL_S)
                with stopping.held():  # a stop is raised after the read, not inside it
                    refresh(study)
        finally:  # normally all have ended; on Ctrl-C / SIGTERM / an error: stop them now
            stopping.end_processes(procs, grace_s=STOP_GRACE_S)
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
