"""cosim's one error family (cosim.errors): every member carries its exit code, and the
command's boundary ends with the code of the class that reached it, through the real CLI."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

import cosim
from cosim import errors
from cosim.cli import main
from cosim.errors import (
    AllocationError,
    CosimError,
    InputError,
    LimitError,
    MachineError,
    RunError,
    SchemeFailure,
    Stopped,
    StreamError,
    UsageError,
    WriteError,
)
from tests.conftest import N30, ROOT

TINY = ["--set", "deployment.subnetworks=3", "--set", "horizon_steps=20", "--set", "episodes=2"]


def test_every_error_of_cosim_is_in_the_family_with_its_exit_code():
    from cosim.paths import PathError
    from cosim.recording import RecordingError
    from cosim.registry import PluginError
    from cosim.scenario import ScenarioError
    from cosim.sweep.execute import SweepError
    from cosim.tuning.compare import CompareError
    from cosim.tuning.study import TuningError
    from cosim.tuning.validation import ValidationError

    inputs = [InputError, UsageError, LimitError, ScenarioError, PathError, PluginError,
              TuningError, SweepError, CompareError, ValidationError, RecordingError]
    assert all(issubclass(c, InputError) and c.exit_code == 2 for c in inputs)
    assert all(issubclass(c, ValueError) for c in inputs)  # as before: a bad value
    assert all(issubclass(c, RunError) and c.exit_code == 1
               for c in (SchemeFailure, AllocationError))
    assert issubclass(AllocationError, ValueError)
    assert all(issubclass(c, MachineError) and c.exit_code == 74
               for c in (WriteError, StreamError))
    assert Stopped(signal.SIGTERM).exit_code == 143 and Stopped(signal.SIGINT).exit_code == 130
    assert Stopped(signal.SIGHUP).exit_code == 129
    # a stop is a KeyboardInterrupt, never caught by `except Exception`; every error is one
    assert issubclass(Stopped, KeyboardInterrupt) and not issubclass(Stopped, Exception)
    assert all(issubclass(c, Exception) for c in (InputError, RunError, MachineError))
    assert all(issubclass(c, CosimError) for c in (InputError, RunError, MachineError, Stopped))
    # the public names of the package are the family's
    assert (cosim.ScenarioError, cosim.PluginError) == (ScenarioError, PluginError)
    assert (cosim.AllocationError, cosim.SchemeFailure) == (AllocationError, SchemeFailure)


@pytest.fixture
def reached(monkeypatch):
    """The classes of the exceptions that reached the boundary of the command."""
    seen: list[type] = []
    real = errors.error_line
    monkeypatch.setattr(errors, "error_line", lambda exc: seen.append(type(exc)) or real(exc))
    return seen


def _bad_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(N30.read_text() + "\nnot_a_section: 1\n")
    return ["run", bad, "--out", tmp_path / "r"]


CASES = {
    "input (a scenario's key)": (_bad_key, InputError),
    "input (a missing file)": (lambda t: ["run", t / "missing.yaml"], InputError),
    "usage (a flag)": (lambda t: ["run", N30, "--schemes", "fixed,fixed", *TINY], UsageError),
    "usage (tune's storage)": (lambda t: ["tune", N30, "--trials", "1", "--storage", "nourl",
                                          *TINY], UsageError),
    "limit": (lambda t: ["rates", N30, "--episodes", "2000000"], LimitError),
    "run (a plugin raising)": (lambda t: ["run", N30, *TINY, "--schemes", "bad", "--set",
                                          "schemes.bad.kind=tests.plugins.faulty:Raises",
                                          "--out", t / "r", "--no-progress"], SchemeFailure),
    "run (an unusable allocation)": (lambda t: ["run", N30, *TINY, "--schemes", "bad", "--set",
                                                "schemes.bad.kind=tests.plugins.faulty:Returns",
                                                "--out", t / "r", "--no-progress"], RunError),
}


@pytest.mark.parametrize("case", list(CASES))
def test_the_boundary_exits_with_the_code_of_the_class_that_reached_it(case, tmp_path, capsys,
                                                                       reached):
    argv, family = CASES[case]
    code = main([str(a) for a in argv(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert len(reached) == 1 and issubclass(reached[0], family), (reached, err)
    assert code == reached[0].exit_code == family.exit_code, err
    assert err.splitlines() == [err] and err.startswith("cosim: error: ")


def test_a_fault_of_the_machine_exits_74(tmp_path):
    """``cosim rates ... > /dev/full``: a StreamError, one line, its exit code."""
    with open("/dev/full", "w") as full:
        r = subprocess.run([sys.executable, "-m", "cosim.cli", "rates", str(N30), *TINY,
                            "--episodes", "2"], stdout=full, stderr=subprocess.PIPE, text=True,
                           cwd=tmp_path, timeout=300)
    assert r.returncode == StreamError.exit_code == 74, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_a_stop_exits_128_plus_its_signal(sig, tmp_path):
    """A stop mid-run: one line naming the signal, exit code 128 + n (Stopped's)."""
    proc = subprocess.Popen([sys.executable, "-m", "cosim.cli", "run", str(N30), "--set",
                             "deployment.subnetworks=3", "--set", "horizon_steps=200000",
                             "--no-progress", "--out", str(tmp_path / "r")],
                            cwd=tmp_path, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    tmp = tmp_path / f".r.tmp-{proc.pid}"
    deadline = time.monotonic() + 120
    while not tmp.exists() and time.monotonic() < deadline:  # the run is under way
        time.sleep(0.05)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == Stopped(sig).exit_code, err
    assert err.strip().splitlines() == [err.strip()]
    assert f"stopped by {signal.Signals(sig).name}" in err
