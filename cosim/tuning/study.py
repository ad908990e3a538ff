"""The tuning study: setup, storage, objective and the worker loop (paper Algorithm 1).

The search (paper Sec. III-B, IV-A3): Optuna's ``TPESampler`` on a study
with two minimised objectives is MOTPE (Ozaki et al. 2022, the paper's [Ozaki2022]); for
multi-objective studies it samples every parameter independently, as Algorithm 1 does. Its
``n_startup_trials`` is the paper's S and ``n_ei_candidates`` its C. A trial draws the scheme's
typed policy ([`cosim.policy`][cosim.policy]; for CICA k from K = (0, 1) and eta0 from
Lambda = (0, 200), the paper's ranges, unless ``ranges`` narrows them), simulates the
trial's training episodes with it and returns (paper Sec. III-B: problem (10) with the
objectives of eq. (11))

    f1 = mean of the per-plant mean LQR costs  eta_bar_n = (1/J) sum_t eta_n(t),
    f2 = max of them,

pooled over all plants of all training episodes (the default ``objectives="paper"``; the
other choices are in [`cosim.tuning.objectives`][cosim.tuning.objectives]); the 99th percentile of
the same values is recorded as the trial's user attribute ``p99`` (the paper's selection criterion)
and the share of plants that fell (mean LQR cost above ``metrics.fallen_cost``) as ``fallen``.

Training deployments: every trial simulates episodes 0 .. E-1 of the *training seed*, the same
episodes for every trial (common random numbers make trials comparable). The training seed
defaults to the scenario's evaluation seed + 1 and must differ from it, so the deployments,
channels and noises of training never coincide with those ``cosim run`` evaluates on.

Exactly ``trials`` complete trials: the storage (an SQLAlchemy URL; by default SQLite) keeps
Optuna's heartbeat, so a worker killed mid-trial leaves a RUNNING trial that later workers
mark FAIL once its heartbeat is older than the grace period. A worker only starts a trial while
complete + live running trials < total, and a trial that nevertheless finds ``total`` complete
or running trials with smaller numbers (two workers asked at the same instant) is pruned at
once, before it samples anything. So several processes, on one machine or many, end with
exactly ``total`` complete trials, none lost and none duplicated.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import socket
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from time import perf_counter
from typing import Any

import numpy as np
import optuna
from optuna.exceptions import ExperimentalWarning
from optuna.storages import RDBStorage
from optuna.trial import FrozenTrial, TrialState

from cosim import stopping
from cosim.deployment import place
from cosim.engine import DEFAULT_BATCH, simulate
from cosim.errors import UsageError
from cosim.policy import Policy, policy_for
from cosim.rng import Stream, generator
from cosim.scenario import Scenario
from cosim.tuning import paper_training, training_seed  # noqa: F401 - re-exported
from cosim.tuning.objectives import (
    DEFAULT_OBJECTIVES,
    OBJECTIVES_ATTR,
    fallen_share,
    objective_values,
)

RDB_DIALECTS = ("sqlite", "postgresql", "mysql", "mariadb", "oracle", "mssql")
"""URL schemes (before an optional ``+driver``) that Optuna's RDBStorage accepts."""

OPEN_ATTEMPTS = 6
"""Attempts at opening a storage whose tables another process may be creating right now."""

POLL_S = 0.5
"""How often an idle worker looks again at the storage (it waits for others' trials)."""

SETUP_ATTR = "cosim_setup"
SETUP_SHA_ATTR = "cosim_setup_sha256"


class TuningError(UsageError):
    """A tuning request that cannot be served (bad storage, mismatching study, ...)."""


@dataclass(frozen=True)
class TuneSetup:
    """Everything one tuning worker needs; picklable, so it crosses process boundaries.
    ``ranges`` maps each parameter of the scheme's policy to its search interval (missing
    ones: the policy's declared space)."""

    scenario: Scenario
    scheme: str
    trials: int
    episodes: int
    train_seed: int
    startup_trials: int
    ei_candidates: int
    storage_url: str
    study_name: str
    ranges: dict[str, tuple[float, float]] = field(default_factory=dict)
    sampler_seed: int | None = None
    batch_size: int = DEFAULT_BATCH
    heartbeat_s: int = 10
    objectives: str = DEFAULT_OBJECTIVES

    def __post_init__(self) -> None:
        space = self.policy_type.space()
        unknown = sorted(set(self.ranges) - set(space))
        if unknown:
            raise TuningError(f"{self.scheme} has no parameter {unknown[0]!r} to tune "
                              f"(tunable: {', '.join(space)})")
        # as given (a study's identity records them as they were given), defaults filled in
        full = {n: tuple(self.ranges.get(n, rng)) for n, rng in space.items()}
        object.__setattr__(self, "ranges", full)

    @property
    def policy_type(self) -> type[Policy]:
        """The typed policy of the tuned scheme ([`cosim.policy`][cosim.policy])."""
        spec = self.scenario.scheme(self.scheme)
        return policy_for(spec.kind, spec.params)

    def identity(self) -> dict[str, Any]:
        """What makes two studies comparable: the scenario (less the tuned parameters and the
        evaluation episode count and seed), the training episodes, seed and search ranges
        (``<name>_range`` per parameter: ``k_range``, ``eta0_range`` for CICA).
        The objectives are part of a study's identity too, but kept in their own user
        attribute ([`OBJECTIVES_ATTR`][cosim.tuning.objectives.OBJECTIVES_ATTR]), so that the
        identity and SHA-256 of studies made before ``--objectives`` existed stay what they were."""
        sc = self.scenario.model_dict()
        for key in ("episodes", "seed"):
            sc.pop(key)
        params = dict(sc["schemes"][self.scheme])
        for key in self.policy_type.names():
            params.pop(key, None)
        sc["schemes"] = {self.scheme: params}
        return {
            "scenario": sc,
            "scheme": self.scheme,
            "episodes_per_trial": self.episodes,
            "train_seed": self.train_seed,
            **{f"{name}_range": list(rng) for name, rng in self.ranges.items()},
        }

    def identity_sha(self) -> str:
        text = json.dumps(self.identity(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()


@dataclass(frozen=True)
class TrialOutcome:
    """The two objectives of one policy, the p99 and fallen share beside them, and the time
    it took."""

    f1: float
    f2: float
    p99: float
    seconds: float
    fallen: float = float("nan")


def check_storage_url(url: str) -> str:
    """The dialect of an Optuna RDB storage URL; [`TuningError`][cosim.tuning.study.TuningError] if
    it is not one."""
    if "://" not in url:
        raise TuningError(f"--storage: {url!r} is not a URL (e.g. sqlite:///study.db, "
                          "postgresql://user@host/db)")
    dialect = url.split("://", 1)[0].split("+", 1)[0].lower()
    if dialect not in RDB_DIALECTS:
        raise TuningError(f"--storage: unknown storage scheme {dialect!r} "
                          f"(known: {', '.join(RDB_DIALECTS)})")
    return dialect


MACHINE_FAULTS = ("disk is full", "disk I/O error", "readonly database", "read-only file system",
                  "No space left", "Permission denied")
"""Words of a storage error that is a fault of the machine (exit code 74), not of the URL."""


def studies_in_sqlite(path: Path) -> list[str]:
    """The study names in the Optuna SQLite file ``path`` (read-only; ``[]`` if there is no
    such file or it is not an Optuna database)."""
    import sqlite3

    if not Path(path).is_file():
        return []
    try:
        con = sqlite3.connect(f"file:{Path(path).resolve()}?mode=ro", uri=True, timeout=5)
        try:
            return [r[0] for r in con.execute("SELECT study_name FROM studies")]
        finally:
            con.close()
    except sqlite3.Error:
        return []


def driver_url(url: str) -> str:
    """``url`` as SQLAlchemy opens it: a ``postgresql://`` URL without a driver gets psycopg 3
    (``postgresql+psycopg://``, installed by the ``postgres`` extra) unless psycopg2 is there
    (SQLAlchemy's default driver for it); any other URL as it is."""
    import importlib.util

    scheme, rest = url.split("://", 1)
    if scheme.lower() != "postgresql" or importlib.util.find_spec("psycopg2") is not None:
        return url
    return f"postgresql+psycopg://{rest}" if importlib.util.find_spec("psycopg") else url


def open_storage(url: str, heartbeat_s: int) -> RDBStorage:
    """Optuna's RDB storage at ``url`` with a heartbeat every ``heartbeat_s`` seconds and a
    grace period of three heartbeats (after which a silent RUNNING trial is stale)."""
    from sqlalchemy.exc import SQLAlchemyError

    dialect = check_storage_url(url)
    engine_kwargs = {"connect_args": {"timeout": 60}} if dialect == "sqlite" else {}
    for attempt in range(OPEN_ATTEMPTS):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExperimentalWarning)  # the heartbeat's warning
            try:
                return RDBStorage(driver_url(url), engine_kwargs=engine_kwargs,
                                  heartbeat_interval=heartbeat_s, grace_period=3 * heartbeat_s)
            except SQLAlchemyError as exc:
                # Two processes creating the tables of a new database at once: one of them
                # fails ("table ... already exists"); its next attempt finds them made.
                error: Exception = exc
                time.sleep(0.2 * (attempt + 1))
            except ModuleNotFoundError as exc:  # the database's driver
                hint = " (install it with: pip install 'cosim[postgres]')" \
                    if dialect == "postgresql" else ""
                raise TuningError(f"--storage: cannot open {url}: no driver: {exc}{hint}") \
                    from None
            except Exception as exc:  # a bad path, ...
                error = exc
                break
    first = (str(error).strip().splitlines() or [type(error).__name__])[0]
    if any(m in first for m in MACHINE_FAULTS):  # the disk, not the URL, is at fault
        from cosim.errors import MachineError

        raise MachineError(f"--storage: cannot open {url}: {first}") from None
    raise TuningError(f"--storage: cannot open {url}: {first}") from None


def make_sampler(setup: TuneSetup, seed: int | None) -> optuna.samplers.TPESampler:
    """MOTPE with the paper's S start-up trials and C EI candidates (Algorithm 1)."""
    return optuna.samplers.TPESampler(n_startup_trials=setup.startup_trials,
                                      n_ei_candidates=setup.ei_candidates, seed=seed)


def open_study(setup: TuneSetup, storage: RDBStorage | None = None, create: bool = True,
               sampler_seed: int | None = None) -> optuna.Study:
    """Create the study (two minimised objectives) or resume it; refuse a study of the same
    name that was made for another scenario or training setup."""
    storage = storage or open_storage(setup.storage_url, setup.heartbeat_s)
    sampler = make_sampler(setup, sampler_seed)
    if create:
        study = optuna.create_study(storage=storage, study_name=setup.study_name,
                                    directions=["minimize", "minimize"], sampler=sampler,
                                    load_if_exists=True)
    else:
        try:
            study = optuna.load_study(study_name=setup.study_name, storage=storage,
                                      sampler=sampler)
        except KeyError:
            raise TuningError(f"no study {setup.study_name!r} in {setup.storage_url}; "
                              "run with --trials N first") from None
    if len(study.directions) != 2:
        raise TuningError(f"study {setup.study_name!r} in {setup.storage_url} is not a "
                          "two-objective study")
    sha = setup.identity_sha()
    stored = study.user_attrs.get(SETUP_SHA_ATTR)
    # A study made before --objectives existed (no attribute) was made with the paper's.
    made_with = study.user_attrs.get(OBJECTIVES_ATTR,
                                     None if stored is None else DEFAULT_OBJECTIVES)
    if made_with is not None and made_with != setup.objectives:
        raise TuningError(f"study {setup.study_name!r} in {setup.storage_url} was made with "
                          f"--objectives {made_with}, not {setup.objectives}; give --study NAME "
                          "for a new one")
    if stored is None and create:
        study.set_user_attr(SETUP_ATTR, setup.identity())
        study.set_user_attr(SETUP_SHA_ATTR, sha)
    if OBJECTIVES_ATTR not in study.user_attrs and create:
        study.set_user_attr(OBJECTIVES_ATTR, setup.objectives)
    elif stored != sha and not same_setup(study.user_attrs.get(SETUP_ATTR), setup.identity()):
        raise TuningError(f"study {setup.study_name!r} in {setup.storage_url} was made for a "
                          "different scenario or training setup; give --study NAME for a new one")
    return study


def same_setup(stored: Any, current: Any, path: tuple[str, ...] = ()) -> bool:
    """Whether a study made for ``stored`` (its identity) may continue with ``current``.

    Equal values everywhere, except that a scenario key that did not exist when the study
    was made (a newer cosim) is accepted at its schema default: the model it describes is
    the one the study was made with.
    """
    if isinstance(stored, dict) and isinstance(current, dict):
        for key in set(stored) | set(current):
            if key not in current:
                return False
            if key not in stored:
                if not _is_schema_default((*path, key), current[key]):
                    return False
            elif not same_setup(stored[key], current[key], (*path, key)):
                return False
        return True
    return stored == current


def _is_schema_default(path: tuple[str, ...], value: Any) -> bool:
    from cosim.scenario import _SECTIONS, _plain

    if len(path) != 3 or path[0] != "scenario" or path[1] not in _SECTIONS:
        return False
    fields = {f.name: f for f in dataclasses.fields(_SECTIONS[path[1]])}
    f = fields.get(path[2])
    return f is not None and f.default is not dataclasses.MISSING and _plain(f.default) == value


def check_placeable(setup: TuneSetup) -> None:
    """Place every training deployment once (cheap) so a hopeless density fails up front
    ([`PlacementError`][cosim.deployment.PlacementError]) rather than inside every trial."""
    for ep in range(setup.episodes):
        place(setup.scenario.deployment, generator(setup.train_seed, ep, Stream.DEPLOYMENT))


def evaluate_policy(scenario: Scenario, scheme: str, policy: Policy, episodes: int,
                    seed: int, batch_size: int = DEFAULT_BATCH,
                    objectives: str = DEFAULT_OBJECTIVES) -> TrialOutcome:
    """Simulate the scheme with ``policy`` on episodes 0 .. episodes-1 of ``seed``: the
    objectives f1, f2 of ``objectives`` ([`cosim.tuning.objectives`][cosim.tuning.objectives]), the
    p99 and the fallen share."""
    spec = policy.apply(scenario.scheme(scheme))
    start = perf_counter()
    res = simulate(scenario, spec, episodes=episodes, seed=seed, batch_size=batch_size)
    m = res.mean_lqr.ravel()
    fallen_cost = scenario.metrics.fallen_cost
    f1, f2 = objective_values(objectives, m, fallen_cost)
    return TrialOutcome(f1=f1, f2=f2, p99=float(np.percentile(m, 99)),
                        seconds=perf_counter() - start, fallen=fallen_share(m, fallen_cost))


def worker_name(pid: int) -> str:
    """How a worker process names itself in its trials (user attribute ``worker``)."""
    return f"{socket.gethostname()}:{pid}"


def fail_running_trials_of(setup: TuneSetup, workers: set[str]) -> int:
    """Mark FAIL the RUNNING trials of the named workers (processes that had to be killed
    before they could end their trials themselves), so that a resumption does not wait for
    their heartbeats to go stale; returns how many."""
    study = open_study(setup, create=False)
    storage = study._storage  # the study's own storage object (Optuna's BaseStorage API)
    stuck = [t for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
             if t.user_attrs.get("worker") in workers]
    for t in stuck:
        storage.set_trial_state_values(t._trial_id, TrialState.FAIL)
    return len(stuck)


def count_trials(study: optuna.Study) -> tuple[int, int]:
    """(complete, running) trials of the study."""
    trials = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.RUNNING))
    done = sum(t.state == TrialState.COMPLETE for t in trials)
    return done, len(trials) - done


def _ahead(trials: list[FrozenTrial], number: int) -> int:
    return sum(t.number < number for t in trials)


class Objective:
    """Optuna objective of one worker: one policy -> (f1, f2) of the setup's objectives;
    p99 and fallen share as user attributes. Called inside
    [`run_worker`][cosim.tuning.study.run_worker], which holds a stop: its simulation is the one
    place inside the trial where a stop may land (the trial ends and Optuna marks it FAIL), so no
    storage write of the trial (its user attributes, its suggested parameters) is cut short, which
    could leave it RUNNING."""

    def __init__(self, setup: TuneSetup) -> None:
        self.setup = setup
        self.worker = worker_name(os.getpid())

    def __call__(self, trial: optuna.Trial) -> tuple[float, float]:
        stopping.checkpoint()  # a stop kept during Optuna's asking: now inside the trial
        return self._evaluate(trial)

    def _simulate(self, policy: Policy) -> TrialOutcome:
        """The trial's simulation, where a stop may land."""
        s = self.setup
        with stopping.allowed():
            return evaluate_policy(s.scenario, s.scheme, policy, s.episodes, s.train_seed,
                                   s.batch_size, s.objectives)

    def _evaluate(self, trial: optuna.Trial) -> tuple[float, float]:
        s = self.setup
        others = trial.study.get_trials(deepcopy=False,
                                        states=(TrialState.COMPLETE, TrialState.RUNNING))
        if _ahead(others, trial.number) >= s.trials:
            trial.set_user_attr("surplus", True)
            raise optuna.TrialPruned(f"{s.trials} trials are already complete or running")
        # whose trial this is, before the work: a worker killed in it can be named
        # (fail_running_trials_of)
        trial.set_user_attr("worker", self.worker)
        # in the order of the policy's parameters; an open end (K = (0, 1): CICA needs k > 0)
        # drawn exactly is moved to the next double (Param.usable)
        policy = s.policy_type.suggest(trial, s.ranges)
        out = self._simulate(policy)
        trial.set_user_attr("p99", out.p99)
        trial.set_user_attr("fallen", out.fallen)
        trial.set_user_attr("seconds", out.seconds)
        if not (math.isfinite(out.f1) and math.isfinite(out.f2)):
            raise RuntimeError(f"non-finite objectives f1={out.f1}, f2={out.f2}")
        return out.f1, out.f2


def worker_seed(sampler_seed: int | None, trials_before: int, worker: int) -> int | None:
    """A sampler seed distinct per worker and per resumption (same seed -> same start-up
    draws, which would repeat earlier trials); ``None`` keeps Optuna's random seeding."""
    if sampler_seed is None:
        return None
    ss = np.random.SeedSequence([sampler_seed, trials_before, worker])
    return int(ss.generate_state(1)[0])


def run_worker(setup: TuneSetup, worker: int = 0,
               on_trial: Callable[[optuna.Study], None] | None = None) -> int:
    """Run trials until the study holds ``setup.trials`` complete ones (several workers may share
    a storage); how many this one completed. A stop is held except in a trial's simulation."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)  # (a worker process starts at INFO)
    with stopping.held():
        return _work(setup, worker, on_trial)


def _work(setup: TuneSetup, worker: int,
          on_trial: Callable[[optuna.Study], None] | None) -> int:
    """The worker loop of [`run_worker`][cosim.tuning.study.run_worker]: open the study, then trials
    until it is complete."""
    storage = open_storage(setup.storage_url, setup.heartbeat_s)
    probe = open_study(setup, storage)
    seed = worker_seed(setup.sampler_seed, len(probe.get_trials(deepcopy=False)), worker)
    study = open_study(setup, storage, sampler_seed=seed)
    objective = Objective(setup)
    while True:
        stopping.checkpoint()  # a stop kept in the storage work of the last round
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExperimentalWarning)
            optuna.storages.fail_stale_trials(study)
        done, running = count_trials(study)
        if done >= setup.trials:
            return sum(t.user_attrs.get("worker") == objective.worker
                       for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
        if done + running >= setup.trials:  # others' trials may still finish (or go stale)
            time.sleep(POLL_S)
            continue
        study.optimize(objective, n_trials=1, catch=(), gc_after_trial=False)
        if on_trial is not None:
            on_trial(study)
