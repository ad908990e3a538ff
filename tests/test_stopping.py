"""cosim.stopping: where a stop signal may land (held, allowed, checkpoint), that a stop dropped
by a finalizer is raised again, and that a spawned child ends with its parent."""

import os
import signal
import subprocess
import sys

import pytest

from cosim import stopping
from cosim.errors import Stopped
from tests.conftest import ROOT


@pytest.fixture
def handlers():
    """cosim's handlers for SIGTERM in this test only (the process's own are restored)."""
    before = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGALRM)}
    hook = sys.unraisablehook
    stopping.install((signal.SIGTERM,))
    yield
    stopping.delivered()
    for s, h in before.items():
        signal.signal(s, h)
    sys.unraisablehook = hook


def _signal_self(sig=signal.SIGTERM):
    os.kill(os.getpid(), sig)
    for _ in range(1000):  # the handler has run by now (bytecode boundaries)
        pass


def test_a_stop_outside_a_hold_is_raised_at_once(handlers):
    with pytest.raises(Stopped) as caught:
        _signal_self()
    assert caught.value.signum == signal.SIGTERM and caught.value.exit_code == 143


def test_a_stop_in_a_held_block_is_raised_when_the_outermost_block_ends(handlers):
    reached = []
    with pytest.raises(Stopped):
        with stopping.held():
            with stopping.held():
                _signal_self()
                reached.append("inner end")
            reached.append("outer end")  # an inner block's end does not raise it
    assert reached == ["inner end", "outer end"]


def test_a_kept_stop_is_raised_at_a_checkpoint_or_where_it_is_allowed(handlers):
    with stopping.held():
        _signal_self()
        with pytest.raises(Stopped):
            stopping.checkpoint()  # a safe point of a held loop
        stopping.checkpoint()  # raised once: nothing left
    stopping.delivered()
    reached = []
    with stopping.held():
        _signal_self()
        reached.append("held")
        with pytest.raises(Stopped), stopping.allowed():  # a kept stop, on entry
            reached.append("allowed")
        with pytest.raises(Stopped), stopping.allowed():
            _signal_self()  # inside the window: at once
    assert reached == ["held"]


def test_a_stop_that_propagates_is_not_raised_again_when_a_hold_ends(handlers):
    """A stop already on its way (raised) is not raised a second time by a held block of the
    clean-up it passes through (which would replace it and lose what it says was kept)."""
    with pytest.raises(Stopped) as caught:
        try:
            _signal_self()
        except Stopped as exc:
            exc.kept = "the run"
            with stopping.held():  # the clean-up
                pass
            raise
    assert caught.value.kept == "the run"


def test_a_stop_in_the_worker_loops_storage_reads_is_held_until_its_checkpoint(
        tmp_path, monkeypatch, handlers):
    """A stop that comes while the tuning's worker loop reads the storage between trials
    (here: its count of the trials) is held until the read is done and raised at the loop's
    checkpoint, not inside SQLAlchemy (where it cut a query short and left a traceback)."""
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
            _signal_self()
            reads.append(out)  # reached: the read was not cut short
        return out

    monkeypatch.setattr(study_mod, "count_trials", count)
    with pytest.raises(Stopped):
        study_mod.run_worker(setup)
    assert reads == [(1, 0)]  # the read finished; the stop came at the next checkpoint
    storage = study_mod.open_storage(setup.storage_url, setup.heartbeat_s)
    assert real(study_mod.open_study(setup, storage, create=False)) == (1, 0)  # none RUNNING


_DROPPED = r"""
import os, signal, sys, time
from cosim import stopping
stopping.install()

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
    stopping.delivered()
    print("stopped by", exc)
    sys.exit(3)
print("the stop was lost")
"""


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGINT"])
def test_a_stop_dropped_by_a_finalizer_is_raised_again(sig):
    """A SIGTERM or Ctrl-C that lands in a finalizer (as one did in importlib's module-lock
    callback at a run's start-up) stops the command all the same, without Python's
    "Exception ignored" report."""
    r = subprocess.run([sys.executable, "-c", _DROPPED % sig], capture_output=True, text=True,
                       cwd=ROOT, timeout=120)
    assert (r.returncode, r.stdout.strip()) == (3, f"stopped by {sig}"), r.stdout + r.stderr
    assert "Exception ignored" not in r.stderr, r.stderr


_ORPHAN = r"""
import os, sys, time
from cosim.workers import start_process
def sleep():
    time.sleep(120)
if __name__ == "__main__":
    proc = start_process(sleep)
    print(proc.pid, flush=True)
    time.sleep(120)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_started_process_ends_when_its_parent_is_killed(tmp_path):
    """``kill -9`` of the parent: the child's watch of the spawn pipe sees it at once and the
    child ends (SIGTERM), nothing bound at import."""
    script = tmp_path / "orphan.py"
    script.write_text(_ORPHAN)
    parent = subprocess.Popen([sys.executable, str(script)], cwd=ROOT, stdout=subprocess.PIPE,
                              text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    child = int(parent.stdout.readline())
    import time

    time.sleep(0.5)  # the child has reached its entry function (bind_child)
    parent.kill()
    parent.wait(timeout=30)
    deadline = time.monotonic() + 30
    while os.path.exists(f"/proc/{child}") and time.monotonic() < deadline:
        try:
            state = open(f"/proc/{child}/stat").read().rsplit(")", 1)[1].split()[0]
        except OSError:
            break
        if state == "Z":
            break
        time.sleep(0.05)
    assert time.monotonic() < deadline, "the child outlived its parent"
