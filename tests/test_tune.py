"""``cosim tune``: the study runs, resumes, shares one storage between processes, reports the
lowest-p99 trial of the Pareto front (training's choice; the validated choice is tested in
test_validation.py), and refuses bad input with one line and exit code 2."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np
import optuna
import pytest
import yaml
from optuna.distributions import FloatDistribution
from optuna.trial import TrialState, create_trial

from cosim.cli import main
from cosim.engine import simulate
from cosim.policy import CicaPolicy
from cosim.scenario import load_scenario, with_changes
from cosim.tuning import (
    TuneSetup,
    open_storage,
    open_study,
    pareto_front,
    run_command,
    run_worker,
    select_lowest_p99,
)
from cosim.tuning.report import yaml_float
from cosim.tuning.study import TuningError
from tests.conftest import N30, ROOT

SMALL = ["--set", "deployment.subnetworks=3", "--set", "horizon_steps=40"]
TINY = [*SMALL, "--episodes", "2", "--startup-trials", "2", "--no-progress", "--jobs", "1"]


def _url(tmp_path) -> str:
    return f"sqlite:///{tmp_path / 'study.db'}"


def _study(tmp_path, name: str | None = None) -> optuna.Study:
    """The study ``name`` of the test's storage (default: its only study)."""
    return optuna.load_study(study_name=name, storage=_url(tmp_path))


def _complete(study: optuna.Study) -> list[optuna.trial.FrozenTrial]:
    return study.get_trials(states=(TrialState.COMPLETE,))


def test_study_runs_reports_front_and_writes_files(tmp_path, capsys):
    out = tmp_path / "study"
    code = main(["tune", str(N30), "--trials", "4", "--sampler-seed", "3", "--out", str(out),
                 *TINY])
    assert code == 0
    text = capsys.readouterr().out
    assert "Pareto front" in text and "k* = " in text and "eta0* = " in text
    line = next(s.strip() for s in text.splitlines() if s.strip().startswith("cosim run "))
    chosen = yaml.safe_load((out / "chosen.yaml").read_text())
    assert chosen["cosim_run"] == line and chosen["complete_trials"] == 4
    assert (out / "pareto.png").stat().st_size > 0 and (out / "policy.png").stat().st_size > 0
    study = optuna.load_study(study_name=None, storage=f"sqlite:///{out / 'study.db'}")
    assert study.study_name.startswith("n30-") and len(study.study_name) == len("n30-") + 8
    front = pareto_front(study)
    assert front and chosen["training_choice"]["trial"] == select_lowest_p99(front).number
    assert chosen["trial"] == chosen["validation"]["chosen"]["trial"]  # chosen on validation
    assert {t["trial"] for t in chosen["pareto_front"]} == {t.number for t in front}
    # training seed differs from the evaluation seed of `cosim run`
    assert chosen["training"]["seed"] != load_scenario(N30).seed
    # the objectives are the mean and max of the per-plant mean LQR costs of the trial
    t = study.trials[0]
    sc = load_scenario(N30, overrides=["deployment.subnetworks=3", "horizon_steps=40"])
    spec = sc.scheme("cica")
    spec = type(spec)(spec.name, spec.kind, {**spec.params, **t.params})
    m = simulate(sc, spec, episodes=2, seed=chosen["training"]["seed"]).mean_lqr
    assert t.values == pytest.approx([m.mean(), m.max()])
    assert t.user_attrs["p99"] == pytest.approx(np.percentile(m, 99))
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_rerun_resumes_up_to_the_total(tmp_path, capsys):
    args = ["tune", str(N30), "--storage", _url(tmp_path), "--out", str(tmp_path), *TINY]
    assert main([*args, "--trials", "3"]) == 0
    before = [(t.number, t.params) for t in _complete(_study(tmp_path))]
    assert len(before) == 3
    assert main([*args, "--trials", "5"]) == 0
    after = [(t.number, t.params) for t in _complete(_study(tmp_path))]
    assert len(after) == 5 and after[:3] == before
    assert main([*args, "--trials", "0"]) == 0  # only reports
    assert len(_complete(_study(tmp_path))) == 5
    assert "5 complete trials" in capsys.readouterr().out


def test_two_processes_share_one_storage(tmp_path):
    url = _url(tmp_path)
    base = [sys.executable, "-m", "cosim.cli", "tune", str(N30), "--storage", url,
            "--out", str(tmp_path), *TINY]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    procs = [subprocess.Popen([*base, "--trials", "8", "--sampler-seed", str(i)], cwd=tmp_path,
                              env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for i in range(2)]
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    # --trials is the study's total: two processes asking for 8 complete 8 between them
    first = _complete(_study(tmp_path))
    assert len(first) == 8 and len({t.number for t in first}) == 8
    pids = {str(p.pid) for p in procs}
    assert {t.user_attrs["worker"].rsplit(":", 1)[1] for t in first} <= pids
    # and the same study continued by one command with (up to) two worker processes
    r = subprocess.run([*base, "--trials", "12", "--jobs", "2"],
                       cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    done = _complete(_study(tmp_path))
    assert len(done) == 12
    assert len({t.number for t in done}) == 12
    assert len({(t.params["k"], t.params["eta0"]) for t in done}) == 12
    added = [t for t in done if t.number not in {f.number for f in first}]
    assert len(added) == 4  # exactly the 4 missing trials, by processes of the new command
    assert not {t.user_attrs["worker"].rsplit(":", 1)[1] for t in added} & pids


def _setup(tmp_path, trials: int, heartbeat: int = 1) -> TuneSetup:
    sc = load_scenario(N30, overrides=["deployment.subnetworks=3", "horizon_steps=40"])
    return TuneSetup(scenario=sc, scheme="cica", trials=trials, episodes=2, train_seed=7,
                     ranges={"k": (0.0, 1.0), "eta0": (0.0, 200.0)}, startup_trials=2,
                     ei_candidates=24, storage_url=_url(tmp_path), study_name="s",
                     sampler_seed=1, heartbeat_s=heartbeat)


@pytest.mark.filterwarnings("ignore:Heartbeat of storage is supposed to be used")
def test_killed_trial_goes_stale_and_is_replaced(tmp_path):
    setup = _setup(tmp_path, trials=2)
    study = open_study(setup, open_storage(setup.storage_url, setup.heartbeat_s))
    dead = study.ask()  # a worker that died mid-trial: RUNNING, last heartbeat now
    study._storage.record_heartbeat(dead._trial_id)
    start = time.perf_counter()
    run_worker(setup)
    trials = _study(tmp_path, "s").trials
    assert [t.state for t in trials].count(TrialState.COMPLETE) == 2
    assert trials[dead.number].state == TrialState.FAIL
    assert time.perf_counter() - start < 60


def test_mismatching_study_is_refused(tmp_path):
    setup = _setup(tmp_path, trials=1)
    run_worker(setup)
    other = TuneSetup(**{**setup.__dict__, "episodes": 3})
    with pytest.raises(ValueError, match="different scenario or training setup"):
        open_study(other)


def _trial(number: int, f1: float, f2: float, p99: float) -> optuna.trial.FrozenTrial:
    t = create_trial(values=[f1, f2], params={"k": 0.1 * number + 0.01, "eta0": 10.0 * number},
                     distributions={"k": FloatDistribution(0, 1),
                                    "eta0": FloatDistribution(0, 200)},
                     user_attrs={"p99": p99})
    return t


def test_selection_picks_lowest_p99_on_the_front():
    study = optuna.create_study(directions=["minimize", "minimize"])
    for t in [_trial(0, 5, 50, 40), _trial(1, 6, 30, 25), _trial(2, 9, 20, 19),
              _trial(3, 7, 60, 1)]:  # trial 3 has the lowest p99 but is dominated by 0 and 1
        study.add_trial(t)
    front = pareto_front(study)
    assert [t.number for t in front] == [0, 1, 2]
    assert select_lowest_p99(front).number == 2
    study.add_trial(_trial(4, 8, 25, 19))  # on the front, ties trial 2's p99: earlier wins
    assert select_lowest_p99(pareto_front(study)).number == 2


def test_run_line_round_trips_the_exact_values():
    for v in (0.12, 1e-05, 56.0, 0.9231251323988183, 3e-300):
        assert yaml.safe_load(yaml_float(v)) == v
    line = run_command("scenarios/n30.yaml", ["horizon_steps=40", "schemes.cica.k=0.5"],
                       "cica", CicaPolicy(k=1e-05, eta0=56.25))
    argv = line.split()
    sets = [argv[i + 1] for i, a in enumerate(argv) if a == "--set"]
    assert sets == ["horizon_steps=40", "schemes.cica.k=1.0e-05", "schemes.cica.eta0=56.25"]
    sc = with_changes(load_scenario(N30), sets)
    assert sc.scheme("cica").params["k"] == 1e-05 and sc.scheme("cica").params["eta0"] == 56.25


@pytest.mark.parametrize("extra, needle", [
    (["--storage", "foo://host/db"], "unknown storage scheme 'foo'"),
    (["--storage", "study.db"], "is not a URL"),
    (["--trials", "-3"], "--trials: must be >= 0"),
    (["--train-seed", "2024"], "evaluation seed"),
    (["--k-range", "1", "0"], "--k-range"),
    (["--scheme", "fixed"], "no tunable policy"),
    (["--trials", "0"], "run with --trials N first"),
])
def test_bad_arguments_give_one_line_and_exit_2(tmp_path, capsys, extra, needle):
    code = main(["tune", str(N30), "--out", str(tmp_path / "s"), *TINY, *extra])
    err = capsys.readouterr().err
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "s").exists()


def test_scenario_without_cica_gives_one_line_and_exit_2(tmp_path, capsys):
    data = yaml.safe_load(N30.read_text())
    del data["schemes"]["cica"]
    path = tmp_path / "nocica.yaml"
    path.write_text(yaml.safe_dump(data))
    code = main(["tune", str(path), "--out", str(tmp_path / "s"), *TINY])
    err = capsys.readouterr().err
    assert code == 2 and "no scheme 'cica'" in err and len(err.strip().splitlines()) == 1


def test_study_from_before_a_new_default_option_still_resumes(tmp_path):
    # a study made before channel.doppler_hz existed resumes at its default (0) ...
    setup = _setup(tmp_path, trials=1)
    study = open_study(setup)
    old = setup.identity()
    del old["scenario"]["channel"]["doppler_hz"]
    study.set_user_attr("cosim_setup", old)
    study.set_user_attr("cosim_setup_sha256", "sha-of-an-older-cosim")
    assert open_study(setup).study_name == study.study_name
    # ... but not once the new option is set to anything else
    moved = TuneSetup(**{**setup.__dict__, "scenario": with_changes(
        setup.scenario, ["channel.fading_model=ar1", "channel.doppler_hz=60"])})
    with pytest.raises(TuningError, match="different scenario"):
        open_study(moved)


@pytest.mark.filterwarnings("ignore:Heartbeat of storage is supposed to be used")
def test_a_killed_workers_running_trial_is_failed_by_its_parent(tmp_path):
    """A worker SIGKILLed after the stop grace (a loaded machine) cannot end its trial; the
    parent marks the RUNNING trials that worker named itself in FAIL, and only those."""
    from cosim.tuning.study import fail_running_trials_of, worker_name

    setup = _setup(tmp_path, trials=3)
    study = open_study(setup, open_storage(setup.storage_url, setup.heartbeat_s))
    mine, other = study.ask(), study.ask()
    mine.set_user_attr("worker", worker_name(4242))
    other.set_user_attr("worker", worker_name(4343))  # another live worker's trial
    assert fail_running_trials_of(setup, {worker_name(4242)}) == 1
    states = {t.number: t.state for t in _study(tmp_path, "s").trials}
    assert states == {mine.number: TrialState.FAIL, other.number: TrialState.RUNNING}
    assert fail_running_trials_of(setup, {worker_name(4242)}) == 0
