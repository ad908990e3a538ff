"""Every command on a Dask cluster: ``cosim run`` and ``cosim tune --scheduler`` give the numbers of
one machine (run: bit for bit per episode; tune: the same study for a fixed sampler seed), a
worker killed mid-run costs its batch a retry, not the run, and a bad or unreachable scheduler is
one line. One real LocalCluster of two worker processes serves the module."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import optuna
import pytest

from cosim.cli import main
from cosim.cluster import ClusterError, check_address, connected, run_tasks
from cosim.engine import simulate
from cosim.scenario import load_scenario
from cosim.tuning import TuneSetup, run_worker
from cosim.tuning.cluster import optimise_on_cluster
from cosim.tuning.study import driver_url
from tests.conftest import N30, ROOT

SMALL = ["--set", "deployment.subnetworks=6", "--set", "horizon_steps=60"]
TUNE = [*SMALL, "--episodes", "2", "--startup-trials", "2", "--trials", "4", "--sampler-seed",
        "3", "--validation-episodes", "0", "--no-progress"]


@pytest.fixture(scope="module")
def cluster():
    """One LocalCluster of two single-threaded worker processes (with nannies: a killed worker
    is restarted), closed at the end of the module."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as c:
        yield c


@pytest.fixture(scope="module")
def client(cluster):
    from distributed import Client

    with Client(cluster) as c:
        yield c


def _square(x: int) -> int:
    return x * x


def test_run_tasks_keeps_the_order_and_reports_each(client):
    seen: list[int] = []
    assert run_tasks(client, _square, list(range(7)), on_result=lambda i, r: seen.append(i)) \
        == [i * i for i in range(7)]
    assert sorted(seen) == list(range(7))


def test_batches_on_the_cluster_equal_one_process_bit_for_bit(client):
    """Episode batches of one episode each, spread over two worker processes, against one
    batch in this process: the same bits per episode, whatever the worker."""
    sc = load_scenario(N30, ["deployment.subnetworks=6", "horizon_steps=60"])
    for scheme in ("fixed", "cica"):
        here = simulate(sc, scheme, episodes=4, seed=5, batch_size=4)
        there = simulate(sc, scheme, episodes=4, seed=5, batch_size=1, client=client)
        assert np.array_equal(here.mean_lqr, there.mean_lqr)
        a, b = here.summary(), there.summary()
        for key in ("p99_mean_lqr", "fallen_share", "mean_sinr_db", "packets_delivered"):
            assert a[key] == b[key], key
    assert not np.array_equal(here.mean_lqr[0], here.mean_lqr[1])  # episodes do differ


def _csv(out: Path) -> str:
    return (out / "mean_lqr.csv").read_text()


def test_run_without_batch_spreads_over_every_worker(cluster, tmp_path, capsys):
    """Without --batch on a cluster, every worker thread gets a batch of each scheme (4
    episodes, 2 workers: batches of 2); the numbers are those of one local batch of 4."""
    args = ["run", str(N30), *SMALL, "--schemes", "fixed,cica", "--episodes", "4",
            "--no-progress"]
    assert main([*args, "--jobs", "1", "--out", str(tmp_path / "local")]) == 0
    capsys.readouterr()
    assert main([*args, "--scheduler", cluster.scheduler_address, "--out",
                 str(tmp_path / "cluster")]) == 0
    err = capsys.readouterr().err
    assert f"batches of 2 episodes on 2 Dask worker thread(s) at {cluster.scheduler_address}" \
        in err
    assert _csv(tmp_path / "cluster") == _csv(tmp_path / "local")


def _worker_pid(client, prefix: str, timeout: float = 120) -> int:
    """The pid of a worker while it is running a task whose key starts with ``prefix``."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for address, keys in client.processing().items():
            if any(str(k).startswith(prefix) for k in keys):
                return int(client.run(os.getpid, workers=[address])[address])
        time.sleep(0.05)
    raise AssertionError(f"no task {prefix}* ran")


def test_run_with_scheduler_survives_a_killed_worker(cluster, client, tmp_path):
    """`cosim run --scheduler` while one of its workers is killed (SIGKILL) in a batch: the
    batch runs again on a worker, the run ends with exit 0 and the numbers of a local run."""
    args = ["run", str(N30), *SMALL, "--set", "horizon_steps=400", "--schemes", "cica",
            "--episodes", "6", "--batch", "1", "--seed", "11", "--no-progress"]
    local = tmp_path / "local"
    assert main([*args, "--jobs", "1", "--out", str(local)]) == 0
    out = tmp_path / "cluster"
    proc = subprocess.Popen([sys.executable, "-m", "cosim.cli", *args, "--scheduler",
                             cluster.scheduler_address, "--out", str(out)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        pid = _worker_pid(client, "cosim-batch-")
        before = set(client.scheduler_info()["workers"])
        os.kill(pid, signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, stderr
    assert _csv(out) == _csv(local)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["workers_made_with"] == [summary["made_with"]]  # one installation
    assert "workers_made_with" not in json.loads((local / "summary.json").read_text())
    client.wait_for_workers(2, timeout=60)  # the nanny restarted the killed one
    assert set(client.scheduler_info()["workers"]) != before


def test_a_stopped_run_cancels_its_batches_on_the_cluster(cluster, client, tmp_path):
    """Ctrl-C during `cosim run --scheduler`: one line, exit 130, nothing saved, and the
    scheduler holds none of its batches afterwards (cancelled, not left computing)."""
    out = tmp_path / "stopped"
    proc = subprocess.Popen([sys.executable, "-m", "cosim.cli", "run", str(N30), *SMALL, "--set",
                             "horizon_steps=400", "--schemes", "cica", "--episodes", "12",
                             "--batch", "1", "--no-progress", "--scheduler",
                             cluster.scheduler_address, "--out", str(out)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _worker_pid(client, "cosim-batch-")
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130
    note, stop = stderr.splitlines()  # where the batches went, then the stop's one line
    assert note.startswith("cosim: note: batches of 1 episodes on 2 Dask worker")
    assert "stopped by SIGINT" in stop and "nothing saved" in stop
    assert not out.exists()
    deadline = time.monotonic() + 30
    while any(str(k).startswith("cosim-batch-") for k in
              client.run_on_scheduler(lambda dask_scheduler: list(dask_scheduler.tasks))):
        assert time.monotonic() < deadline, "batches left on the scheduler"
        time.sleep(0.1)


def _trials(url: str) -> list[tuple]:
    study = optuna.load_study(study_name=None, storage=url)
    return [(t.number, t.state.name, t.params, t.values, t.user_attrs.get("p99"))
            for t in study.trials]


def _setup(url: str) -> TuneSetup:
    sc = load_scenario(N30, ["deployment.subnetworks=6", "horizon_steps=60"])
    return TuneSetup(scenario=sc, scheme="cica", trials=4, episodes=2, train_seed=7,
                     startup_trials=2, ei_candidates=24, storage_url=url, study_name="s",
                     sampler_seed=3)


@pytest.fixture(scope="module")
def local_study(tmp_path_factory) -> list[tuple]:
    """The trials of the study of one local worker (the reference of the cluster's)."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    url = f"sqlite:///{tmp_path_factory.mktemp('local') / 'study.db'}"
    run_worker(_setup(url))
    return _trials(url)


TUNE_CLI = [*SMALL, "--episodes", "2", "--startup-trials", "2", "--trials", "4",
            "--sampler-seed", "3", "--train-seed", "7", "--no-progress", "--jobs", "1"]


def test_tune_on_the_cluster_is_the_local_study_and_reproducible(cluster, client, tmp_path,
                                                                 local_study):
    """For a fixed sampler seed: one trial at a time on the cluster (`cosim tune --scheduler
    --jobs 1`) is the study of a local worker, trial for trial; two at a time is the same study
    twice, and not the one of one at a time (the sampler knows less when it draws)."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    urls = {name: f"sqlite:///{tmp_path / name}.db" for name in ("two", "again")}
    for name in ("two", "again"):
        assert optimise_on_cluster(_setup(urls[name]), client, in_flight=2) == 4
    got = {name: _trials(url) for name, url in urls.items()}
    got["local"] = local_study
    out = tmp_path / "cli"
    assert main(["tune", str(N30), *TUNE_CLI, "--validation-episodes", "2", "--out", str(out),
                 "--scheduler", cluster.scheduler_address]) == 0
    got["cli"] = _trials(f"sqlite:///{out / 'study.db'}")
    assert len(got["local"]) == 4 and {t[1] for t in got["local"]} == {"COMPLETE"}
    assert len({t[3][0] for t in got["local"]}) > 1  # the objectives follow the policy
    assert got["cli"] == got["local"]
    assert got["two"] == got["again"]
    assert got["two"][:2] == got["local"][:2]  # the start-up draws
    assert got["two"] != got["local"]
    assert (out / "validation.csv").is_file()


@pytest.fixture(scope="module")
def postgres() -> Iterator[str]:
    """A PostgreSQL server of its own (initdb in a temporary folder, trust on 127.0.0.1), where
    one is installed with psycopg; else the test is skipped."""
    initdb, pg_ctl = shutil.which("initdb"), shutil.which("pg_ctl")
    if not (initdb and pg_ctl) or importlib.util.find_spec("psycopg") is None:
        pytest.skip("no PostgreSQL server (initdb, pg_ctl) or no psycopg here")
    as_user: list[str] = []
    data = Path(tempfile.mkdtemp(prefix="cosim-pg-"))
    if os.geteuid() == 0:  # the server refuses to run as root
        as_user = ["runuser", "-u", "postgres", "--"]
        shutil.chown(data, "postgres")
    with socket.socket() as free:
        free.bind(("127.0.0.1", 0))
        port = free.getsockname()[1]
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    try:
        if subprocess.run([*as_user, initdb, "-D", str(data / "db"), "-A", "trust", "-U",
                           "postgres"], **quiet).returncode != 0:
            pytest.skip("initdb failed here")
        started = subprocess.run([*as_user, pg_ctl, "-D", str(data / "db"), "-w", "-l",
                                  str(data / "log"), "-o", f"-p {port} -k {data} -c "
                                  "listen_addresses=127.0.0.1", "start"], **quiet)
        if started.returncode != 0:
            pytest.skip("the PostgreSQL server did not start here")
        yield f"postgresql://postgres@127.0.0.1:{port}/postgres"
    finally:
        subprocess.run([*as_user, pg_ctl, "-D", str(data / "db"), "-m", "immediate", "-w",
                        "stop"], **quiet)
        shutil.rmtree(data, ignore_errors=True)


def test_tune_on_the_cluster_with_a_postgres_storage(cluster, postgres, local_study, tmp_path):
    """`--storage postgresql://...` (psycopg, the postgres extra) and `--scheduler`: the study
    of a local worker on SQLite, trial for trial."""
    assert main(["tune", str(N30), *TUNE_CLI, "--validation-episodes", "0", "--storage",
                 postgres, "--out", str(tmp_path / "pg"), "--scheduler",
                 cluster.scheduler_address]) == 0
    assert _trials(driver_url(postgres)) == local_study


def test_scheduler_address_is_checked_before_anything_runs(tmp_path, capsys):
    for cmd in (["run", str(N30), "--out", str(tmp_path / "r")],
                ["tune", str(N30), "--out", str(tmp_path / "t"), *TUNE],
                ["sweep", str(ROOT / "sweeps" / "table2.yaml"), "--out", str(tmp_path / "s")]):
        assert main([*cmd, "--scheduler", "10.0.0.5"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1, err
        assert "--scheduler: '10.0.0.5' is not a scheduler address" in err
    assert not any(tmp_path.iterdir())
    assert check_address("10.0.0.5:8786") == "tcp://10.0.0.5:8786"
    assert check_address("tls://[::1]:8786") == "tls://[::1]:8786"
    for bad in ("tcp://host", "http://host:8786", "host:99999", "a b:1"):
        with pytest.raises(ClusterError):
            check_address(bad)


def test_unreachable_scheduler_is_one_line_naming_it(tmp_path, capsys):
    with socket.socket() as held:  # bound, never listening: the port refuses connections
        held.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{held.getsockname()[1]}"
        for cmd in (["run", str(N30), *SMALL, "--out", str(tmp_path / "r")],
                    ["tune", str(N30), *TUNE, "--out", str(tmp_path / "t")]):
            assert main([*cmd, "--scheduler", address, "--timeout", "1"]) == 2
            err = capsys.readouterr().err
            assert err.count("\n") == 1, err
            assert f"--scheduler: cannot reach {address}" in err
    assert not (tmp_path / "r").exists() and not (tmp_path / "t").exists()


def test_scheduler_without_workers_is_one_line():
    from distributed import LocalCluster

    with LocalCluster(n_workers=0, processes=True, dashboard_address=":0") as empty:
        with pytest.raises(ClusterError, match="has no workers after 0.5 s"):
            with connected(empty.scheduler_address, timeout_s=0.5):
                pass
