"""What a tuning study yields: its Pareto front, the chosen policy (CICA: k*, eta0*) and the
files about it.

Training's rule (paper Sec. III-B, last paragraph of "Proposed Solution"): of the
non-dominated trials (the Pareto front of f1, f2), take the one with the lowest 99th percentile
of the per-plant mean LQR cost; ties go to the earlier trial
([`select_lowest_p99`][cosim.tuning.report.select_lowest_p99]). It is reported as the study's
*training choice*. The policy the study *chooses* comes from held-out validation
([`cosim.tuning.validation`][cosim.tuning.validation]): the front and the paper's policy on episodes
of a seed used neither for training nor for evaluation; with ``--validation-episodes 0`` the
training choice stands (and the report says so).

Paths: ``chosen.yaml`` and the printed ``cosim run`` line hold no absolute path of the
machine; every path in them is relative to the directory ``cosim tune`` ran in (the
repository root in the docs' commands), see [`portable_path`][cosim.tuning.report.portable_path].

A learned CICA policy is drawn as the paper's Fig. 2 draws it: the CICA power (paper eq. (8),
nu = Pmax) in dBm against eta, beside the paper's learned curve k = 0.12, eta0 = 56 (the
points of the paper's Fig. 2, tests/data/paper_fig2_points.txt, are that same logistic, to
5e-15 relative error).
"""

from __future__ import annotations

import os
import shlex
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import optuna
import yaml
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from optuna.trial import FrozenTrial, TrialState

from cosim.atomic import atomic_path, atomic_paths
from cosim.policy import CicaPolicy, Policy
from cosim.schemes.cica import cica_power_dbm
from cosim.tuning.objectives import Saturation, objective_set, saturation
from cosim.tuning.study import TuneSetup, TuningError
from cosim.tuning.validation import (
    SELECTION_RULE,
    Candidate,
    Evaluator,
    ValidationRow,
    format_table,
    make_candidates,
    select_on_validation,
    table_csv,
    validate,
)

PATHS_NOTE = "relative to the directory cosim tune ran in"


def portable_path(path: str | os.PathLike[str], base: str | os.PathLike[str] | None = None) -> str:
    """``path`` as it can be written into a result: a relative path stays as it is, an
    absolute one becomes relative to ``base`` (default: the current directory)."""
    p = os.fspath(path)
    if not os.path.isabs(p):
        return p
    return os.path.relpath(p, os.fspath(base) if base is not None else os.getcwd())


def portable_url(url: str, base: str | os.PathLike[str] | None = None) -> str:
    """A storage URL without machine specifics: an SQLite file path relative to ``base``
    ([`portable_path`][cosim.tuning.report.portable_path]), a password of any other URL hidden."""
    if url.startswith("sqlite:///"):
        path = url[len("sqlite:///"):]
        if path and not path.startswith(":memory:"):
            return "sqlite:///" + portable_path(path, base)
        return url
    try:
        from sqlalchemy.engine import make_url

        return make_url(url).render_as_string(hide_password=True)
    except Exception:  # not a URL sqlalchemy parses: nothing to hide in it
        return url


def pareto_front(study: optuna.Study) -> list[FrozenTrial]:
    """The non-dominated complete trials of (f1, f2), ordered by f1."""
    return sorted(study.best_trials, key=lambda t: (t.values[0], t.number))


def select_lowest_p99(front: Sequence[FrozenTrial]) -> FrozenTrial:
    """The paper's rule: the trial of the front with the lowest p99 (then the lowest number)."""
    if not front:
        raise TuningError("the study has no complete trials yet")
    return min(front, key=lambda t: (t.user_attrs["p99"], t.number))


def yaml_float(v: float) -> str:
    """``repr`` of a float that a YAML 1.1 reader (PyYAML) reads back as that same float:
    PyYAML takes ``1e-05`` for a string, so the mantissa gets a ``.0``."""
    s = repr(float(v))
    if "e" in s and "." not in s.split("e")[0]:
        mantissa, exp = s.split("e")
        s = f"{mantissa}.0e{exp}"
    return s


def run_command(scenario_path: str, overrides: Sequence[str], scheme: str,
                policy: Policy) -> str:
    """The ``cosim run`` line that evaluates ``policy`` on the scenario (evaluation seed)."""
    tuned = {f"schemes.{scheme}.{name}" for name in policy.names()}
    argv = ["cosim", "run", scenario_path]
    for o in overrides:
        if o.split("=", 1)[0].strip() not in tuned:
            argv += ["--set", o]
    argv += ["--schemes", scheme]
    for name, v in policy.values().items():
        argv += ["--set", f"schemes.{scheme}.{name}={yaml_float(v)}"]
    return shlex.join(argv)


def trial_policy(t: FrozenTrial, kind: type[Policy]) -> Policy:
    """The policy a trial evaluated (its drawn values, moved off open ends as the objective
    did: [`usable`][cosim.policy.Policy.usable])."""
    return kind.usable(t.params)


def _row(t: FrozenTrial, kind: type[Policy]) -> dict[str, Any]:
    return {"trial": t.number, **{n: t.params[n] for n in kind.names()},
            "f1": t.values[0], "f2": t.values[1], "p99": t.user_attrs["p99"],
            "fallen": t.user_attrs.get("fallen")}


def format_front(front: Sequence[FrozenTrial], chosen: FrozenTrial, kind: type[Policy]) -> str:
    """The Pareto front as a text table, a column per policy parameter; ``*`` marks
    ``chosen`` (training's rule)."""
    names = kind.names()
    lines = [f"  {'trial':>5}  " + "  ".join(f"{n:>10}" for n in names) +
             f"  {'f1':>11}  {'f2':>11}  {'p99':>11}  {'fallen':>7}"]
    for t in front:
        r = _row(t, kind)
        mark = "*" if t.number == chosen.number else " "
        fallen = "" if r["fallen"] is None else f"{r['fallen']:.2%}"
        vals = "  ".join(f"{r[n]:>10.5g}" for n in names)
        lines.append(f"{mark} {r['trial']:>5}  {vals}  "
                     f"{r['f1']:>11.4g}  {r['f2']:>11.4g}  {r['p99']:>11.4g}  {fallen:>7}")
    return "\n".join(lines)


def _save(fig: Figure, path: Path) -> None:
    FigureCanvasAgg(fig)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120)


def plot_front(study: optuna.Study, front: Sequence[FrozenTrial], chosen: FrozenTrial,
               path: Path, objectives: str = "paper",
               validated: FrozenTrial | None = None) -> None:
    """All complete trials in the (f1, f2) plane, the front, training's choice ``chosen``
    and, when it is a trial, the validation's choice ``validated``."""
    obj = objective_set(objectives)
    done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    fig = Figure(figsize=(6.4, 4.6))
    ax = fig.add_subplot()
    ax.scatter([t.values[0] for t in done], [t.values[1] for t in done], s=12, c="0.65",
               label=f"trials ({len(done)})")
    ax.plot([t.values[0] for t in front], [t.values[1] for t in front], "o-", c="tab:blue",
            ms=5, label=f"Pareto front ({len(front)})")
    picked = ", ".join(f"{n}={v:.3g}" for n, v in chosen.params.items())
    ax.plot([chosen.values[0]], [chosen.values[1]], "*", c="tab:red", ms=16,
            label=f"training's choice: trial {chosen.number}, {picked}")
    if validated is not None:
        ax.plot([validated.values[0]], [validated.values[1]], "D", mfc="none", c="tab:green",
                ms=12, mew=2, label=f"validation's choice: trial {validated.number}")
    if obj.log_axes:
        ax.set_xscale("log")
        ax.set_yscale("log")
    ax.set_xlabel(obj.f1_label)
    ax.set_ylabel(obj.f2_label)
    ax.set_title(f"study {study.study_name}: Pareto front ({obj.name} objectives)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)


def plot_policy(chosen: CicaPolicy, paper: CicaPolicy, p_max_dbm: float, eta_max: float,
                path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The chosen CICA curve in dBm against eta beside the paper's (its Fig. 2); returns the
    drawn data (eta, chosen dBm, paper dBm)."""
    eta = np.linspace(0.0, eta_max, 2001)
    ours = cica_power_dbm(eta, chosen.k, chosen.eta0, p_max_dbm)
    theirs = cica_power_dbm(eta, paper.k, paper.eta0, p_max_dbm)
    fig = Figure(figsize=(6.4, 3.6))
    ax = fig.add_subplot()
    ax.plot(eta, theirs, c="tab:blue", lw=2, label=f"paper: {paper.label()}")
    ax.plot(eta, ours, c="tab:red", lw=2, ls="--", label=f"chosen: {chosen.label()}")
    low = max(-60.0, float(min(ours.min(), theirs.min())))
    ax.set_ylim(low - 2.0, p_max_dbm + 2.0)
    ax.set_xlim(0.0, eta_max)
    ax.set_xlabel("eta (instantaneous LQR cost)")
    ax.set_ylabel("transmit power (dBm)")
    ax.set_title("CICA policy p = Pmax / (1 + exp(-k (eta - eta0)))")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)
    return eta, ours, theirs


@dataclass
class StudyReport:
    """What the report of a study found: its front, training's choice (the paper's rule),
    the validation table and the choice made from it, and the policy finally chosen
    (``chosen``; ``label`` says which candidate it is)."""

    front: list[FrozenTrial]
    training_choice: FrozenTrial
    rows: list[ValidationRow]
    validated: ValidationRow | None
    chosen: Policy
    trial: int | None
    label: str
    saturation: Saturation
    command: str
    warnings: list[str] = field(default_factory=list)
    overrides: list[str] = field(default_factory=list)


def build_report(setup: TuneSetup, study: optuna.Study, scenario_path: str,
                 overrides: Sequence[str], validation_episodes: int, validation_seed: int,
                 evaluate: Evaluator | None = None, jobs: int = 1) -> StudyReport | None:
    """Choose the study's policy: the front, training's choice, validation of the front and
    the paper's policy on ``validation_episodes`` episodes of ``validation_seed`` (none with
    0: training's choice stands) and the saturation count. ``None`` without complete trials.
    ``evaluate`` replaces the validation simulation (see
    [`validate`][cosim.tuning.validation.validate])."""
    front = pareto_front(study)
    if not front:
        return None
    sc = setup.scenario
    kind = setup.policy_type
    trained = select_lowest_p99(front)
    done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    sat = saturation([t.user_attrs for t in done], sc.metrics.fallen_cost, setup.objectives)
    warnings = [m for m in [sat.message()] if m]
    rows: list[ValidationRow] = []
    picked: ValidationRow | None = None
    if validation_episodes > 0:
        cands = make_candidates(sc, setup.scheme,
                                [(t.number, trial_policy(t, kind)) for t in front],
                                kind.paper_or_none())
        rows = validate(sc, cands, validation_episodes, validation_seed, evaluate=evaluate,
                        batch_size=setup.batch_size, jobs=jobs)
        picked = select_on_validation(rows)
        c: Candidate = picked.candidate
        assert c.policy is not None  # every selectable candidate has a policy
        chosen, trial, label = c.policy, c.trial, c.label
        if picked.p99 > sc.metrics.fallen_cost:
            warnings.append(f"the chosen policy's validation p99 ({picked.p99:.4g}) is above "
                            f"fallen_cost = {sc.metrics.fallen_cost:g}: more than 1 % of "
                            "its plants fall on the validation episodes")
    else:
        chosen = trial_policy(trained, kind)
        trial, label = trained.number, f"trial {trained.number}"
        warnings.append("no validation (--validation-episodes 0): the policy is training's "
                        "choice, ranked on the training episodes only")
    command = run_command(portable_path(scenario_path), overrides, setup.scheme, chosen)
    return StudyReport(front, trained, rows, picked, chosen, trial, label, sat, command,
                       warnings, list(overrides))


def _starred(values: dict[str, float], digits: int = 6) -> str:
    return ", ".join(f"{n}* = {v:.{digits}g}" for n, v in values.items())


def print_report(setup: TuneSetup, study: optuna.Study, rep: StudyReport,
                 validation_episodes: int, validation_seed: int) -> None:
    """Print the front, training's choice, the validation table, the chosen policy, the
    warnings and the ``cosim run`` line."""
    obj = objective_set(setup.objectives)
    kind = setup.policy_type
    print(f"\nPareto front ({len(rep.front)} trials; f1, f2: {obj.name} objectives; "
          "* = lowest training p99, the paper's rule):")
    print(format_front(rep.front, rep.training_choice, kind))
    t = rep.training_choice
    drawn = ", ".join(f"{n} = {t.params[n]:.6g}" for n in kind.names())
    print(f"training's choice: trial {t.number}, {drawn} (training p99 "
          f"{t.user_attrs['p99']:.4g})")
    if rep.rows:
        print(f"\nvalidation: {validation_episodes} episodes of seed {validation_seed} "
              f"(training seed {setup.train_seed}, evaluation seed {setup.scenario.seed}); "
              f"* = chosen ({SELECTION_RULE}):")
        print(format_table(rep.rows, rep.validated, kind.names()))
    paper = kind.paper_or_none()
    print(f"\n{_starred(rep.chosen.values())}   ({rep.label}"
          f"{', from validation' if rep.rows else ''}; paper: "
          f"{'none' if paper is None else _starred(paper.values())})")
    for w in rep.warnings:
        print(f"WARNING: {w}")
    print(f"evaluate with:\n  {rep.command}")


def _trial_by_number(front: Sequence[FrozenTrial], number: int | None) -> FrozenTrial | None:
    return next((t for t in front if t.number == number), None)


def write_report(folder: Path, study: optuna.Study, setup: TuneSetup, rep: StudyReport,
                 validation_episodes: int, validation_seed: int) -> list[Path]:
    """Write ``chosen.yaml``, ``validation.csv`` (when validated), ``pareto.png`` and
    ``policy.png`` into ``folder`` as one set (each written whole to a temporary, then all
    renamed into place together: [`cosim.atomic.atomic_paths`][cosim.atomic.atomic_paths]); returns
    their paths. No absolute path goes into the files
    ([`portable_url`][cosim.tuning.report.portable_url])."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    sc = setup.scenario
    obj = objective_set(setup.objectives)
    kind = setup.policy_type
    names = kind.names()
    chosen_trial = _trial_by_number(rep.front, rep.trial)
    t = rep.training_choice
    data: dict[str, Any] = {
        "study": study.study_name,
        "storage": portable_url(setup.storage_url),
        "paths": PATHS_NOTE,
        "scheme": setup.scheme,
        "kind": kind.kind,
        "objectives": obj.name,
        "objectives_description": obj.description,
        "policy": rep.label,
        "trial": rep.trial,
        **rep.chosen.values(),
        "selection": SELECTION_RULE if rep.rows else "lowest training p99 on the Pareto front "
                     "(the paper's rule; not validated)",
        "validation": None,
        "training_choice": {"rule": "lowest training p99 on the Pareto front (the paper's)",
                            "trial": t.number, **{n: float(t.params[n]) for n in names},
                            "p99_training": float(t.user_attrs["p99"])},
        "p99_training": None if chosen_trial is None else float(chosen_trial.user_attrs["p99"]),
        "f1": None if chosen_trial is None else float(chosen_trial.values[0]),
        "f2": None if chosen_trial is None else float(chosen_trial.values[1]),
        "complete_trials": len(done),
        "saturation": rep.saturation.to_dict(),
        "warnings": list(rep.warnings),
        "training": {"scenario": portable_path(sc.source), "overrides": list(rep.overrides),
                     "subnetworks": sc.deployment.subnetworks,
                     "horizon_steps": sc.horizon_steps, "episodes": setup.episodes,
                     "seed": setup.train_seed,
                     **{f"{n}_range": list(r) for n, r in setup.ranges.items()},
                     "startup_trials": setup.startup_trials,
                     "ei_candidates": setup.ei_candidates},
        "paper": None if kind.PAPER is None else kind.paper().values(),
        "cosim_run": rep.command,
        "pareto_front": [_row(tr, kind) for tr in rep.front],
    }
    paths = [folder / "chosen.yaml"]
    if rep.rows:
        data["validation"] = {
            "seed": validation_seed, "episodes": validation_episodes,
            "table": "validation.csv",
            "chosen": rep.validated.to_dict(names) if rep.validated else None,
            "rows": [r.to_dict(names) for r in rep.rows],
        }
        paths.append(folder / "validation.csv")
    paths.append(folder / "pareto.png")
    curve = rep.chosen if isinstance(rep.chosen, CicaPolicy) else None  # Fig. 2's curve
    if curve is not None:
        paths.append(folder / "policy.png")
    # one set: a stop or a failure while writing leaves the earlier report files, all of them
    with atomic_paths(*paths) as tmps:
        out = dict(zip((p.name for p in paths), tmps, strict=True))
        if rep.rows:
            out["validation.csv"].write_bytes(
                table_csv(rep.rows, rep.validated, names).encode())
        out["chosen.yaml"].write_bytes(yaml.safe_dump(data, sort_keys=False).encode())
        plot_front(study, rep.front, t, out["pareto.png"], setup.objectives,
                   chosen_trial if chosen_trial is not None and chosen_trial.number != t.number
                   else None)
        if curve is not None:
            plot_policy(curve, CicaPolicy.paper(), sc.radio.p_max_dbm,
                        max(100.0, setup.ranges["eta0"][1]), out["policy.png"])
    return paths


def report_study(setup: TuneSetup, study: optuna.Study, folder: Path, scenario_path: str,
                 overrides: Sequence[str], validation_episodes: int, validation_seed: int,
                 jobs: int = 1, evaluate: Evaluator | None = None) -> StudyReport | None:
    """Build, print and write the report of a study (see
    [`build_report`][cosim.tuning.report.build_report])."""
    rep = build_report(setup, study, scenario_path, overrides, validation_episodes,
                       validation_seed, evaluate=evaluate, jobs=jobs)
    if rep is None:
        print("no complete trials yet: nothing to choose from")
        return None
    print_report(setup, study, rep, validation_episodes, validation_seed)
    paths = write_report(folder, study, setup, rep, validation_episodes, validation_seed)
    print(f"\nsaved {', '.join(str(p) for p in paths)}")
    return rep
