"""``cosim sweep``: grids on Dask equal single runs, resumption, real scheduler/worker processes,
one-line spec errors, the committed specs, policies and the sweep plots."""

from __future__ import annotations

import json
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from functools import cache
from pathlib import Path

import pandas as pd
import pytest
import yaml

from cosim.cli import main
from cosim.engine import simulate
from cosim.provenance import made_with
from cosim.scenario import ScenarioError, load_scenario
from cosim.schemes.cica import CicaPolicy
from cosim.sweep.execute import run_sweep
from cosim.sweep.plan import make_plan
from cosim.sweep.spec import load_spec, spec_from_dict
from cosim.sweep.store import STORE_NAME, Store, StoreMismatch
from tests.conftest import N30, ROOT

# the Table II fields compared with single runs (wall times excluded)
FIELDS = ("p99_mean_lqr", "median_mean_lqr", "mean_mean_lqr", "max_mean_lqr", "fallen_share",
          "failure_rate", "mean_sinr_db", "delivered_share", "mean_age_ms", "packets_generated",
          "packets_delivered", "packets_dropped", "episodes")
TIMES = ["wall_s", "plant_steps_per_s"]
GRID = {"deployment.subnetworks": [4, 8], "traffic.packet_bytes": [64, 128]}
BASE = {"scenario": str(N30), "schemes": ["fixed", "cica"], "episodes": 3, "seed": 7,
        "task_episodes": 2, "set": {"horizon_steps": 80}, "grid": GRID}


def write_spec(tmp_path: Path, name: str = "grid", **changes) -> Path:
    data = {**BASE, **changes}
    data = {k: v for k, v in data.items() if v is not None}
    p = tmp_path / f"{name}.yaml"
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


@cache
def expected_rows() -> pd.DataFrame:
    """The 8 rows from single `simulate` calls, as `cosim run` computes them."""
    rows = []
    for n in GRID["deployment.subnetworks"]:
        for b in GRID["traffic.packet_bytes"]:
            sc = load_scenario(N30, [f"deployment.subnetworks={n}", f"traffic.packet_bytes={b}",
                                     "horizon_steps=80"])
            for scheme in BASE["schemes"]:
                s = simulate(sc, scheme, episodes=3, seed=7).summary()
                rows.append({"deployment.subnetworks": n, "traffic.packet_bytes": b,
                             "scheme": scheme, **{k: s[k] for k in FIELDS}})
    return pd.DataFrame(rows)


def assert_same_as_single_runs(df: pd.DataFrame) -> None:
    exp = expected_rows()
    assert list(df.columns[:3]) == ["deployment.subnetworks", "traffic.packet_bytes", "scheme"]
    assert len(df) == 8
    pd.testing.assert_frame_equal(df[list(exp.columns)].reset_index(drop=True), exp,
                                  check_dtype=False)


@pytest.fixture(scope="module")
def cluster():
    """One 2-worker LocalCluster shared by the tests that pass --scheduler (saves start-ups)."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as c:
        yield c


def test_grid_on_local_cluster_equals_single_runs(tmp_path, capsys):
    spec = write_spec(tmp_path)
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "2", "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "computed 16 of 16 tasks" in text and "2 Dask workers" in text
    df = pd.read_parquet(out / "results.parquet")
    assert_same_as_single_runs(df)
    csv = pd.read_csv(out / "results.csv")
    pd.testing.assert_frame_equal(csv[list(expected_rows().columns)],
                                  df[list(expected_rows().columns)], check_dtype=False)
    assert {"wall_s", "k", "eta0"} <= set(df.columns)
    assert df[df.scheme == "cica"].k.eq(0.12).all() and df[df.scheme == "fixed"].k.isna().all()
    resolved = yaml.safe_load((out / "spec.yaml").read_text())
    assert resolved["grid"] == GRID and resolved["task_episodes"] == 2
    # the installation that computed it: this process and its two workers, one and the same
    assert json.loads((out / "made_with.json").read_text()) == [made_with()]
    assert not [p for p in out.iterdir() if p.name.startswith(".")]
    # cosim plot on the sweep directory: every metric against each axis, a line per scheme
    assert main(["plot", str(out)]) == 0
    figs = sorted(p.name for p in (out / "figures").iterdir())
    assert figs == ["sweep_deployment_subnetworks.png", "sweep_traffic_packet_bytes.png"]
    from viz.plots import sweep_data

    lines = sweep_data(df, "deployment.subnetworks", "p99_mean_lqr")
    assert len(lines) == 4 and all(ln["x"] == [4, 8] for ln in lines)


def test_resume_computes_only_missing_and_refuses_another_spec(tmp_path, cluster, capsys):
    spec = write_spec(tmp_path)
    plan = make_plan(load_spec(spec))
    out = tmp_path / "out"
    first = run_sweep(plan, out, scheduler=cluster.scheduler_address, progress=False,
                      log=lambda s: None)
    assert (first.tasks, first.computed) == (16, 16)
    store = Store(out / STORE_NAME)
    for key in ("p0/fixed/0", "p3/cica/2"):  # as if the sweep had been killed before them
        store.delete_task(key)
    store.close()
    again = run_sweep(plan, out, scheduler=cluster.scheduler_address, progress=False,
                      log=lambda s: None)
    assert again.computed == 2
    pd.testing.assert_frame_equal(again.table.drop(columns=TIMES),
                                  first.table.drop(columns=TIMES))
    assert_same_as_single_runs(again.table)
    # nothing missing: no cluster needed at all
    assert run_sweep(plan, out, scheduler="tcp://127.0.0.1:1", progress=False).computed == 0
    # a changed spec under the same directory is refused, in one line
    changed = write_spec(tmp_path, episodes=4)
    assert main(["sweep", str(changed), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "holds a sweep of another spec" in err and "episodes" in err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_stop_while_the_table_is_written_leaves_the_earlier_pair(sig, tmp_path, cluster,
                                                                   capsys, monkeypatch):
    """results.parquet and results.csv are one set: a stop once the parquet is written (into
    its temporary) and while the csv is written leaves both earlier files and no temporary;
    the stored tasks stay, and the same command then writes the whole pair."""
    spec = write_spec(tmp_path)
    out = tmp_path / "out"
    run_sweep(make_plan(load_spec(spec)), out, scheduler=cluster.scheduler_address,
              progress=False, log=lambda s: None)
    for name in ("results.parquet", "results.csv"):
        (out / name).write_text("an earlier table\n")
    real = pd.DataFrame.to_csv

    def to_csv(self, *a, **k):  # the csv is written, and the stop comes before the renames
        real(self, *a, **k)
        os.kill(os.getpid(), sig)
        for _ in range(1000):
            pass

    monkeypatch.setattr(pd.DataFrame, "to_csv", to_csv)
    again = ["sweep", str(spec), "--out", str(out), "--scheduler", "tcp://127.0.0.1:1",
             "--no-progress"]  # every task is stored: no cluster is needed
    assert main(again) == 128 + sig
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and f"stopped by {signal.Signals(sig).name}" in err
    assert [(out / n).read_text() for n in ("results.parquet", "results.csv")] == [
        "an earlier table\n"] * 2
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]
    monkeypatch.undo()
    assert main(again) == 0 and "computed 0 of 16 tasks" in capsys.readouterr().out
    assert_same_as_single_runs(pd.read_parquet(out / "results.parquet"))


def test_store_refuses_another_plan_once_something_is_stored(tmp_path):
    Store.open(tmp_path / "d", "a" * 64, {"episodes": 3}).close()
    store = Store.open(tmp_path / "d", "b" * 64, {"episodes": 4})  # empty: takes the new plan
    store.put_training("t", {"policy": CicaPolicy(k=0.1, eta0=5.0), "trial": 3})
    assert store.trainings() == {"t": {"policy": {"k": 0.1, "eta0": 5.0}, "trial": 3}}
    assert store.policy("t", "cica") == CicaPolicy(k=0.1, eta0=5.0)
    store.close()
    with pytest.raises(StoreMismatch, match="differs in episodes"):
        Store.open(tmp_path / "d", "c" * 64, {"episodes": 5})
    (tmp_path / "e").mkdir()
    (tmp_path / "e" / "x.txt").write_text("not a sweep")
    with pytest.raises(StoreMismatch, match="not a sweep directory"):
        Store.open(tmp_path / "e", "a" * 64, {})


def _stored(out: Path) -> int:
    try:
        with sqlite3.connect(out / STORE_NAME, timeout=5) as db:
            return db.execute("SELECT COUNT(*) FROM tasks").fetchone()[0]
    except sqlite3.OperationalError:  # not created yet
        return 0


def test_killed_sweep_resumes_without_recomputing(tmp_path, cluster):
    spec = write_spec(tmp_path, "slow", episodes=6, task_episodes=1,
                      set={"horizon_steps": 600})
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "cosim.cli", "sweep", str(spec), "--out", str(out),
           "--scheduler", cluster.scheduler_address, "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.monotonic() + 60
    while _stored(out) < 3 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = _stored(out)
    assert before >= 3
    plan = make_plan(load_spec(spec))
    res = run_sweep(plan, out, scheduler=cluster.scheduler_address, progress=False,
                    log=lambda s: None)
    assert res.tasks == 48 and res.computed == 48 - before
    assert len(res.table) == 8


def _scheduler_address(path: Path, proc: subprocess.Popen, timeout: float = 60) -> str:
    """The address a scheduler started with ``--port 0`` bound itself (its scheduler file)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, "the scheduler exited"
        try:
            return json.loads(path.read_text())["address"]
        except (OSError, ValueError, KeyError):  # not written yet
            time.sleep(0.1)
    raise AssertionError("the scheduler wrote no address")


def test_real_dask_scheduler_and_worker_processes(tmp_path):
    """A real scheduler (on a port it binds itself) and two worker processes."""
    sched_file = tmp_path / "scheduler.json"
    dask = [sys.executable, "-m", "dask"]
    procs = [subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(sched_file)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        address = _scheduler_address(sched_file, procs[0])
        procs.append(subprocess.Popen([*dask, "worker", address, "--nworkers", "2",
                                       "--nthreads", "1", "--no-dashboard"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        out = tmp_path / "out"
        assert main(["sweep", str(write_spec(tmp_path)), "--out", str(out), "--scheduler",
                     address, "--no-progress"]) == 0
        assert_same_as_single_runs(pd.read_parquet(out / "results.parquet"))
        # the workers' installation is recorded as they report it, beside the client's
        store = Store(out / STORE_NAME)
        assert store.made_with() == [made_with()]
        store.add_made_with([{**made_with(), "python": "3.99.0"}])  # a worker elsewhere
        assert [r["python"] for r in store.made_with()] == [made_with()["python"], "3.99.0"]
        store.close()
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


BAD = [
    ({"colour": "red"}, "bad.yaml: colour: unknown key"),
    ({"grid": {}}, "bad.yaml: grid: empty grid"),
    ({"grid": {"traffic.packet_bytes": []}}, "bad.yaml: grid.traffic.packet_bytes: empty list"),
    ({"schemes": ["fixed", "nope"]}, "bad.yaml: schemes: no scheme 'nope'"),
    ({"grid": {"traffic.colour": [1, 2]}}, "bad.yaml: grid.traffic.colour: unknown key"),
    ({"grid": {"traffic.packet_bytes": [64, -1]}}, "bad.yaml: grid.traffic.packet_bytes: must "
     "be >= 1"),
    ({"set": {"traffic.period_ms": "often"}}, "bad.yaml: set.traffic.period_ms: must be a whole"),
    ({"zip": {"traffic.packet_bytes": [64, 128], "episodes": [1]}}, "bad.yaml: zip: lists of a "
     "zip group must have equal lengths"),
    ({"policies": {"p": {"k": 0.1}}, "schemes": ["p"]}, "bad.yaml: policies.p.eta0: is required"),
    ({"cells": {"a": {"grid": {"deployment.subnetworks": [4]}}}},
     "cells.a.grid.deployment.subnetworks: key deployment.subnetworks is already an axis"),
]


@pytest.mark.parametrize(("change", "message"), BAD)
def test_bad_spec_is_one_line_and_exit_2(tmp_path, capsys, change, message):
    spec = write_spec(tmp_path, "bad", **change)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("cosim: error: ")
    assert message in err, err
    assert not (tmp_path / "o").exists()


def test_unreachable_scheduler_is_one_line_and_exit_2(tmp_path, capsys):
    with socket.socket() as held:  # bound, never listening: the port refuses connections
        held.bind(("127.0.0.1", 0))
        port = held.getsockname()[1]
        code = main(["sweep", str(write_spec(tmp_path)), "--out", str(tmp_path / "o"),
                     "--scheduler", f"tcp://127.0.0.1:{port}", "--timeout", "1",
                     "--no-progress"])
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--scheduler: cannot reach tcp://127.0.0.1:{port}" in err
    assert not (tmp_path / "o").exists()


def test_density_that_cannot_be_placed_is_one_line_and_exit_2(tmp_path, cluster, capsys):
    spec = write_spec(tmp_path, "dense", grid={"deployment.subnetworks": [4, 60]},
                      set={"horizon_steps": 50, "deployment.placement_attempts": 60})
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--scheduler",
                 cluster.scheduler_address, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "dense.yaml: deployment.subnetworks: too dense" in err
    assert "deployment.subnetworks=60" in err


def test_zip_cells_and_scenario_lists_plan(tmp_path):
    spec = spec_from_dict({
        "scenario": [str(N30), str(ROOT / "scenarios" / "n25.yaml")], "schemes": ["fixed"],
        "set": {"horizon_steps": 50}, "task_episodes": 3,
        "zip": {"traffic.period_ms": [1, 2], "episodes": [4, 2]},
        "cells": {"a": {}, "b": {"schemes": ["cica", "rr5"],
                                 "grid": {"traffic.buffer_packets": [1, 2]}}},
    }, path=str(tmp_path / "s.yaml"))
    plan = make_plan(spec)
    assert plan.axis_columns == ("scenario", "cell", "traffic.period_ms", "episodes",
                                 "traffic.buffer_packets")
    assert len(plan.points) == 2 * (2 + 2 * 2) and len(plan.rows) == 2 * (2 + 2 * 2 * 2)
    p = plan.points[-1]
    assert p.coords == {"scenario": str(ROOT / "scenarios" / "n25.yaml"), "cell": "b",
                        "traffic.period_ms": 2, "episodes": 2, "traffic.buffer_packets": 2}
    assert (p.scenario.traffic.period_ms, p.scenario.episodes, p.scenario.traffic.buffer_packets,
            p.scenario.deployment.subnetworks) == (2, 2, 2, 25)
    # tasks: 4 episodes in batches of 3 -> 2 tasks; 2 episodes -> 1
    assert [t.n for t in plan.tasks if t.point == 0] == [3, 1]
    assert make_plan(spec).sha == plan.sha
    other = spec_from_dict({**spec.resolved, "task_episodes": 2}, path=spec.path)
    assert make_plan(other).sha != plan.sha


def test_per_axis_scheme_lists(tmp_path):
    spec = spec_from_dict({
        "scenario": str(N30), "schemes": ["fixed", "cica"], "set": {"horizon_steps": 50},
        "grid": {"deployment.subnetworks": [4, 6],
                 "schemes.cica.k": {"values": [0.06, 0.12], "schemes": ["cica"]}},
        "zip": {"traffic.packet_bytes": [64, 128], "traffic.buffer_packets": [1, 2],
                "schemes": ["fixed"]},
    }, path=str(tmp_path / "s.yaml"))
    plan = make_plan(spec)
    assert spec.name == "s"
    rows = [(plan.points[r.point].coords, r.scheme) for r in plan.rows]
    fixed = [c for c, s in rows if s == "fixed"]
    cica = [c for c, s in rows if s == "cica"]
    assert len(fixed) == 4 and all("schemes.cica.k" not in c for c in fixed)
    assert {(c["deployment.subnetworks"], c["traffic.packet_bytes"]) for c in fixed} == {
        (4, 64), (4, 128), (6, 64), (6, 128)}
    assert len(cica) == 4 and all("traffic.packet_bytes" not in c for c in cica)
    assert sorted(plan.points[r.point].scenario.scheme("cica").params["k"]
                  for r in plan.rows if r.scheme == "cica") == [0.06, 0.06, 0.12, 0.12]
    from viz.plots import sweep_data

    df = pd.DataFrame({"deployment.subnetworks": [6, 6, 6, 4, 4, 4],
                       "schemes.cica.k": [None, 0.06, 0.12] * 2,
                       "scheme": ["fixed", "cica", "cica"] * 2, "p99_mean_lqr": range(6)})
    lines = sweep_data(df, "deployment.subnetworks", "p99_mean_lqr")
    assert [ln["label"] for ln in lines] == ["fixed", "cica, schemes.cica.k=0.06",
                                             "cica, schemes.cica.k=0.12"]
    assert lines[0]["x"] == [4, 6] and list(lines[0]["y"]) == [3, 0]
    with pytest.raises(ScenarioError, match=r"grid.schemes.cica.k.schemes\[0\]: 'rr5' is not"):
        spec_from_dict({**spec.resolved, "grid": {"schemes.cica.k": {
            "values": [0.1], "schemes": ["rr5"]}}}, path=spec.path)


def test_fixed_and_learned_policies(tmp_path, cluster):
    spec = write_spec(tmp_path, "pol", schemes=["paper", "learned", "cica"], episodes=2,
                      grid={"deployment.subnetworks": [4]}, set={"horizon_steps": 50},
                      policies={"paper": {"k": 0.12, "eta0": 56},
                                "learned": {"train": {"set": {"deployment.subnetworks": 5}},
                                            "trials": 2, "episodes": 1, "startup_trials": 2}})
    plan = make_plan(load_spec(spec))
    assert list(plan.trainings) == ["learned"]
    assert plan.trainings["learned"].scenario.deployment.subnetworks == 5
    out = tmp_path / "out"
    res = run_sweep(plan, out, scheduler=cluster.scheduler_address, progress=False,
                    log=lambda s: None)
    assert res.trained == 1
    df = res.table.set_index("scheme")
    # the paper's (0.12, 56) as a policy is the scenario's cica scheme: same numbers
    for f in FIELDS:
        assert df.loc["paper", f] == df.loc["cica", f]
    learned = Store(out / STORE_NAME).trainings()["learned"]
    assert df.loc["learned", "k"] == learned["policy"]["k"] and learned["trials"] == 2
    assert df.loc["learned", "eta0"] == learned["policy"]["eta0"]
    assert df.loc["learned", "kind"] == "cica"
    assert (out / "studies" / "learned.db").exists()


def _committed_specs() -> list[Path]:
    return sorted((ROOT / "sweeps").glob("*.yaml"))


@pytest.mark.parametrize("path", _committed_specs(), ids=lambda p: p.name)
def test_committed_specs_validate(path, monkeypatch):
    monkeypatch.chdir(ROOT)
    plan = make_plan(load_spec(path.relative_to(ROOT), smoke=True))
    assert plan.tasks and all(t.n <= 2 for t in plan.tasks)


def test_scenario_list_cells_smoke_and_set_run_as_single_runs(tmp_path, cluster, capsys):
    """A sweep over two scenario files and two cells, run with ``--smoke`` (50 steps, 2
    episodes) and ``--set``: every row of its table is simulate() of that point's scenario
    with the smoke and --set values applied."""
    n25 = ROOT / "scenarios" / "n25.yaml"
    spec = tmp_path / "cells.yaml"
    spec.write_text(yaml.safe_dump({
        "scenario": [str(N30), str(n25)], "schemes": ["fixed"], "seed": 3, "task_episodes": 1,
        "cells": {"a": {}, "b": {"schemes": ["cica"], "grid": {"traffic.buffer_packets": [1, 2]}}},
    }, sort_keys=False))
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--smoke", "--no-progress",
                 "--set", "deployment.subnetworks=3", "--scheduler", cluster.scheduler_address]
                ) == 0
    df = pd.read_csv(out / "results.csv")
    assert len(df) == 2 * (1 + 2)  # per scenario: cell a (fixed), cell b (cica at L = 1, 2)
    for _, row in df.iterrows():
        over = ["deployment.subnetworks=3", "horizon_steps=50", "episodes=2"]
        if row["cell"] == "b":
            over.append(f"traffic.buffer_packets={int(row['traffic.buffer_packets'])}")
        path = N30 if str(row["scenario"]).endswith("n30.yaml") else n25
        s = simulate(load_scenario(path, over), row["scheme"], episodes=2, seed=3).summary()
        assert row["episodes"] == 2
        for k in ("p99_mean_lqr", "median_mean_lqr", "packets_delivered", "mean_sinr_db"):
            assert row[k] == pytest.approx(s[k], rel=1e-12), (row["cell"], k)
    assert sorted(set(df["scheme"])) == ["cica", "fixed"]
