"""``cosim tune``: learn the CICA policy (k, eta0) with multi-objective TPE (paper Algorithm 1).

The study lives in an Optuna storage (default: SQLite file ``runs/tune-<study>/study.db``) and
is named after the scenario, so the same command again resumes it up to ``--trials`` complete
trials; ``--jobs`` worker processes, or commands on several machines sharing ``--storage URL``,
work on one study. At the end (or at once with ``--trials 0``) it prints the Pareto front and
the trial with the lowest training p99 on it (the paper's rule), validates the front, the
paper's policy and fixed power on held-out episodes (``--validation-episodes`` of
``--validation-seed``), chooses (k*, eta0*) from that validation, prints the ``cosim run``
line evaluating them, and writes chosen.yaml, validation.csv, pareto.png and policy.png into
the study's folder.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import signal
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from tqdm import tqdm

from cosim.commands import UsageError
from cosim.commands.common import (
    nonnegative_int,
    placement_errors_as_scenario_errors,
    positive_int,
    scenario_from_args,
)
from cosim.engine import DEFAULT_BATCH
from cosim.tuning import paper_training, training_seed
from cosim.tuning.objectives import DEFAULT_OBJECTIVES, OBJECTIVE_SETS
from cosim.tuning.validation import DEFAULT_EPISODES as VALIDATION_EPISODES

if TYPE_CHECKING:  # optuna and matplotlib load only when `cosim tune` runs
    import optuna

    from cosim.tuning.study import TuneSetup


def add_parser(sub, name: str) -> None:
    paper = paper_training()  # defaults: the paper's training specification (Sec. IV-A3)
    p = sub.add_parser(name, help="learn the CICA policy (k, eta0) with multi-objective TPE",
                       description=__doc__)
    p.add_argument("scenario", help="scenario YAML file (e.g. scenarios/n30.yaml); its "
                   "horizon_steps and deployment.subnetworks are the training J and N")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value, e.g. --set horizon_steps=400 (repeatable)")
    p.add_argument("--trials", type=nonnegative_int, default=paper["trials"],
                   help=f"total complete trials of the study (default {paper['trials']}); "
                   "re-running resumes up to it; 0 only reports")
    p.add_argument("--episodes", type=positive_int, default=paper["episodes_per_trial"],
                   help=f"training episodes per trial (default {paper['episodes_per_trial']})")
    p.add_argument("--startup-trials", type=nonnegative_int, default=paper["startup_trials"],
                   help=f"random start-up trials S (default {paper['startup_trials']})")
    p.add_argument("--ei-candidates", type=positive_int, default=paper["ei_candidates"],
                   help=f"EI candidates C per parameter (default {paper['ei_candidates']})")
    p.add_argument("--k-range", nargs=2, type=float, metavar=("LOW", "HIGH"),
                   default=tuple(paper["k_range"]),
                   help="search range of k (default %(default)s)")
    p.add_argument("--eta0-range", nargs=2, type=float, metavar=("LOW", "HIGH"),
                   default=tuple(paper["eta0_range"]),
                   help="search range of eta0 (default %(default)s)")
    p.add_argument("--train-seed", type=int,
                   help="seed of the training episodes (default: the scenario's seed + 1; "
                   "must differ from the scenario's evaluation seed)")
    p.add_argument("--sampler-seed", type=int,
                   help="seed of the TPE sampler (default: random)")
    p.add_argument("--storage", metavar="URL",
                   help="Optuna storage URL, e.g. postgresql://user@host/db "
                   "(default: sqlite:///runs/tune-<study>/study.db)")
    p.add_argument("--study", metavar="NAME", help="study name (default: the scenario's name)")
    p.add_argument("--out", type=Path,
                   help="the study's folder (default: runs/tune-<study>)")
    p.add_argument("--scheme", default="cica",
                   help="the scenario's CICA scheme to tune (default cica)")
    p.add_argument("--jobs", type=positive_int, default=1,
                   help="worker processes on the study (default 1)")
    p.add_argument("--batch", type=positive_int, default=DEFAULT_BATCH,
                   help=f"episodes advanced together in a trial (default {DEFAULT_BATCH})")
    p.add_argument("--heartbeat", type=positive_int, default=10, metavar="SECONDS",
                   help="trial heartbeat; a silent trial is stale after 3 of them (default 10)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.add_argument("--objectives", choices=list(OBJECTIVE_SETS), default=DEFAULT_OBJECTIVES,
                   help="the two minimised objectives (default paper: f1 = mean, f2 = max of "
                   "the per-plant mean LQR costs; fallen-then-cost: fallen share, mean cost of "
                   "the plants that did not fall; log-cost: mean, max of log10 of the costs); "
                   "part of the study's identity")
    p.add_argument("--validation-episodes", type=nonnegative_int,
                   default=VALIDATION_EPISODES,
                   help="held-out episodes on which the Pareto front, the paper's policy and "
                   f"fixed power are compared and the policy is chosen (default "
                   f"{VALIDATION_EPISODES}; 0: no validation, training's choice stands)")
    p.add_argument("--validation-seed", type=int,
                   help="seed of the validation episodes (default: the scenario's seed + 2; "
                   "must differ from the training and the evaluation seed)")
    p.set_defaults(func=main)


def _check_range(flag: str, lo: float, hi: float) -> tuple[float, float]:
    if not (0 <= lo < hi):
        raise UsageError(f"{flag}: must be LOW HIGH with 0 <= LOW < HIGH, not {lo:g} {hi:g}")
    return float(lo), float(hi)


def setup_from_args(args: argparse.Namespace) -> tuple[TuneSetup, Path]:
    """The validated tuning setup and the study's folder."""
    from cosim.tuning.study import TuneSetup, TuningError, check_storage_url

    scenario = scenario_from_args(args)
    spec = scenario.scheme(args.scheme)
    if spec.kind != "cica":
        raise UsageError(f"--scheme: {args.scheme!r} is a {spec.kind} scheme, not cica")
    seed = training_seed(scenario) if args.train_seed is None else args.train_seed
    if seed < 0:
        raise UsageError(f"--train-seed: must be >= 0, not {seed}")
    if seed == scenario.seed:
        raise UsageError(f"--train-seed: {seed} is the scenario's evaluation seed; training "
                         "must use other deployments")
    k_range = _check_range("--k-range", *args.k_range)
    eta0_range = _check_range("--eta0-range", *args.eta0_range)
    name = args.study or scenario.name
    folder = args.out or Path("runs") / f"tune-{name}"
    if args.storage:
        try:
            check_storage_url(args.storage)
        except TuningError as exc:
            raise UsageError(str(exc)) from None
        url = args.storage
    else:
        url = f"sqlite:///{(folder / 'study.db').resolve()}"
    setup = TuneSetup(scenario=scenario, scheme=args.scheme, trials=args.trials,
                      episodes=args.episodes, train_seed=seed, k_range=k_range,
                      eta0_range=eta0_range, startup_trials=args.startup_trials,
                      ei_candidates=args.ei_candidates, storage_url=url, study_name=name,
                      sampler_seed=args.sampler_seed, batch_size=args.batch,
                      heartbeat_s=args.heartbeat, objectives=args.objectives)
    return setup, folder


def validation_seed_from_args(args: argparse.Namespace, setup: TuneSetup) -> int:
    """The validated ``--validation-seed`` (default: the scenario's seed + 2)."""
    from cosim.tuning.validation import (
        ValidationError,
        check_validation_seed,
        default_validation_seed,
    )

    sc = setup.scenario
    if args.validation_seed is None:
        return default_validation_seed(sc, setup.train_seed)
    try:
        return check_validation_seed(args.validation_seed, sc, setup.train_seed)
    except ValidationError as exc:
        raise UsageError(str(exc)) from None


def _worker_entry(setup: TuneSetup, index: int) -> None:
    """Body of one ``--jobs`` worker process."""
    import optuna

    from cosim.tuning.study import run_worker

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        run_worker(setup, index)
    except KeyboardInterrupt:
        sys.exit(130)


def _postfix(study: optuna.Study) -> str:
    from optuna.trial import TrialState

    done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if not done:
        return ""
    f1 = min(t.values[0] for t in done)
    f2 = min(t.values[1] for t in done)
    recent = [t.user_attrs.get("seconds", 0.0) for t in done[-10:]]
    return f"best f1={f1:.4g} f2={f2:.4g}, {sum(recent) / len(recent):.1f} s/trial"


def _optimise(setup: TuneSetup, study: optuna.Study, jobs: int, show: bool) -> int:
    """Run ``jobs`` workers until the study holds ``setup.trials`` complete trials."""
    from cosim.tuning.study import count_trials, run_worker

    done0, _ = count_trials(study)
    with tqdm(total=setup.trials, initial=min(done0, setup.trials), unit="trial",
              desc=f"tune {setup.study_name}", file=sys.stderr, disable=not show,
              dynamic_ncols=True) as bar:

        def refresh(s: optuna.Study) -> None:
            bar.n = min(count_trials(s)[0], setup.trials)
            bar.set_postfix_str(_postfix(s), refresh=False)
            bar.refresh()

        refresh(study)
        jobs = min(jobs, max(1, setup.trials - done0))  # no idle worker racing for the last
        if jobs == 1:
            run_worker(setup, 0, on_trial=refresh)
            return 0
        ctx = multiprocessing.get_context("spawn")
        procs = [ctx.Process(target=_worker_entry, args=(setup, i), name=f"tune-worker-{i}")
                 for i in range(jobs)]
        for pr in procs:
            pr.start()
        try:
            while any(pr.is_alive() for pr in procs):
                time.sleep(1.0)
                refresh(study)
        except KeyboardInterrupt:
            # Ctrl-C at a terminal reaches the workers too; a `kill -INT` of this process
            # alone does not, so pass it on: each worker marks its running trial FAIL.
            for pr in procs:
                pr.join(timeout=2)
                if pr.is_alive() and pr.pid is not None:
                    os.kill(pr.pid, signal.SIGINT)
            raise
        finally:
            for pr in procs:
                pr.join(timeout=30)
                if pr.is_alive():
                    pr.terminate()
                    pr.join()
        refresh(study)
    bad = [(pr.name, pr.exitcode) for pr in procs if pr.exitcode != 0]
    if bad:
        print(f"cosim: error: tuning worker {bad[0][0]} ended with exit code {bad[0][1]}; "
              "re-run the same command to resume", file=sys.stderr)
        return 1
    return 0


def main(args: argparse.Namespace) -> int:
    import optuna

    from cosim.tuning.study import TuningError, check_placeable, open_storage, open_study

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    setup, folder = setup_from_args(args)
    args.validation_seed = validation_seed_from_args(args, setup)
    if not args.storage and args.trials == 0 and not (folder / "study.db").exists():
        raise UsageError(f"no study {setup.study_name!r} in {folder}; run with --trials N first")
    rc = 0
    try:
        if args.trials > 0:
            with placement_errors_as_scenario_errors(setup.scenario):
                check_placeable(setup)
            folder.mkdir(parents=True, exist_ok=True)
            storage = open_storage(setup.storage_url, setup.heartbeat_s)
            study = open_study(setup, storage)
            rc = _optimise(setup, study, args.jobs, not args.no_progress)
        storage = open_storage(setup.storage_url, setup.heartbeat_s)
        study = open_study(setup, storage, create=False)
    except TuningError as exc:
        raise UsageError(str(exc)) from None
    report(setup, study, folder, args)
    return rc


def report(setup: TuneSetup, study: optuna.Study, folder: Path,
           args: argparse.Namespace) -> None:
    """Print the Pareto front, the validation table, k*, eta0* and the ``cosim run`` line;
    write the files (:func:`cosim.tuning.report.report_study`)."""
    from cosim.tuning.objectives import objective_set
    from cosim.tuning.report import report_study
    from cosim.tuning.study import count_trials

    sc = setup.scenario
    done, running = count_trials(study)
    print(f"study {study.study_name} ({setup.storage_url}): {done} complete trials "
          f"(requested {setup.trials or done}{f', {running} running' if running else ''})")
    print(f"objectives {setup.objectives}: {objective_set(setup.objectives).description}; "
          f"over {setup.episodes} training episodes x {sc.horizon_steps} steps, "
          f"N = {sc.deployment.subnetworks}, training seed {setup.train_seed}")
    report_study(setup, study, folder, args.scenario, args.overrides,
                 paper_training()["trained_cica"], args.validation_episodes,
                 args.validation_seed, jobs=args.jobs)
