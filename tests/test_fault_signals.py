"""Fault injection with real processes: full output streams, SIGINT/SIGTERM at
start-up and mid-run, SIGKILL mid-run and of ``cosim bench``'s compile probe.

Every case waits for an event, never for a time: start-up is "the signal handlers are
installed" (``SigCgt`` in ``/proc/<pid>/status``), mid-run is "the run's temporary folder
exists and its workers are up"; then it checks the exit code, the one line on stderr, that
no process of the command is left and that the earlier results are unchanged.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from functools import partial
from pathlib import Path

import pytest
from faults import N30, TINY, snapshot

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="reads /proc and needs Linux's PR_SET_PDEATHSIG")

COSIM = [sys.executable, "-m", "cosim.cli"]
LONG = ["--set", "deployment.subnetworks=3", "--set", "horizon_steps=200000", "--set",
        "episodes=4"]
TIMEOUT = 120.0


def wait_for(what: str, cond, timeout: float = TIMEOUT, every: float = 0.02):
    """Poll ``cond()`` until it is truthy (returns it); fail naming ``what`` after
    ``timeout`` seconds (generous: the machine is shared)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        got = cond()
        if got:
            return got
        time.sleep(every)
    raise AssertionError(f"timed out waiting for {what}")


def descendants(pid: int) -> set[int]:
    """Every living descendant of ``pid`` (from /proc/<pid>/task/*/children)."""
    out: set[int] = set()
    todo = [pid]
    while todo:
        p = todo.pop()
        try:
            tasks = os.listdir(f"/proc/{p}/task")
        except OSError:
            continue
        for t in tasks:
            try:
                kids = Path(f"/proc/{p}/task/{t}/children").read_text().split()
            except OSError:
                continue
            for k in map(int, kids):
                if k not in out:
                    out.add(k)
                    todo.append(k)
    return out


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def handlers_installed(pid: int) -> bool:
    """cosim's SIGTERM handler is in place (the CLI has started)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("SigCgt:"):
                return bool(int(line.split()[1], 16) & (1 << (signal.SIGTERM - 1)))
    except OSError:
        pass
    return False


@pytest.fixture(scope="module")
def earlier_run(tmp_path_factory):
    base = tmp_path_factory.mktemp("earlier")
    subprocess.run([*COSIM, "run", str(N30), *TINY, "--no-progress", "--out",
                    str(base / "old")], check=True, capture_output=True, timeout=TIMEOUT)
    return base


@pytest.fixture
def earlier(earlier_run, tmp_path):
    """A results folder holding one earlier run ("old"), this test's own copy: what a failing
    test leaves in it cannot fail the next test."""
    return Path(shutil.copytree(earlier_run, tmp_path / "results"))


def start(*argv: str, cwd: Path, **kw) -> subprocess.Popen:
    return subprocess.Popen([*COSIM, *map(str, argv)], cwd=cwd, stdout=kw.pop("stdout",
                            subprocess.PIPE), stderr=subprocess.PIPE, text=True, **kw)


def finish(proc: subprocess.Popen) -> tuple[int, str]:
    _, err = proc.communicate(timeout=TIMEOUT)
    return proc.returncode, err.strip()


@pytest.mark.parametrize("argv", [["run", str(N30), *TINY, "--no-progress", "--out", "r"],
                                  ["rates", str(N30), *TINY, "--episodes", "2"]])
def test_full_output_stream(argv, earlier, tmp_path):
    """``cosim run ... > /dev/full``: one line naming standard output, exit 74, the run kept."""
    with open("/dev/full", "w") as full:
        proc = start(*argv, cwd=tmp_path, stdout=full)
        code, err = finish(proc)
    assert code == 74, err
    assert err.splitlines() == [err] and "standard output" in err and "No space left" in err
    if argv[0] == "run":
        assert (tmp_path / "r" / "summary.json").is_file()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_at_start_up(sig, earlier, tmp_path):
    before = snapshot(earlier)
    proc = start("run", N30, *LONG, "--no-progress", "--out", earlier / "new", cwd=tmp_path)
    wait_for("cosim's signal handlers", lambda: handlers_installed(proc.pid))
    proc.send_signal(sig)
    code, err = finish(proc)
    assert code == 128 + sig, err
    assert err.splitlines() == [err] and f"stopped by {signal.Signals(sig).name}" in err
    assert snapshot(earlier) == before and not (earlier / "new").exists()
    assert [p.name for p in earlier.iterdir()] == ["old"]  # no lock, no temporary


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL])
def test_signal_mid_run_leaves_no_process_and_no_partial_run(sig, earlier, tmp_path):
    before = snapshot(earlier)
    proc = start("run", N30, *LONG, "--no-progress", "--jobs", "2", "--batch", "1", "--out",
                 earlier / "new", cwd=tmp_path)
    tmp = earlier / f".new.tmp-{proc.pid}"
    wait_for("the run's temporary folder", tmp.exists)
    workers = wait_for("two worker processes", lambda: len(descendants(proc.pid)) >= 2
                       and descendants(proc.pid))
    proc.send_signal(sig)
    code, err = finish(proc)
    wait_for("every worker to end", lambda: not any(alive(p) for p in workers))
    if sig == signal.SIGKILL:
        assert code == -signal.SIGKILL
        # a kill -9 cannot clean up: its temporary goes with the next run in the same folder
        from cosim.rundir import clean_stale

        clean_stale(earlier)
    else:
        assert code == 128 + sig, err
        assert err.splitlines() == [err] and "nothing saved" in err
    assert snapshot(earlier) == before and sorted(p.name for p in earlier.iterdir()) == ["old"]


_SUBREAPER = r"""
import ctypes, os, signal, subprocess, sys, time
ctypes.CDLL(None).prctl(36, 1, 0, 0, 0)  # PR_SET_CHILD_SUBREAPER: orphans come to us
bench = subprocess.Popen(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
def kids(pid):  # the compile probe (bench also runs `uname -p` for platform.processor())
    try:
        found = [int(k) for t in os.listdir(f"/proc/{pid}/task")
                 for k in open(f"/proc/{pid}/task/{t}/children").read().split()]
        return [k for k in found if b"perf_counter" in open(f"/proc/{k}/cmdline", "rb").read()]
    except OSError:
        return []
end = time.monotonic() + 120
while not kids(bench.pid) and time.monotonic() < end:
    time.sleep(0.02)
probe = kids(bench.pid)[0]
bench.kill(); bench.wait()
_, status = os.waitpid(probe, 0)  # the orphaned probe is now our child
# killed by its PDEATHSIG, or exit 143: bench died before the prctl (bound_preexec)
print("bound" if (os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGTERM) or
      (os.WIFEXITED(status) and os.WEXITSTATUS(status) == 143) else status)
"""


def test_sigkill_of_bench_ends_its_compile_probe(tmp_path):
    """The compile-timing child gets SIGTERM (PR_SET_PDEATHSIG) when bench is killed: seen
    by a subreaper that inherits the orphan and reads how it ended (not by timing)."""
    out = subprocess.run([sys.executable, "-c", _SUBREAPER, *COSIM, "bench", str(N30), *TINY,
                          "--episodes", "1"], cwd=tmp_path, capture_output=True, text=True,
                         timeout=TIMEOUT)
    assert out.stdout.split() == ["bound"], out.stderr


def test_closed_output_stream(tmp_path):
    """``cosim rates ... >&-`` (standard output closed): one line, exit 74."""
    proc = subprocess.Popen([*COSIM, "rates", str(N30), *TINY, "--episodes", "2"], cwd=tmp_path,
                            stderr=subprocess.PIPE, text=True, preexec_fn=lambda: os.close(1))
    code, err = finish(proc)
    assert code == 74, err
    assert err.splitlines() == [err] and "standard output" in err and "closed" in err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_while_the_sweeps_cluster_starts_is_one_line(sig, tmp_path):
    """A stop while Dask's LocalCluster starts (its workers are being spawned) is held until
    the cluster is up, then the cluster is closed: one line, the signal's code, no Dask
    traceback, no process left."""
    spec = tmp_path / "s.yaml"
    spec.write_text(f"scenario: {N30}\nschemes: [fixed]\nepisodes: 2\n"
                    "set: {deployment.subnetworks: 3, horizon_steps: 20}\n")
    proc = start("sweep", spec, "--workers", "2", "--out", tmp_path / "out", "--no-progress",
                 cwd=tmp_path)
    wait_for("a Dask worker process", lambda: any(
        "distributed" in Path(f"/proc/{k}/cmdline").read_bytes().decode(errors="replace")
        or "multiprocessing" in Path(f"/proc/{k}/cmdline").read_bytes().decode(errors="replace")
        for k in descendants(proc.pid) if Path(f"/proc/{k}/cmdline").exists()))
    kids = descendants(proc.pid)
    proc.send_signal(sig)
    code, err = finish(proc)
    assert code == 128 + sig, err
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    deadline = time.monotonic() + 30
    while any(alive(k) for k in kids) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(alive(k) for k in kids)


def marked(mark: str) -> set[int]:
    """Living processes whose environment holds ``COSIM_TEST_MARK=<mark>`` (every process a
    command started inherits it, orphans too, whoever their parent is now)."""
    found = set()
    needle = f"COSIM_TEST_MARK={mark}".encode()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                if needle in Path(f"/proc/{entry}/environ").read_bytes().split(b"\0"):
                    found.add(int(entry))
            except OSError:
                pass
    return {p for p in found if alive(p)}


def dask_child(pid: int) -> bool:
    for k in descendants(pid):
        try:
            if b"multiprocessing" in Path(f"/proc/{k}/cmdline").read_bytes():
                return True
        except OSError:
            pass
    return False


def test_sigterm_anywhere_in_the_sweeps_start_up_is_one_line(tmp_path):
    """SIGTERM at instants spread over ``cosim sweep``'s start-up (importing Dask, spawning
    the LocalCluster's worker, the worker connecting), repeated within a time budget to hit
    the windows: every time exit 143, one line, no traceback, no process of it left."""
    spec = tmp_path / "s.yaml"
    spec.write_text(f"scenario: {N30}\nschemes: [fixed]\nepisodes: 2\n"
                    "set: {deployment.subnetworks: 3, horizon_steps: 20}\n")
    moments = [(handlers_installed, 0.0), (dask_child, 0.0), (handlers_installed, 0.4),
               (dask_child, 0.3), (handlers_installed, 0.8), (dask_child, 0.6)]
    end = time.monotonic() + 12.0
    tried = 0
    while tried < 3 or (tried < len(moments) and time.monotonic() < end):
        landmark, after = moments[tried]
        mark = f"{os.getpid()}-{tried}"
        proc = start("sweep", spec, "--workers", "1", "--out", tmp_path / f"out{tried}",
                     "--no-progress", cwd=tmp_path,
                     env={**os.environ, "COSIM_TEST_MARK": mark})
        wait_for(landmark.__name__, partial(lambda seen, p: seen(p.pid) or p.poll() is not None,
                                            landmark, proc), every=0.005)
        time.sleep(after)
        proc.send_signal(signal.SIGTERM)
        code, err = finish(proc)
        assert code == 143, (tried, err)
        assert err.splitlines() == [err] and err.startswith("cosim: stopped by SIGTERM"), \
            (tried, err)
        wait_for("no process of the sweep", partial(lambda m: not marked(m), mark), timeout=30)
        tried += 1
