"""Running a sweep's missing trainings and tasks on Dask distributed.

The cluster is either an embedded :class:`distributed.LocalCluster` (``workers`` single-threaded
worker processes, by default one per core) or an existing one reached at a scheduler address
(started with ``dask scheduler`` and ``dask worker``). Every missing task is submitted at once
(trainings first, with a higher priority; the tasks of a learned policy take its training's
future as an argument, so Dask runs them once it is done); as each completes, its result comes
back to this process and goes into the store, so an interrupted sweep resumes where it stopped.
Workers need cosim importable, nothing else: they never touch the output directory (a
training's Optuna study is a SQLite file under it when the worker shares the file system, as a
local cluster does, else in the worker's temporary folder).
"""

from __future__ import annotations

import logging
import os
import shutil
import socket
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
import yaml
from tqdm import tqdm

from cosim.atomic import atomic_path
from cosim.deployment import PlacementError
from cosim.engine import DEFAULT_BATCH, simulate
from cosim.scenario import Scenario, ScenarioError, SchemeSpec
from cosim.sweep.plan import Plan, Task, Training
from cosim.sweep.store import Store, StoreMismatch, encode_result
from cosim.sweep.table import results_table, write_table


class SweepError(ValueError):
    """The sweep cannot run as asked (cluster unreachable, store of another spec, ...)."""


@dataclass
class SweepOutcome:
    """What one ``cosim sweep`` did: tasks and trainings computed now or found in the store."""

    directory: Path
    table: pd.DataFrame
    tasks: int
    computed: int
    trainings: int
    trained: int
    dashboard: str | None
    seconds: float


# ---- what runs on a worker ------------------------------------------------------------------
def _worker_name() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return f"{socket.gethostname()}:{os.getpid()}"


@dataclass(frozen=True)
class _Failed:
    """What a task returns when its point cannot be simulated (a density that cannot be
    placed): the client reports it as the spec's error."""

    message: str


def run_task(scenario: Scenario, scheme: str, policy: dict[str, Any] | None, base: str | None,
             first: int, n: int) -> tuple[bytes, float, str] | _Failed:
    """Simulate episodes ``first .. first + n - 1`` of one row on a worker: the encoded batch
    result, its wall time and the worker's name. ``policy`` ({k, eta0}, learned) turns
    ``scheme`` into the CICA scheme ``base`` with those parameters."""
    start = time.perf_counter()
    if policy is not None and "failed" in policy:  # its training could not place a deployment
        return _Failed(policy["failed"])
    if policy is not None:
        b = scenario.scheme(base or "cica")
        spec: str | SchemeSpec = SchemeSpec(scheme, "cica", {**dict(b.params), "k": policy["k"],
                                                             "eta0": policy["eta0"]})
    else:
        spec = scheme
    try:
        res = simulate(scenario, spec, episodes=n, seed=scenario.seed, first_episode=first,
                       batch_size=min(n, DEFAULT_BATCH))
    except PlacementError as exc:  # the spec's fault: a value, not a worker traceback
        return _Failed(str(exc))
    return encode_result(res), time.perf_counter() - start, _worker_name()


def run_training(training: Training, study_file: str) -> dict[str, Any]:
    """Learn one policy's (k, eta0) with :mod:`cosim.tuning` (the paper's MOTPE study and its
    selection rule) on a worker; the study is a SQLite file, so a re-run resumes it."""
    import optuna

    from cosim.tuning.report import pareto_front, select_lowest_p99
    from cosim.tuning.study import TuneSetup, count_trials, open_study, run_worker

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    path = Path(study_file)
    if not path.parent.is_dir():  # a worker on another machine: its own temporary folder
        path = Path(tempfile.gettempdir()) / "cosim-sweep-studies" / path.name
        path.parent.mkdir(parents=True, exist_ok=True)
    p = training.policy
    setup = TuneSetup(scenario=training.scenario, scheme=p.scheme, trials=p.trials,
                      episodes=p.episodes, train_seed=training.train_seed, k_range=p.k_range,
                      eta0_range=p.eta0_range, startup_trials=p.startup_trials,
                      ei_candidates=p.ei_candidates, storage_url=f"sqlite:///{path.resolve()}",
                      study_name=training.key.replace("@", "-"), sampler_seed=p.sampler_seed)
    start = time.perf_counter()
    try:
        run_worker(setup)
    except PlacementError as exc:
        return {"failed": str(exc)}
    study = open_study(setup, create=False)
    chosen = select_lowest_p99(pareto_front(study))
    return {"k": float(chosen.params["k"]), "eta0": float(chosen.params["eta0"]),
            "trial": chosen.number, "training_p99": float(chosen.user_attrs["p99"]),
            "f1": float(chosen.values[0]), "f2": float(chosen.values[1]),
            "trials": count_trials(study)[0], "seconds": time.perf_counter() - start,
            "worker": _worker_name(), "train_seed": training.train_seed}


# ---- the client side ------------------------------------------------------------------------
def _client(workers: int | None, scheduler: str | None, timeout_s: float):
    """A Dask client on the requested cluster (and the cluster, if embedded)."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        if "://" not in scheduler and ":" not in scheduler:
            raise SweepError(f"--scheduler: {scheduler!r} is not an address (e.g. "
                             "tcp://10.0.0.5:8786)")
        try:
            return Client(scheduler, timeout=f"{timeout_s}s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
            raise SweepError(f"--scheduler: cannot reach {scheduler}: {first}") from None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=logging.ERROR)
    return Client(cluster), cluster


def dashboard_of(client: Any) -> str | None:
    """The dashboard address of the client's scheduler, when it serves one."""
    try:
        if "dashboard" not in client.scheduler_info().get("services", {}):
            return None
        return str(client.dashboard_link)
    except Exception:  # noqa: BLE001 - a dashboard is a nicety
        return None


def _write_spec(directory: Path, plan: Plan) -> None:
    with atomic_path(directory / "spec.yaml") as tmp:
        tmp.write_text(yaml.safe_dump(plan.spec.resolved, sort_keys=False))


def _placement_error(plan: Plan, task: Task | None, training: Training | None,
                     message: str) -> ScenarioError:
    where = (f"training of policy {training.key}" if training is not None else
             ", ".join(f"{k}={v}" for k, v in plan.points[task.point].coords.items()))
    return ScenarioError(plan.spec.path, "deployment.subnetworks", f"{message} ({where})")


def run_sweep(plan: Plan, directory: Path, workers: int | None = None,
              scheduler: str | None = None, timeout_s: float = 10.0, progress: bool = True,
              log: Callable[[str], None] = print) -> SweepOutcome:
    """Compute what the store under ``directory`` lacks of ``plan``, persisting each training
    and task as it completes, then write ``results.parquet``, ``results.csv`` and
    ``spec.yaml``. Raises :class:`SweepError` for a store of another spec or an unreachable
    scheduler (a directory this call created is removed again); a failing task raises its
    exception, and the tasks finished before it stay stored."""
    start = time.perf_counter()
    directory = Path(directory)
    created = not directory.exists()
    try:
        store = Store.open(directory, plan.sha, plan.spec.resolved)
    except StoreMismatch as exc:
        raise SweepError(f"--out: {exc}") from None
    try:
        _write_spec(directory, plan)
        done = store.done_tasks()
        trained = store.trainings()
        todo_tr = [t for k, t in plan.trainings.items() if k not in trained]
        todo = [t for t in plan.tasks if t.key not in done]
        n_tr = n_tasks = 0
        dashboard = None
        if todo or todo_tr:
            try:
                client, cluster = _client(workers, scheduler, timeout_s)
            except SweepError:
                if created:
                    store.close()
                    shutil.rmtree(directory, ignore_errors=True)
                raise
            try:
                dashboard = dashboard_of(client)
                nw = len(client.scheduler_info().get("workers", {}))
                log(f"sweep {plan.spec.name}: {len(plan.rows)} rows, {len(plan.tasks)} tasks "
                    f"({len(plan.tasks) - len(todo)} stored), {len(plan.trainings)} trainings "
                    f"({len(plan.trainings) - len(todo_tr)} stored); {nw} Dask workers at "
                    f"{client.scheduler.address}")
                if dashboard:
                    log(f"dashboard: {dashboard}")
                n_tr, n_tasks = _compute(plan, store, client, todo_tr, todo, trained,
                                         directory, progress)
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
        table = results_table(plan, store)
        write_table(table, directory)
    finally:
        store.close()
    return SweepOutcome(directory, table, len(plan.tasks), n_tasks, len(plan.trainings), n_tr,
                        dashboard, time.perf_counter() - start)


def _compute(plan: Plan, store: Store, client: Any, todo_tr: list[Training], todo: list[Task],
             trained: dict[str, dict[str, Any]], directory: Path,
             progress: bool) -> tuple[int, int]:
    from distributed import as_completed

    studies = directory / "studies"
    studies.mkdir(exist_ok=True)
    owner: dict[str, tuple[Task | None, Training | None]] = {}
    futures = []
    tr_future = {}
    for t in todo_tr:
        f = client.submit(run_training, t, str((studies / f"{t.key.replace('@', '-')}.db")
                                               .resolve()),
                          key=f"train-{plan.sha[:8]}-{t.key}", priority=10, pure=False)
        tr_future[t.key] = f
        owner[f.key] = (None, t)
        futures.append(f)
    for task in todo:
        point = plan.points[task.point]
        pol, base = None, None
        if task.training is not None:
            pol = trained.get(task.training) or tr_future[task.training]
            base = plan.trainings[task.training].policy.scheme
        f = client.submit(run_task, point.scenario, task.scheme, pol, base, task.first, task.n,
                          key=f"task-{plan.sha[:8]}-{task.key}", pure=False)
        owner[f.key] = (task, None)
        futures.append(f)
    total = len(plan.tasks) + len(plan.trainings)
    n_tr = n_tasks = 0
    with tqdm(total=total, initial=total - len(futures), unit="task", desc=plan.spec.name,
              file=sys.stderr, disable=not progress, dynamic_ncols=True) as bar:
        try:
            for fut in as_completed(futures):
                task, training = owner[fut.key]
                result = fut.result() if fut.status == "finished" else None
                failed = (result.message if isinstance(result, _Failed) else
                          result.get("failed") if isinstance(result, dict) else None)
                if fut.status != "finished" or failed is not None:
                    for other in futures:
                        other.cancel()
                    if failed is not None:
                        raise _placement_error(plan, task, training, failed)
                    raise fut.exception()
                if training is not None:
                    store.put_training(training.key, result)
                    n_tr += 1
                else:
                    payload, wall, worker = result
                    store.put_task(task.key, task.point, task.scheme, task.first, task.n, wall,
                                   worker, payload)
                    n_tasks += 1
                fut.release()  # stored: the cluster may forget it
                bar.update(1)
        except (KeyboardInterrupt, SystemExit):  # Ctrl-C, or SIGTERM (cosim.cli)
            stored = len(store.done_tasks())
            print(f"\ncosim: sweep interrupted: {stored} of {len(plan.tasks)} tasks stored; "
                  "run the same command again to resume", file=sys.stderr)
            raise
    return n_tr, n_tasks
