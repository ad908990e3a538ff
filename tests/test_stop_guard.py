"""The tuning's stop guard (cosim/tuning/runner.py): where a stop signal may end a trial, and
that a stop dropped by a finalizer is raised again."""

import gc
import os
import signal

import pytest

from cosim.tuning.runner import StopGuard
from cosim.workers import Terminated


def test_a_stop_in_optunas_bookkeeping_is_held_until_the_objective_starts():
    g = StopGuard()
    with g.installed((signal.SIGTERM,)):
        g.optimizing = True  # inside optimize, outside the objective: unsafe
        os.kill(os.getpid(), signal.SIGTERM)
        assert g.pending == signal.SIGTERM  # held, nothing raised
        g.running = True  # the objective starts: its checkpoint raises it
        with pytest.raises(Terminated):
            g.checkpoint()
        assert g.pending is None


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
