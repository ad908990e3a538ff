"""The tuning's stop guard (cosim/tuning/runner.py): where a stop signal may end a trial, and
that a stop dropped by a finalizer is raised again; the same for every command's handlers
(cosim/workers.py, ``install_stop_handlers``)."""

import gc
import os
import signal
import subprocess
import sys

import pytest

from cosim.tuning.runner import StopGuard
from cosim.workers import Terminated
from tests.conftest import ROOT


def test_a_stop_in_optunas_bookkeeping_is_held_until_the_objective_starts():
    g = StopGuard()
    with g.installed((signal.SIGTERM,)):
        g.working = True  # in the worker loop, outside the simulation: unsafe
        os.kill(os.getpid(), signal.SIGTERM)
        assert g.pending == signal.SIGTERM  # held, nothing raised
        g.running = True  # the simulation starts: its checkpoint raises it
        with pytest.raises(Terminated):
            g.checkpoint()
        assert g.pending is None


def test_a_stop_in_the_worker_loops_storage_reads_is_held_until_its_checkpoint(
        tmp_path, monkeypatch):
    """A stop that comes while the worker loop reads the storage between trials (here: its
    count of the trials) is held until the read is done and raised at the loop's checkpoint,
    not inside SQLAlchemy (where it cut a query short and SQLAlchemy logged a traceback: 1 in
    15 suite runs of cd0354b, test_signal_stops_a_jobs_2_tune_and_its_workers[SIGINT])."""
    from cosim.scenario import load_scenario
    from cosim.tuning import study as study_mod
    from tests.conftest import N30

    sc = load_scenario(N30, ["horizon_steps=20", "deployment.subnetworks=3"])
    setup = study_mod.TuneSetup(scenario=sc, scheme="cica", trials=2, episodes=1,
                                train_seed=7, startup_trials=2, ei_candidates=24,
                                storage_url=f"sqlite:///{tmp_path / 'study.db'}",
                                study_name="s", sampler_seed=1)
    real, reads = study_mod.count_trials, []

    def count(study):  # the stop arrives inside the loop's read, after the first trial
        out = real(study)
        if out[0] == 1:
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(1000):
                pass
            reads.append(out)  # reached: the read was not cut short
        return out

    monkeypatch.setattr(study_mod, "count_trials", count)
    g = StopGuard()
    with pytest.raises(Terminated), g.installed((signal.SIGTERM,)):
        study_mod.run_worker(setup, guard=g)
    assert reads == [(1, 0)]  # the read finished; the stop came at the next checkpoint
    storage = study_mod.open_storage(setup.storage_url, setup.heartbeat_s)
    assert real(study_mod.open_study(setup, storage, create=False)) == (1, 0)  # none RUNNING


def test_a_stop_outside_optimize_is_raised_at_once():
    g = StopGuard()
    with pytest.raises(KeyboardInterrupt), g.installed((signal.SIGINT,)):
        os.kill(os.getpid(), signal.SIGINT)
    assert signal.getsignal(signal.SIGINT) is not g.on_signal  # the old handler is back


@pytest.mark.filterwarnings("error::pytest.PytestUnraisableExceptionWarning")
def test_a_stop_swallowed_by_a_finalizer_is_raised_again():
    class Finalized:
        def __del__(self):  # the signal lands here: Python drops what this raises
            os.kill(os.getpid(), signal.SIGTERM)

    g = StopGuard()
    with pytest.raises(Terminated), g.installed((signal.SIGTERM,)):
        Finalized()
        gc.collect()
        assert g.pending == signal.SIGTERM  # dropped once, still pending
        for _ in range(10**9):  # the retry timer raises it again here, in our code (50 ms)
            pass
    assert g.pending is None  # and Python's "Exception ignored" report of it was not made


_DROPPED = r"""
import os, signal, sys, time
from cosim.workers import Terminated, install_stop_handlers, stop_reached
install_stop_handlers()

class Finalized:
    def __del__(self):  # the signal lands here: Python drops what this raises
        os.kill(os.getpid(), signal.%s)
        for _ in range(10**5):
            pass

try:
    Finalized()
    time.sleep(0.5)  # (a dropped stop is lost: the script goes on)
    for _ in range(10**9):  # the retry timer raises it again here (50 ms)
        pass
except KeyboardInterrupt as exc:
    stop_reached()
    print("stopped by", type(exc).__name__)
    sys.exit(3)
print("the stop was lost")
"""


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGINT"])
def test_a_commands_stop_dropped_by_a_finalizer_is_raised_again(sig):
    """A SIGTERM or Ctrl-C that lands in a finalizer (as one did in importlib's module-lock
    callback at a run's start-up) stops the command all the same, without Python's
    "Exception ignored" report."""
    r = subprocess.run([sys.executable, "-c", _DROPPED % sig], capture_output=True, text=True,
                       cwd=ROOT, timeout=120)
    kind = "Terminated" if sig == "SIGTERM" else "KeyboardInterrupt"
    assert (r.returncode, r.stdout.strip()) == (3, f"stopped by {kind}"), r.stdout + r.stderr
    assert "Exception ignored" not in r.stderr, r.stderr
