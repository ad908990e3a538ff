"""Nothing lost, nothing left running: run folders, signals, worker processes, bad input.

The fault-injection tests start real ``cosim`` processes, signal them and look at what is
left in /proc (Linux only); each keeps its simulation tiny.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import optuna
import pytest
import yaml

from cosim.cli import main
from cosim.engine import simulate
from cosim.errors import LimitError
from cosim.paper import comparable_paper_p99
from cosim.rundir import OutputError, atomic_dir, fresh_run_dir, run_id
from cosim.scenario import ScenarioError, load_scenario
from cosim.table import format_table
from cosim.workers import available_cpus, effective_jobs, report_progress, run_parallel
from tests.conftest import N30, ROOT

TINY = ["--set", "deployment.subnetworks=4", "--set", "horizon_steps=50", "--no-progress"]
# a --jobs 2 run that lasts far longer than any test waits (minutes even on a fast machine:
# 4 episodes x 2e7 steps x 6 plants): it is always stopped mid-run (TUNE_LONG likewise: 40
# trials of 3e4 steps, seconds each, far more than any test waits for)
LONG = ["--episodes", "4", "--batch", "1", "--jobs", "2", "--schemes", "fixed",
        "--set", "deployment.subnetworks=6", "--set", "horizon_steps=20000000", "--no-progress"]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
LINUX = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
# --jobs 2 is capped at the CPU count (cosim/workers.py effective_jobs): on one CPU a run has
# no worker process to stop, so the tests about stopping workers do not apply there
TWO_CPUS = pytest.mark.skipif(available_cpus() < 2, reason="--jobs 2 runs no worker on 1 CPU")


def cosim(*argv: str, cwd: Path, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "cosim.cli", *argv], cwd=cwd, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def descendants(pid: int) -> set[int]:
    """All live descendants of ``pid`` (from /proc)."""
    parent: dict[int, int] = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            parent[int(d.name)] = int(stat.rsplit(")", 1)[1].split()[1])
    out: set[int] = set()
    frontier = {pid}
    while frontier:
        frontier = {c for c, p in parent.items() if p in frontier} - out
        out |= frontier
    return out


def alive(pids: set[int]) -> set[int]:
    """The pids that still run (zombies count as gone)."""
    left = set()
    for p in pids:
        try:
            state = Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            left.add(p)
    return left


def wait_for_workers(proc: subprocess.Popen, n: int, timeout: float = 60) -> set[int]:
    """Wait until ``proc`` has at least ``n`` worker processes (spawn children that imported
    cosim), then return all its descendants."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        kids = descendants(proc.pid)
        workers = [k for k in kids if _is_worker(k)]
        if len(workers) >= n:
            time.sleep(1.0)  # let them start on their tasks
            return descendants(proc.pid)
        time.sleep(0.2)
    raise AssertionError("workers did not start")


def _is_worker(pid: int) -> bool:
    try:
        cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
        maps = Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False
    return b"spawn_main" in cmd and "numpy" in maps


def gone_within(pids: set[int], seconds: float) -> dict[int, str]:
    """The pids still alive after ``seconds``, with their command lines (for the report)."""
    deadline = time.monotonic() + seconds
    while alive(pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = {}
    for p in alive(pids):
        try:
            left[p] = Path(f"/proc/{p}/cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
    return left


# ---- processes ---------------------------------------------------------------------------
@LINUX
@TWO_CPUS
def test_kill_9_of_a_jobs_2_run_leaves_no_process(tmp_path):
    proc = cosim("run", str(N30), *LONG, cwd=tmp_path)
    kids = wait_for_workers(proc, 2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=60)
    assert gone_within(kids, 30.0) == {}


@LINUX
@TWO_CPUS
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_ends_a_jobs_2_run_mid_run(tmp_path, sig):
    """The run (whose horizon lasts far longer than the timeouts) ends on the signal with
    the signal's exit code and takes its workers with it; timeouts are generous (a loaded
    machine), the behaviour is what is asserted."""
    proc = cosim("run", str(N30), *LONG, cwd=tmp_path)
    kids = wait_for_workers(proc, 2)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + sig
    assert gone_within(kids, 30.0) == {}
    lines = err.strip().splitlines()
    assert len(lines) == 1 and signal.Signals(sig).name in lines[0] and "nothing saved" in err
    assert not (tmp_path / "runs").exists() or not list((tmp_path / "runs").iterdir())


TUNE_LONG = ["--set", "deployment.subnetworks=4", "--set", "horizon_steps=30000",
             "--episodes", "1", "--trials", "40", "--jobs", "2", "--no-progress"]


def _tune_trials(out: Path) -> list:
    return optuna.load_study(study_name=None, storage=f"sqlite:///{out / 'study.db'}").trials


def _trial_states(out: Path) -> list[str]:
    """The trials' states read straight from the study's SQLite file, read-only (optuna's
    own load_study sets up an engine and checks the schema: a second per poll on a busy
    machine); none while the study is not created yet."""
    try:
        with contextlib.closing(sqlite3.connect(f"file:{out / 'study.db'}?mode=ro", uri=True,
                                                timeout=5)) as db:
            return [state for (state,) in db.execute("SELECT state FROM trials")]
    except sqlite3.Error:  # no file or no table yet
        return []


def wait_for_trials(out: Path, complete: int, running: int, timeout: float = 120) -> None:
    """Poll the study until ``complete`` trials are COMPLETE and ``running`` RUNNING (an
    event, not a fixed sleep: after a complete trial the workers are past their start-up,
    numba's compilation and cache writes included, which a signal must not interrupt)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        states = _trial_states(out)
        if states.count("COMPLETE") >= complete and states.count("RUNNING") >= running:
            return
        time.sleep(0.1)
    raise AssertionError("no trial started")


@LINUX
@TWO_CPUS
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_stops_a_jobs_2_tune_and_its_workers(tmp_path, sig):
    out = tmp_path / "study"
    proc = cosim("tune", str(N30), "--out", str(out), *TUNE_LONG, cwd=tmp_path)
    kids = wait_for_workers(proc, 2)
    wait_for_trials(out, complete=1, running=1)  # the signal comes inside a trial
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + sig
    assert gone_within(kids, 30.0) == {}
    assert "Traceback" not in err and "resume" in err.strip().splitlines()[-1], err
    states = {t.state for t in _tune_trials(out)}
    assert optuna.trial.TrialState.RUNNING not in states  # stopped trials marked FAIL


@LINUX
@TWO_CPUS
def test_kill_9_of_a_jobs_2_tune_leaves_no_process(tmp_path):
    out = tmp_path / "study"
    proc = cosim("tune", str(N30), "--out", str(out), *TUNE_LONG, cwd=tmp_path)
    kids = wait_for_workers(proc, 2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=60)
    assert gone_within(kids, 30.0) == {}


VIEWER_DRIVER = textwrap.dedent("""
    import signal, sys
    from cosim.commands.view import run_viewer
    from cosim import stopping
    stopping.install((signal.SIGTERM,))
    try:
        run_viewer([sys.executable, "-c", "import time; time.sleep(120)"])
    except KeyboardInterrupt:
        sys.exit(143)
""")


@LINUX
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT, signal.SIGKILL])
def test_viewer_ends_with_cosim(tmp_path, sig):
    proc = subprocess.Popen([sys.executable, "-c", VIEWER_DRIVER], env=ENV, cwd=tmp_path)
    deadline = time.monotonic() + 30
    while not descendants(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    time.sleep(0.5)
    kids = descendants(proc.pid)
    assert kids
    proc.send_signal(sig)
    proc.wait(timeout=60)
    assert gone_within(kids, 30.0) == {}


def test_jobs_beyond_the_cpus_are_capped_with_a_note(capsys):
    cpus = len(os.sched_getaffinity(0))
    assert effective_jobs(cpus + 62) == cpus
    assert "capped" in capsys.readouterr().err
    assert effective_jobs(1) == 1 and capsys.readouterr().err == ""


def _chunks(n: int) -> int:
    for _ in range(4):
        report_progress(0.25)
    return n * n


def test_run_parallel_reports_fine_progress_and_keeps_order():
    seen: list[float] = []
    got: list[int] = []
    out = run_parallel(_chunks, [1, 2, 3], 2, on_result=lambda i, r: got.append(i),
                       on_progress=seen.append)
    assert out == [1, 4, 9] and sorted(got) == [0, 1, 2]
    assert sum(seen) == pytest.approx(3.0) and max(seen) < 1


def test_jobs_2_progress_comes_in_fractions_of_an_episode():
    sc = load_scenario(N30, overrides=["deployment.subnetworks=3", "horizon_steps=100"])
    seen: list[float] = []
    simulate(sc, "fixed", episodes=2, batch_size=2, jobs=2, progress=seen.append)
    assert len(seen) > 2 and max(seen) < 2 and sum(seen) == pytest.approx(2.0)


# ---- run folders --------------------------------------------------------------------------
def test_three_concurrent_default_runs_give_three_complete_folders(tmp_path):
    procs = [cosim("run", str(N30), "--episodes", "1", "--schemes", "fixed", *TINY,
                   cwd=tmp_path) for _ in range(3)]
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    runs = sorted((tmp_path / "runs").iterdir())
    assert len(runs) == 3 and not [r for r in runs if r.name.startswith(".")]
    for r in runs:
        assert {f.name for f in r.iterdir()} == {"scenario.yaml", "summary.json", "mean_lqr.csv"}


def test_run_ids_carry_32_random_bits():
    ids = [run_id("n30") for _ in range(50)]
    assert len(set(ids)) == 50  # a collision has probability ~3e-7
    assert all(re.fullmatch(r"n30-\d{8}-\d{6}-[0-9a-f]{8}", i) for i in ids)


def test_a_colliding_run_id_is_drawn_again(tmp_path, monkeypatch):
    """fresh_run_dir skips a folder that exists, and gives up loudly when every draw does."""
    import secrets

    draws = iter(["0000beef", "0000beef", "1234abcd"])
    monkeypatch.setattr(secrets, "token_hex", lambda n: next(draws))
    first = fresh_run_dir(tmp_path, "n30")
    first.mkdir()
    second = fresh_run_dir(tmp_path, "n30")
    assert first.name.endswith("-0000beef") and second.name.endswith("-1234abcd")
    monkeypatch.setattr(secrets, "token_hex", lambda n: "0000beef")
    monkeypatch.setattr("cosim.rundir.run_id", lambda name: first.name)
    with pytest.raises(OutputError, match="no free run id"):
        fresh_run_dir(tmp_path, "n30", tries=3)


def test_a_folder_being_written_is_refused_before_simulating(tmp_path, capsys):
    out = tmp_path / "run"
    with atomic_dir(out):
        code = main(["run", str(N30), "--out", str(out), "--episodes", "1", *TINY])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "another cosim process" in err


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_stale_temp_folders_of_killed_runs_are_removed(tmp_path):
    runs = tmp_path / "runs"
    dead = _dead_pid()
    (runs / f".n30-old.tmp-{dead}").mkdir(parents=True)
    (runs / ".n30-old2.lock").write_text(f"{dead}\n")
    (runs / f".n30-live.tmp-{os.getppid()}").mkdir()  # a live process's: kept
    assert main(["run", str(N30), "--out", str(runs / "new"), "--episodes", "1", *TINY]) == 0
    assert sorted(p.name for p in runs.iterdir()) == [f".n30-live.tmp-{os.getppid()}", "new"]


def test_saved_scenario_records_the_seed_and_episodes_run(tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(N30), "--seed", "7", "--episodes", "2", "--schemes", "fixed",
                 "--out", str(out), *TINY]) == 0
    sc = load_scenario(out / "scenario.yaml")
    assert (sc.seed, sc.episodes) == (7, 2)
    out2 = tmp_path / "again"  # the saved scenario alone reproduces the run
    assert main(["run", str(out / "scenario.yaml"), "--schemes", "fixed", "--out", str(out2),
                 "--no-progress"]) == 0
    assert (out2 / "mean_lqr.csv").read_text() == (out / "mean_lqr.csv").read_text()


def _strict(text: str):
    def refuse(name):
        raise ValueError(f"bare {name} in JSON")
    return json.loads(text, parse_constant=refuse)


def test_summary_json_is_strict_json(tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(N30), "--episodes", "1", "--schemes", "fixed,rr5", "--out",
                 str(out), "--set", "deployment.subnetworks=4", "--set", "horizon_steps=1",
                 "--set", "plant.control_delay_ms=1", "--no-progress"]) == 0
    # one step and a 1 ms loop delay: no control action, so the mean age has no value
    summary = _strict((out / "summary.json").read_text())
    assert None in [v for r in summary["schemes"] for v in r.values()]


def test_a_failed_recording_keeps_the_run_and_prints_the_table(tmp_path, capsys, monkeypatch):
    import cosim.commands.run as run_cmd

    def full_disk(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(run_cmd, "write_recording", full_disk)
    out = tmp_path / "run"
    code = main(["run", str(N30), "--episodes", "1", "--schemes", "fixed", "--out", str(out),
                 "--record", str(tmp_path / "x.rrd"), *TINY])
    cap = capsys.readouterr()
    assert code == 1 and "p99 LQR" in cap.out and f"saved to {out}" in cap.out
    assert len(cap.err.strip().splitlines()) == 1 and "No space left" in cap.err
    summary = json.loads((out / "summary.json").read_text())
    assert "recording" not in summary and summary["schemes"][0]["scheme"] == "fixed"


@pytest.mark.parametrize("flag", ["--out", "--record"])
def test_outputs_under_a_file_are_refused_up_front(tmp_path, capsys, flag):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    target = blocker / ("sub.rrd" if flag == "--record" else "sub")
    argv = ["run", str(N30), "--episodes", "1", *TINY, flag, str(target)]
    if flag == "--record":
        argv += ["--out", str(tmp_path / "run")]
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and flag in err and "not a folder" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_tune_out_under_a_file_is_refused(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code = main(["tune", str(N30), "--out", str(blocker / "s"), "--trials", "1", *TINY])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "--out" in err


@pytest.mark.parametrize("schemes,words", [("fixed,fixed", "more than once"),
                                           ("", "at least one"), (" , ", "at least one")])
def test_schemes_twice_or_none_are_refused(tmp_path, capsys, schemes, words):
    code = main(["run", str(N30), "--schemes", schemes, "--out", str(tmp_path / "r"), *TINY])
    assert code == 2 and words in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_broken_pipe_is_one_line(tmp_path):
    r, w = os.pipe()
    os.close(r)  # the reader has gone (like `| head -1` after its line)
    p = subprocess.run([sys.executable, "-m", "cosim.cli", "run", str(N30), "--episodes", "1",
                        "--schemes", "fixed", "--out", str(tmp_path / "r"), *TINY],
                       stdout=w, stderr=subprocess.PIPE, text=True, env=ENV, timeout=120)
    os.close(w)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "broken pipe" in p.stderr
    assert (tmp_path / "r" / "summary.json").exists()  # the run was saved first


# ---- bad input ----------------------------------------------------------------------------
@pytest.mark.parametrize("eta", ["nan", "-1", "inf"])
def test_rates_refuses_a_bad_eta(capsys, eta):
    assert main(["rates", str(N30), f"--eta={eta}", "--episodes", "1"]) == 2
    assert "--eta" in capsys.readouterr().err


def test_non_utf8_scenario_is_one_line(tmp_path, capsys):
    p = tmp_path / "latin1.yaml"
    p.write_bytes(N30.read_bytes().replace(b"# The paper", "# Das Papier \u00e4".encode(
        "latin-1"), 1))
    assert main(["run", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "UTF-8" in err and "line 1" in err


def test_duplicate_keys_are_refused_with_their_line(tmp_path, capsys):
    p = tmp_path / "dup.yaml"
    lines = N30.read_text().splitlines()
    at = next(i for i, t in enumerate(lines) if t.startswith("  period_ms:"))
    lines.insert(at + 1, "  period_ms: 4")
    p.write_text("\n".join(lines) + "\n")
    assert main(["run", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    line = at + 2
    assert len(err.splitlines()) == 1 and "duplicate key 'period_ms'" in err
    assert f"line {line}" in err and str(p) in err


def test_missing_sections_are_noted_and_recorded(tmp_path, capsys):
    data = yaml.safe_load(N30.read_text())
    del data["metrics"]
    del data["traffic"]["buffer_packets"]
    p = tmp_path / "short.yaml"
    p.write_text(yaml.safe_dump(data))
    out = tmp_path / "run"
    assert main(["run", str(p), "--episodes", "1", "--schemes", "fixed", "--out", str(out),
                 *TINY]) == 0
    err = capsys.readouterr().err
    assert "leaves out traffic.buffer_packets, metrics" in err and "defaults" in err
    saved = yaml.safe_load((out / "scenario.yaml").read_text())
    assert saved["metrics"]["x_threshold_m"] == 0.68 and saved["traffic"]["buffer_packets"] == 4
    assert main(["run", str(N30), "--episodes", "1", "--schemes", "fixed", "--out",
                 str(tmp_path / "full"), *TINY]) == 0
    assert "leaves out" not in capsys.readouterr().err  # the paper's files are complete


def test_hostile_files_are_refused_quickly(tmp_path):
    bomb = tmp_path / "lol.yaml"
    lines = ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, 12)]
    bomb.write_text("\n".join(lines) + "\n")
    giant = tmp_path / "giant.yaml"
    giant.write_text(N30.read_text() + "#" * 2_000_000 + "\n")
    deep = tmp_path / "deep.yaml"
    deep.write_text("name: " + "[" * 50_000 + "]" * 50_000 + "\n")
    for path, words in [(bomb, "values"), (giant, "larger than"),
                        (deep, "nested too deeply|not valid YAML|values")]:
        with pytest.raises(ScenarioError, match=words):
            load_scenario(path)
    for sets, key in [(["horizon_steps=100000000", "episodes=10000000"], "episodes"),
                      (["deployment.subnetworks=100000", "deployment.area_m=[1.0e+6, 1.0e+6]"],
                       "deployment.subnetworks"),
                      (["traffic.buffer_packets=1000000000"], "traffic.buffer_packets")]:
        with pytest.raises(LimitError, match=key):  # a size, not a malformed file
            load_scenario(N30, overrides=sets)
    assert main(["run", str(N30), "--episodes", "10000000000", "--out",
                 str(tmp_path / "r")]) == 2  # refused before any simulation
    assert not (tmp_path / "r").exists()


# ---- misleading output --------------------------------------------------------------------
def test_paper_p99_only_for_the_papers_setup(tmp_path, capsys):
    paper, note = comparable_paper_p99(load_scenario(N30, overrides=["seed=3", "episodes=9"]))
    assert set(paper) >= {"fixed", "cica", "mpr"}
    assert note == "the paper's p99 is over 500 episodes, ours over 9: compare with care"
    assert comparable_paper_p99(load_scenario(N30))[1] == ""  # the paper's 500
    paper, note = comparable_paper_p99(load_scenario(N30, overrides=["horizon_steps=50"]))
    assert paper == {} and "horizon_steps" in note
    paper, note = comparable_paper_p99(load_scenario(N30, overrides=["schemes.cica.k=0.5"]))
    assert "cica" not in paper and "fixed" in paper and "cica" in note
    code = main(["run", str(N30), "--episodes", "1", "--schemes", "fixed", "--out",
                 str(tmp_path / "r"), "--set", "horizon_steps=50", "--no-progress"])
    text = capsys.readouterr().out
    assert code == 0 and "paper p99" not in text.splitlines()[1] and "not shown" in text


def test_a_scheme_without_a_paper_row_shows_a_dash():
    rows = [{"scheme": "mine", "p99_mean_lqr": 1.0, "median_mean_lqr": 1.0,
             "mean_mean_lqr": 1.0, "fallen_share": 0.0, "failure_rate": 0.0,
             "mean_sinr_db": 1.0, "delivered_share": 1.0, "dropped_share": 0.0}]
    text = format_table(rows, paper={"fixed": 2.0})
    assert "nan" not in text and " - " in text


def test_tune_setups_never_share_a_default_study(tmp_path, capsys):
    url = f"sqlite:///{tmp_path / 'study.db'}"
    base = ["tune", str(N30), "--storage", url, "--out", str(tmp_path), "--trials", "1",
            "--episodes", "1", "--startup-trials", "1", "--no-progress",
            "--set", "deployment.subnetworks=3"]
    assert main([*base, "--set", "horizon_steps=20"]) == 0
    # the same folder would mean overwriting the first study's chosen.yaml: refused
    assert main([*base, "--set", "horizon_steps=30"]) == 2
    assert "holds the results of study" in capsys.readouterr().err
    base[base.index("--out") + 1] = str(tmp_path / "second")
    assert main([*base, "--set", "horizon_steps=30"]) == 0  # before: "different scenario"
    names = optuna.get_all_study_names(url)
    assert len(names) == 2 and all(n.startswith("n30-") for n in names)


@pytest.mark.filterwarnings("ignore:Heartbeat of storage is supposed to be used")
def test_resumed_tune_says_why_it_waits(tmp_path, capsys):
    from cosim.cli import build_parser
    from cosim.commands.tune import setup_from_args
    from cosim.tuning import open_study
    from cosim.tuning.study import open_storage

    url = f"sqlite:///{tmp_path / 'study.db'}"
    argv = ["tune", str(N30), "--storage", url, "--out", str(tmp_path), "--trials", "1",
            "--episodes", "1", "--startup-trials", "1", "--no-progress", "--heartbeat", "1",
            "--set", "deployment.subnetworks=3", "--set", "horizon_steps=20"]
    assert main([*argv, "--trials", "0"]) == 2  # no study yet
    capsys.readouterr()
    setup, _ = setup_from_args(build_parser().parse_args(argv))
    study = open_study(setup, open_storage(url, 1))
    dead = study.ask()
    study._storage.record_heartbeat(dead._trial_id)
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "1 running trial(s) from before" in err and "3 s old" in err


def test_help_is_plain_text_and_bare_cosim_prints_usage():
    for argv in (["--help"], ["run", "--help"], ["tune", "--help"], ["view", "--help"]):
        p = subprocess.run([sys.executable, "-m", "cosim.cli", *argv], capture_output=True,
                           text=True, env=ENV, timeout=60)
        assert p.returncode == 0 and "``" not in p.stdout and ":mod:" not in p.stdout
    p = subprocess.run([sys.executable, "-m", "cosim.cli"], capture_output=True, text=True,
                       env=ENV, timeout=60)
    assert p.returncode == 2 and "usage: cosim" in p.stderr and "run" in p.stderr


def test_pytest_q_shows_the_summary_line():
    import tomllib

    opts = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    assert "-q" not in opts.get("addopts", "").split()


def test_building_the_cli_imports_no_engine():
    code = ("import sys; from cosim.cli import build_parser; build_parser(); "
            "print(sorted(m for m in ('cosim.engine', 'control', 'scipy', 'optuna', "
            "'matplotlib') if m in sys.modules))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=ENV,
                       timeout=60)
    assert p.returncode == 0 and p.stdout.strip() == "[]", p.stdout + p.stderr


def test_viewer_runs_the_rerun_binary_itself():
    from cosim.commands.view import direct, viewer_command

    cmd = direct(viewer_command(Path("a.rrd"), web=True, port=9090, grpc_port=9876))
    assert Path(cmd[0]).name == "rerun" and cmd[-1] == "a.rrd"  # not the python wrapper


def test_run_with_too_many_jobs_says_it_caps_them(tmp_path, capsys):
    assert main(["run", str(N30), "--episodes", "1", "--schemes", "fixed", "--jobs", "64",
                 "--out", str(tmp_path / "r"), *TINY]) == 0
    assert "--jobs 64 capped" in capsys.readouterr().err


def test_a_folder_taken_meanwhile_keeps_the_results_elsewhere(tmp_path, capsys, monkeypatch):
    import cosim.rundir as rundir

    out = tmp_path / "run"
    real = rundir.write_run

    def and_someone_creates_out(directory, *a, **k):
        real(directory, *a, **k)
        out.mkdir()
        (out / "theirs.txt").write_text("x")

    monkeypatch.setattr(rundir, "write_run", and_someone_creates_out)
    code = main(["run", str(N30), "--episodes", "1", "--schemes", "fixed", "--out", str(out),
                 *TINY])
    cap = capsys.readouterr()
    err = cap.err.strip()
    assert code == 1 and len(err.splitlines()) == 1 and "saved in" in err
    kept = [p for p in tmp_path.iterdir() if p.name.startswith("run-")]
    assert len(kept) == 1 and (kept[0] / "summary.json").exists()
    assert "p99 LQR" in cap.out and f"saved to {kept[0]}" in cap.out
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("command", ["run", "tune"])
def test_out_in_an_unwritable_folder_is_refused(tmp_path, capsys, monkeypatch, command):
    import cosim.paths as paths

    monkeypatch.setattr(paths.os, "access", lambda *a, **k: False)  # tests may run as root
    argv = [command, str(N30), "--out", str(tmp_path / "new"), *TINY]
    code = main(argv if command == "run" else [*argv, "--trials", "1"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "not writable" in err
    assert list(tmp_path.iterdir()) == []
