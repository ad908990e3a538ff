"""Held-out validation chooses the policy, the objectives (paper, fallen-then-cost,
log-cost) are what their docstrings say, saturation is warned about, chosen.yaml holds no
absolute path, a study refuses other objectives, and ``cosim tune-report`` compares studies."""

from __future__ import annotations

import csv
import math
import os
import shutil
import sqlite3

import numpy as np
import optuna
import pytest
import yaml
from optuna.distributions import FloatDistribution
from optuna.trial import create_trial

from cosim.cli import main
from cosim.engine import simulate
from cosim.policy import CicaPolicy
from cosim.scenario import load_scenario
from cosim.tuning import TuneSetup, open_study
from cosim.tuning.compare import CompareError, StudyChoice, compare_rows, unseen_rows
from cosim.tuning.objectives import (
    OBJECTIVES_ATTR,
    SATURATION_SHARE,
    objective_values,
    saturation,
)
from cosim.tuning.report import build_report, portable_url, write_report
from cosim.tuning.study import TuningError
from cosim.tuning.validation import (
    FIXED,
    PAPER,
    Candidate,
    ValidationError,
    ValidationRow,
    check_validation_seed,
    default_validation_seed,
    select_on_validation,
)
from tests.conftest import N30

SMALL = ["--set", "deployment.subnetworks=3", "--set", "horizon_steps=40"]
TINY = [*SMALL, "--episodes", "2", "--startup-trials", "2", "--no-progress", "--jobs", "1",
        "--validation-episodes", "2"]
PAPER_POLICY = {"k": 0.12, "eta0": 56}


def _scenario():
    return load_scenario(N30, overrides=["deployment.subnetworks=3", "horizon_steps=40"])


def _setup(tmp_path, objectives: str = "paper") -> TuneSetup:
    return TuneSetup(scenario=_scenario(), scheme="cica", trials=1, episodes=2, train_seed=7,
                     ranges={"k": (0.0, 1.0), "eta0": (0.0, 200.0)}, startup_trials=2,
                     ei_candidates=24, storage_url=f"sqlite:///{tmp_path / 'study.db'}",
                     study_name="s", sampler_seed=1, objectives=objectives)


# -- the objectives, by hand ---------------------------------------------------------------

COSTS = np.array([[1.0, 10.0, 2000.0], [4.0, 5000.0, 3.0]])  # 2 episodes x 3 plants


def test_paper_objectives_are_mean_and_max():
    assert objective_values("paper", COSTS, 1000.0) == pytest.approx((7018.0 / 6, 5000.0))


def test_fallen_then_cost_is_fallen_share_and_mean_of_the_standing():
    f1, f2 = objective_values("fallen-then-cost", COSTS, 1000.0)
    assert f1 == pytest.approx(2 / 6)  # 2000 and 5000 fell
    assert f2 == pytest.approx((1 + 10 + 4 + 3) / 4)
    # every plant fell: f2 is the largest cost a standing plant can have
    assert objective_values("fallen-then-cost", [2e3, 3e8], 1000.0) == (1.0, 1000.0)
    # exactly at the threshold is standing (fallen means > fallen_cost)
    assert objective_values("fallen-then-cost", [1000.0, 1.0], 1000.0) == (0.0, 500.5)


def test_log_cost_is_mean_and_max_of_log10():
    f1, f2 = objective_values("log-cost", COSTS, 1000.0)
    logs = [0.0, 1.0, math.log10(2000), math.log10(4), math.log10(5000), math.log10(3)]
    assert f1 == pytest.approx(sum(logs) / 6) and f2 == pytest.approx(math.log10(5000))
    assert math.isfinite(objective_values("log-cost", [0.0, 1.0], 1000.0)[0])


def test_unknown_objectives_are_refused():
    with pytest.raises(ValueError, match="unknown objectives 'median'"):
        objective_values("median", COSTS, 1000.0)


# -- saturation ----------------------------------------------------------------------------

def test_saturation_warns_when_most_trials_lose_more_than_one_percent():
    many = [{"fallen": 0.05, "p99": 1e8}] * 3 + [{"fallen": 0.0, "p99": 20.0}]
    s = saturation(many, 1000.0)
    assert (s.saturated_trials, s.complete_trials, s.warn) == (3, 4, True)
    assert "objectives saturate: 3 of 4" in s.message()
    s = saturation(many, 1000.0, "fallen-then-cost")
    assert s.warn and s.message().startswith("training p99 saturates: 3 of 4")
    few = [{"fallen": 0.05, "p99": 1e8}] + [{"fallen": SATURATION_SHARE, "p99": 900.0}] * 2
    s = saturation(few, 1000.0)  # exactly 1 % is not above it
    assert (s.saturated_trials, s.warn, s.message()) == (1, False, None)
    # trials of a study from before the `fallen` attribute: their p99 decides
    old = [{"p99": 9.5e7}, {"p99": 9.8e7}, {"p99": 30.0}]
    assert saturation(old, 1000.0).warn and not saturation(old[1:], 1000.0).warn
    assert not saturation([], 1000.0).warn


# -- validation: seeds, and the choice from it ---------------------------------------------

def test_validation_seed_is_neither_training_nor_evaluation_seed():
    sc = load_scenario(N30)
    assert default_validation_seed(sc, sc.seed + 1) == sc.seed + 2
    assert default_validation_seed(sc, sc.seed + 2) == sc.seed + 3  # moved off the training seed
    for seed in range(sc.seed - 3, sc.seed + 6):
        assert default_validation_seed(sc, seed) not in (seed, sc.seed)
    assert check_validation_seed(777, sc, sc.seed + 1) == 777
    for bad, needle in [(sc.seed, "evaluation seed"), (sc.seed + 1, "training seed"),
                        (-1, ">= 0")]:
        with pytest.raises(ValidationError, match=needle):
            check_validation_seed(bad, sc, sc.seed + 1)


@pytest.mark.parametrize("extra, needle", [
    (["--validation-seed", "2024"], "evaluation seed"),
    (["--validation-seed", "2025"], "training seed"),
    (["--train-seed", "9", "--validation-seed", "9"], "training seed"),
    (["--objectives", "median"], "invalid choice"),
])
def test_bad_validation_arguments_give_one_line_and_exit_2(tmp_path, capsys, extra, needle):
    code = main(["tune", str(N30), "--out", str(tmp_path / "s"), "--trials", "1", *TINY, *extra])
    err = capsys.readouterr().err
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "s").exists()


def _trial(number: int, f1: float, f2: float, p99: float) -> optuna.trial.FrozenTrial:
    return create_trial(values=[f1, f2], params={"k": 0.1 * number + 0.05, "eta0": 10.0 * number},
                        distributions={"k": FloatDistribution(0, 1),
                                       "eta0": FloatDistribution(0, 200)},
                        user_attrs={"p99": p99, "fallen": 0.03})


def _fed(numbers: dict[str, tuple[float, float]]):
    """An evaluation function that returns (fallen share, p99) per candidate label."""
    seen = []

    def evaluate(sc, cand: Candidate, episodes: int, seed: int) -> ValidationRow:
        seen.append((cand.label, episodes, seed))
        fallen, p99 = numbers[cand.label]
        return ValidationRow(cand, episodes, seed, p99=p99, median=3.0, mean=4.0,
                             fallen=fallen, failure_rate=0.1)

    return evaluate, seen


def _saturated_study() -> optuna.Study:
    study = optuna.create_study(directions=["minimize", "minimize"])
    # trials 0 and 1 on the front; 1 has the lower training p99 (the paper's rule picks it)
    for t in [_trial(0, 5, 50, 9.8e7), _trial(1, 6, 30, 9.5e7), _trial(2, 9, 60, 1e8)]:
        study.add_trial(t)
    return study


def test_chosen_policy_comes_from_validation_not_training(tmp_path):
    setup, study = _setup(tmp_path), _saturated_study()
    evaluate, seen = _fed({"trial 0": (0.02, 9e7), "trial 1": (0.05, 9.6e7),
                           "paper (0.12, 56)": (0.03, 9.7e7), "fixed 1 mW": (0.0, 10.0)})
    rep = build_report(setup, study, str(N30), [], 5, 2026, evaluate=evaluate)
    assert rep.training_choice.number == 1  # training-best ...
    assert rep.trial == 0 and rep.label == "trial 0"  # ... is not validation-best
    assert rep.chosen == CicaPolicy(k=0.05, eta0=0.0)
    assert "schemes.cica.k=0.05" in rep.command and "schemes.cica.eta0=0.0" in rep.command
    # every candidate on the same validation episodes; fixed power evaluated, never chosen
    assert seen == [(x, 5, 2026) for x in ("trial 0", "trial 1", "paper (0.12, 56)",
                                           "fixed 1 mW")]
    assert any("objectives saturate: 3 of 3" in w for w in rep.warnings)
    assert any("validation p99" in w for w in rep.warnings)  # 9e7 > fallen_cost
    # chosen.yaml and validation.csv say so
    write_report(tmp_path, study, setup, rep, 5, 2026)
    data = yaml.safe_load((tmp_path / "chosen.yaml").read_text())
    assert data["trial"] == 0 and data["training_choice"]["trial"] == 1
    assert data["validation"]["chosen"]["policy"] == "trial 0"
    assert data["validation"]["seed"] == 2026 and data["validation"]["episodes"] == 5
    assert data["saturation"]["warning"].startswith("objectives saturate")
    assert data["saturation"]["saturated_trials"] == 3
    assert data["warnings"] == rep.warnings
    csv_lines = (tmp_path / "validation.csv").read_text().splitlines()
    assert len(csv_lines) == 5 and csv_lines[1].startswith("trial 0,front,0,")
    assert csv_lines[1].endswith(",1") and all(x.endswith(",0") for x in csv_lines[2:])


def test_paper_policy_can_be_chosen_and_fixed_power_never(tmp_path):
    setup, study = _setup(tmp_path), _saturated_study()
    evaluate, _ = _fed({"trial 0": (0.05, 9e7), "trial 1": (0.05, 9.6e7),
                        "paper (0.12, 56)": (0.01, 9.7e7), "fixed 1 mW": (0.0, 10.0)})
    rep = build_report(setup, study, str(N30), [], 5, 2026, evaluate=evaluate)
    assert rep.trial is None and rep.label == "paper (0.12, 56)"
    assert rep.chosen == CicaPolicy.paper() == CicaPolicy(k=0.12, eta0=56.0)
    write_report(tmp_path, study, setup, rep, 5, 2026)
    data = yaml.safe_load((tmp_path / "chosen.yaml").read_text())
    assert data["trial"] is None and data["p99_training"] is None and data["k"] == 0.12


def test_ties_go_to_p99_then_median_then_the_earlier_candidate():
    sc = _scenario()
    spec = sc.scheme("cica")

    def row(label: str, kind: str, fallen: float, p99: float, median: float) -> ValidationRow:
        cand = Candidate(label, kind, spec, policy=CicaPolicy(k=0.1, eta0=1.0))
        return ValidationRow(cand, 1, 9, p99, median, 0.0, fallen, 0.0)

    rows = [row("a", "front", 0.02, 50, 3), row("b", "front", 0.01, 90, 3),
            row("c", PAPER, 0.01, 80, 3), row("d", FIXED, 0.0, 1, 1)]
    assert select_on_validation(rows).candidate.label == "c"
    rows[1] = row("b", "front", 0.01, 80, 2)
    assert select_on_validation(rows).candidate.label == "b"
    rows[1] = row("b", "front", 0.01, 80, 3)
    assert select_on_validation(rows).candidate.label == "b"  # full tie: the earlier one


def test_saturation_not_warned_on_a_study_that_does_not_saturate(tmp_path):
    study = optuna.create_study(directions=["minimize", "minimize"])
    for n in range(3):
        t = _trial(n, 5 + n, 50 - n, 20.0)
        t.user_attrs["fallen"] = 0.0
        study.add_trial(t)
    evaluate, _ = _fed({f"trial {n}": (0.0, 20.0 + n) for n in range(3)}
                       | {"paper (0.12, 56)": (0.0, 30.0), "fixed 1 mW": (0.0, 40.0)})
    rep = build_report(_setup(tmp_path), study, str(N30), [], 2, 2026,
                       evaluate=evaluate)
    assert rep.warnings == [] and not rep.saturation.warn and rep.trial == 0


# -- the CLI: validation in every study, objectives in its identity, portable paths ----------

def _strings(x):
    if isinstance(x, dict):
        for v in x.values():
            yield from _strings(v)
    elif isinstance(x, list):
        for v in x:
            yield from _strings(v)
    elif isinstance(x, str):
        yield x


def test_study_validates_and_writes_no_absolute_path(tmp_path, capsys, monkeypatch):
    # absolute --out and scenario path, given from the directory the command runs in
    monkeypatch.chdir(tmp_path)
    (tmp_path / "scenarios").mkdir()
    scenario = tmp_path / "scenarios" / "n30.yaml"
    shutil.copy(N30, scenario)
    out = tmp_path / "runs" / "study"
    code = main(["tune", str(scenario), "--trials", "3", "--sampler-seed", "2",
                 "--out", str(out), "--objectives", "log-cost", *TINY])
    assert code == 0
    text = capsys.readouterr().out
    assert "validation: 2 episodes of seed 2026" in text and "fixed 1 mW" in text
    chosen = yaml.safe_load((out / "chosen.yaml").read_text())
    assert chosen["objectives"] == "log-cost"
    v = chosen["validation"]
    assert v["seed"] not in (chosen["training"]["seed"], load_scenario(N30).seed)
    assert [r["kind"] for r in v["rows"]][-2:] == [PAPER, FIXED]
    assert (chosen["k"], chosen["eta0"]) == (v["chosen"]["k"], v["chosen"]["eta0"])
    for s in _strings(chosen):
        for word in s.split():
            assert not os.path.isabs(word.split("///", 1)[-1]), (s, word)
    assert str(tmp_path) not in (out / "chosen.yaml").read_text()
    assert str(tmp_path) not in (out / "validation.csv").read_text()
    assert chosen["storage"] == "sqlite:///runs/study/study.db"
    assert chosen["training"]["scenario"] == "scenarios/n30.yaml"
    assert chosen["cosim_run"].startswith("cosim run scenarios/n30.yaml --set")
    # the trial's objectives are the log-cost ones of its training episodes
    study = optuna.load_study(study_name=chosen["study"], storage=f"sqlite:///{out / 'study.db'}")
    t = study.trials[0]
    spec = _scenario().scheme("cica")
    spec = type(spec)(spec.name, spec.kind, {**spec.params, **t.params})
    m = simulate(_scenario(), spec, episodes=2, seed=chosen["training"]["seed"]).mean_lqr
    assert t.values == pytest.approx(objective_values("log-cost", m, 1000.0))
    assert t.user_attrs["fallen"] == pytest.approx(np.mean(m > 1000.0))
    assert study.user_attrs[OBJECTIVES_ATTR] == "log-cost"


def test_portable_url_keeps_no_machine_path_nor_password(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert portable_url(f"sqlite:///{tmp_path / 'runs' / 'x.db'}") == "sqlite:///runs/x.db"
    assert portable_url("sqlite:///runs/x.db") == "sqlite:///runs/x.db"
    assert "secret" not in portable_url("postgresql://me:secret@host/db")


def test_resuming_with_other_objectives_is_refused_with_exit_2(tmp_path, capsys):
    args = ["tune", str(N30), "--out", str(tmp_path), *TINY]
    assert main([*args, "--trials", "1"]) == 0
    capsys.readouterr()
    code = main([*args, "--trials", "2", "--objectives", "fallen-then-cost"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "made with --objectives paper, not fallen-then-cost" in err
    assert main([*args, "--trials", "0", "--objectives", "log-cost"]) == 2  # report too


def test_study_from_before_objectives_resumes_with_the_papers_only(tmp_path):
    setup = _setup(tmp_path)
    open_study(setup)
    # a study made before --objectives existed has no such attribute: drop it
    with sqlite3.connect(tmp_path / "study.db") as db:
        db.execute("DELETE FROM study_user_attributes WHERE key = ?", (OBJECTIVES_ATTR,))
    assert OBJECTIVES_ATTR not in open_study(setup, create=False).user_attrs
    assert open_study(setup).study_name == "s"  # the paper's objectives: resumes
    with pytest.raises(TuningError, match="made with --objectives paper, not log-cost"):
        open_study(_setup(tmp_path, "log-cost"))


# -- cosim tune-report ---------------------------------------------------------------------

def _choice(tmp_path, name: str, objectives: str, k: float, fallen: float) -> StudyChoice:
    folder = tmp_path / name
    folder.mkdir()
    ref = {"policy": "paper (0.12, 56)", "kind": PAPER, "trial": None, "k": 0.12, "eta0": 56.0,
           "episodes": 2, "seed": 2026, "p99": 30.0, "median": 3.0, "mean": 4.0,
           "fallen_share": 0.04, "failure_rate": 0.1}
    chosen = {**ref, "policy": "trial 3", "kind": "front", "trial": 3, "k": k, "eta0": 9.0,
              "fallen_share": fallen}
    data = {"study": name, "objectives": objectives, "scheme": "cica", "policy": "trial 3",
            "trial": 3, "k": k, "eta0": 9.0,
            "validation": {"seed": 2026, "episodes": 2, "chosen": chosen, "rows": [chosen, ref]},
            "training_choice": {"trial": 1, "k": 0.6, "eta0": 7.0, "p99_training": 9e7},
            "saturation": {"saturated_trials": 4, "complete_trials": 5, "warning": "w"},
            "warnings": ["w"], "paper": PAPER_POLICY,
            "training": {"scenario": str(N30), "seed": 2025,
                         "overrides": ["deployment.subnetworks=3", "horizon_steps=40"]}}
    (folder / "chosen.yaml").write_text(yaml.safe_dump(data))
    return StudyChoice(folder, data)


def test_tune_report_compares_studies_and_evaluates_on_an_unseen_seed(tmp_path, capsys):
    a = _choice(tmp_path, "a", "paper", 0.6, 0.05)
    b = _choice(tmp_path, "b", "fallen-then-cost", 0.2, 0.02)
    rows = compare_rows([a, b])
    assert [(r["study"], r["objectives"], r["fallen_share"]) for r in rows[:2]] == [
        ("a", "paper", 0.05), ("b", "fallen-then-cost", 0.02)]
    assert rows[2]["policy"] == "paper (0.12, 56)" and rows[2]["study"] == "(reference, a)"
    assert rows[0]["saturated"] == "4/5 WARNING"
    evaluate, seen = _fed({"trial -1": (0.01, 20.0), "paper (0.12, 56)": (0.03, 30.0),
                           "fixed 1 mW": (0.06, 1e8)})
    unseen = unseen_rows([a, b], 777, 3, simulate=evaluate)
    assert [r["policy"] for r in unseen] == ["trial 3", "trial 3", "paper (0.12, 56)",
                                             "fixed 1 mW"]  # references once per scenario
    assert [r["k"] for r in unseen[:2]] == [0.6, 0.2]
    assert {s for _, _, s in seen} == {777}
    with pytest.raises(CompareError, match="training or validation seed"):
        unseen_rows([a, b], 2026, 3, simulate=evaluate)
    csv_path = tmp_path / "cmp.csv"
    assert main(["tune-report", str(a.folder), str(b.folder), "--markdown",
                 "--csv", str(csv_path)]) == 0
    text = capsys.readouterr().out
    assert "| a | paper | trial 3 |" in text and "WARNING: a: w" in text
    assert csv_path.read_text().splitlines()[0].startswith("table,study,objectives,policy")
    assert main(["tune-report", str(a.folder), "--unseen-seed", "2025"]) == 2
    assert main(["tune-report", str(tmp_path / "nothing")]) == 2
    assert "no chosen.yaml" in capsys.readouterr().err


def test_tune_report_unseen_seed_simulates_the_real_studies(tmp_path):
    """``tune-report --unseen-seed`` with the real simulator: every row of its CSV is the
    summary of simulate() of that policy (the study's chosen one, the paper's, fixed power) on
    episodes 0..E-1 of the unseen seed, to the last bit."""
    out = tmp_path / "study"
    assert main(["tune", str(N30), "--out", str(out), *TINY, "--trials", "2"]) == 0
    chosen = yaml.safe_load((out / "chosen.yaml").read_text())
    csv_path = tmp_path / "report.csv"
    assert main(["tune-report", str(out), "--unseen-seed", "777", "--unseen-episodes", "2",
                 "--jobs", "1", "--csv", str(csv_path)]) == 0
    rows = [r for r in csv.DictReader(csv_path.read_text().splitlines())
            if r["table"] == "unseen seed 777"]
    assert [r["policy"] for r in rows] == [chosen["policy"], "paper (0.12, 56)", "fixed 1 mW"]
    sc = _scenario()
    specs = [CicaPolicy.of(chosen).apply(sc.scheme("cica")),
             CicaPolicy.paper().apply(sc.scheme("cica")), sc.scheme("fixed")]
    for row, spec in zip(rows, specs, strict=True):
        s = simulate(sc, spec, episodes=2, seed=777).summary()
        assert float(row["p99"]) == s["p99_mean_lqr"]
        assert float(row["median"]) == s["median_mean_lqr"]
        assert float(row["fallen_share"]) == s["fallen_share"]
        assert float(row["failure_rate"]) == s["failure_rate"]
    assert float(rows[0]["k"]) == chosen["k"] and float(rows[0]["eta0"]) == chosen["eta0"]

