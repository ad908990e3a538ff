"""Side by side: what several studies (e.g. one per ``--objectives``) chose, and how it does.

Reads the ``chosen.yaml`` of each study folder (no simulation) and lays out, per study, its
objectives, the chosen policy, its validation numbers (p99, median, fallen share, failure rate),
training's choice (the paper's rule) and the saturation warning; the paper's policy and fixed
power come from the validation tables too. Studies are only comparable on the same validation
episodes: [`comparability`][cosim.tuning.compare.comparability] says where their scenario or
validation differ.

Optionally (``unseen_seed``) every chosen policy, the paper's and fixed power are simulated
again on episodes of a seed that no study used (neither a training nor a validation seed): a
measurement no study could have fitted.
"""

from __future__ import annotations

import csv
import io
import os
import shlex
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cosim.errors import UsageError
from cosim.paths import check_input_file
from cosim.policy import SUBBAND_POLICIES, Policy, policy_type
from cosim.scenario import Scenario, load_scenario
from cosim.tuning.validation import (
    FIXED,
    PAPER,
    Candidate,
    ValidationRow,
    make_candidates,
    simulate_candidate,
)
from cosim.yamlfile import InputError, read_yaml


class CompareError(UsageError):
    """A study folder that cannot be compared (no chosen.yaml, no validation, ...)."""


@dataclass(frozen=True)
class StudyChoice:
    """One study's chosen.yaml, as read."""

    folder: Path
    data: dict[str, Any]

    @property
    def name(self) -> str:
        return str(self.data.get("study", self.folder.name))

    @property
    def objectives(self) -> str:
        return str(self.data.get("objectives", "paper"))  # chosen.yaml of an older study

    @property
    def policy(self) -> str:
        """``trial N`` or ``paper (k, eta0)``; for an older chosen.yaml, its trial."""
        return str(self.data.get("policy") or f"trial {self.data.get('trial')}")

    @property
    def policy_type(self) -> type[Policy]:
        """The type of the chosen policy (``kind`` of chosen.yaml; files from before it was
        written are CICA studies)."""
        kind = str(self.data.get("kind", "cica"))
        return SUBBAND_POLICIES[kind] if kind in SUBBAND_POLICIES else policy_type(kind)

    @property
    def chosen(self) -> Policy:
        """The chosen policy, typed."""
        return self.policy_type.of(self.data)

    @property
    def paper(self) -> Policy | None:
        """The paper's policy the study was validated against (the file's ``paper``, else
        the paper's published one)."""
        given = self.data.get("paper")
        return self.policy_type.of(given) if given else self.policy_type.paper_or_none()

    @property
    def validation(self) -> dict[str, Any] | None:
        return self.data.get("validation")

    def reference(self, kind: str) -> dict[str, Any] | None:
        """The validation row of the paper's policy (``PAPER``) or fixed power (``FIXED``)."""
        v = self.validation or {}
        return next((r for r in v.get("rows", []) if r.get("kind") == kind), None)


def load_choice(folder: str | Path) -> StudyChoice:
    """``folder/chosen.yaml``; [`CompareError`][cosim.tuning.compare.CompareError] if it is missing
    or not a mapping."""
    path = Path(folder) / "chosen.yaml"
    if not os.path.lexists(path):
        raise CompareError(f"{folder}: no chosen.yaml (run cosim tune --out {folder})")
    try:
        check_input_file(str(folder), path)  # a folder, a symlink loop, a FIFO: one line
    except InputError as exc:
        raise CompareError(str(exc)) from None
    try:  # cosim's one YAML reader
        data = read_yaml(path, "chosen.yaml")
    except InputError as exc:
        raise CompareError(str(exc)) from None
    if not isinstance(data, dict):
        raise CompareError(f"{path}: not a cosim tune chosen.yaml")
    choice = StudyChoice(Path(folder), data)
    try:
        choice.chosen  # noqa: B018 - its policy's parameters must be there and valid
    except ValueError as exc:
        raise CompareError(f"{path}: not a cosim tune chosen.yaml ({exc})") from None
    return choice


def comparability(choices: Sequence[StudyChoice]) -> list[str]:
    """Sentences naming what differs between the studies' scenarios or validations (empty
    when they were validated on the same episodes of the same scenario)."""
    notes = []
    for c in choices:
        if c.validation is None:
            notes.append(f"{c.name}: not validated (made before validation existed or with "
                         "--validation-episodes 0); re-run cosim tune --trials 0 on it")

    def key(c: StudyChoice) -> tuple[Any, ...]:
        t = c.data.get("training", {})
        v = c.validation or {}
        return (t.get("scenario"), tuple(study_overrides(c)), t.get("subnetworks"),
                t.get("horizon_steps"), v.get("seed"), v.get("episodes"))

    if len({key(c) for c in choices}) > 1:
        notes.append("the studies differ in scenario, overrides or validation seed/episodes: "
                     "their validation numbers are not on the same episodes")
    return notes


def parameter_names(choices: Sequence[StudyChoice]) -> list[str]:
    """The policy parameters of the studies, in order, each once (CICA: k, eta0)."""
    out: list[str] = []
    for c in choices:
        out += [n for n in c.policy_type.names() if n not in out]
    return out


def columns(choices: Sequence[StudyChoice], unseen: bool = False) -> list[str]:
    """The comparison table's columns: a column per policy parameter of the studies."""
    tail = [] if unseen else ["training_choice", "saturated"]
    return ["study", "objectives", "policy", *parameter_names(choices), "fallen_share", "p99",
            "median", "failure_rate", *tail]


def compare_rows(choices: Sequence[StudyChoice]) -> list[dict[str, Any]]:
    """One row per study (its chosen policy on validation), then the paper's policy and fixed
    power from the first validated study."""
    rows = []
    for c in choices:
        v = (c.validation or {}).get("chosen") or {}
        t = c.data.get("training_choice") or {}
        sat = c.data.get("saturation") or {}
        drawn = ", ".join(f"{t[n]:.3g}" for n in c.policy_type.names() if n in t)
        rows.append({
            "study": c.name, "objectives": c.objectives, "policy": c.policy,
            **c.chosen.values(), "fallen_share": v.get("fallen_share"),
            "p99": v.get("p99"), "median": v.get("median"),
            "failure_rate": v.get("failure_rate"),
            "training_choice": f"trial {t['trial']} ({drawn})" if t else "",
            "saturated": (f"{sat['saturated_trials']}/{sat['complete_trials']}"
                          f"{' WARNING' if sat.get('warning') else ''}" if sat else ""),
        })
    first = next((c for c in choices if c.validation), None)
    if first is not None:
        for kind in (PAPER, FIXED):
            r = first.reference(kind)
            if r is not None:
                rows.append({"study": f"(reference, {first.name})", "objectives": "",
                             "policy": r["policy"],
                             **{n: r.get(n) for n in first.policy_type.names()},
                             "fallen_share": r["fallen_share"],
                             "p99": r["p99"], "median": r["median"],
                             "failure_rate": r["failure_rate"], "training_choice": "",
                             "saturated": ""})
    return rows


def _cell(key: str, v: Any) -> str:
    if v is None or v == "":
        return "" if v == "" else "-"
    if key == "fallen_share":
        return f"{v:.2%}"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def format_rows(rows: Sequence[dict[str, Any]], columns: Sequence[str],
                markdown: bool = False) -> str:
    """The rows as an aligned text table, or as a Markdown table (for the README)."""
    cells = [[_cell(k, r.get(k)) for k in columns] for r in rows]
    if markdown:
        out = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
        out += ["| " + " | ".join(c) + " |" for c in cells]
        return "\n".join(out)
    widths = [max(len(h), *(len(c[i]) for c in cells)) if cells else len(h)
              for i, h in enumerate(columns)]
    out = ["  ".join(h.ljust(w) for h, w in zip(columns, widths, strict=True))]
    out += ["  ".join(v.ljust(w) for v, w in zip(c, widths, strict=True)) for c in cells]
    return "\n".join(out)


def rows_csv(rows: Sequence[dict[str, Any]], columns: Sequence[str]) -> str:
    """The rows as CSV text (floats at full precision)."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n",
                       extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else
                        repr(r[k]) if isinstance(r.get(k), float) else r[k]) for k in columns})
    return buf.getvalue()


def used_seeds(choices: Sequence[StudyChoice]) -> set[int]:
    """Every training and validation seed of the studies."""
    seeds = set()
    for c in choices:
        if "seed" in c.data.get("training", {}):
            seeds.add(int(c.data["training"]["seed"]))
        if c.validation is not None:
            seeds.add(int(c.validation["seed"]))
    return seeds


def study_overrides(c: StudyChoice) -> list[str]:
    """The study's ``--set`` overrides: ``training.overrides``, or, in a chosen.yaml from
    before it was written, those of its ``cosim_run`` line (less the tuned k and eta0)."""
    t = c.data.get("training", {})
    if "overrides" in t:
        return [str(o) for o in t["overrides"] or []]
    argv = shlex.split(str(c.data.get("cosim_run", "")))
    scheme = str(c.data.get("scheme", "cica"))
    tuned = {f"schemes.{scheme}.{n}" for n in c.policy_type.names()}
    sets = [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--set"]
    return [o for o in sets if o.split("=", 1)[0].strip() not in tuned]


def study_scenario(c: StudyChoice) -> Scenario:
    """The study's scenario: its file (relative to the current directory, as written) with
    its overrides."""
    t = c.data.get("training", {})
    if "scenario" not in t:
        raise CompareError(f"{c.folder}/chosen.yaml: no training.scenario")
    return load_scenario(t["scenario"], overrides=study_overrides(c))


Simulator = Callable[[Scenario, Candidate, int, int], ValidationRow]


def _scenario_key(c: StudyChoice) -> tuple[Any, ...]:
    return (c.data.get("training", {}).get("scenario"), tuple(study_overrides(c)))


def unseen_rows(choices: Sequence[StudyChoice], seed: int, episodes: int,
                simulate: Simulator | None = None, jobs: int = 1) -> list[dict[str, Any]]:
    """Each study's chosen policy, then the paper's policy and fixed power (once per distinct
    scenario), on episodes 0 .. episodes-1 of ``seed``, a seed no study used for training or
    validation ([`CompareError`][cosim.tuning.compare.CompareError] otherwise)."""
    if seed in used_seeds(choices):
        raise CompareError(f"--unseen-seed: {seed} is a training or validation seed of one of "
                           "the studies; give a seed no study used")
    if simulate is None:
        def simulate(sc: Scenario, cand: Candidate, e: int, s: int) -> ValidationRow:
            return simulate_candidate(sc, cand, e, s, jobs=jobs)

    names = parameter_names(choices)

    def row(study: str, objectives: str, policy: str, r: ValidationRow) -> dict[str, Any]:
        return {"study": study, "objectives": objectives, "policy": policy,
                **r.candidate.values(names), "fallen_share": r.fallen,
                "p99": r.p99, "median": r.median, "failure_rate": r.failure_rate}

    rows: list[dict[str, Any]] = []
    refs: dict[tuple[Any, ...], list[tuple[str, Scenario, Candidate]]] = {}
    for c in choices:
        sc = study_scenario(c)
        cands = make_candidates(sc, str(c.data.get("scheme", "cica")), [(-1, c.chosen)],
                                c.paper)
        refs.setdefault(_scenario_key(c), [(c.name, sc, x) for x in cands[1:]])
        rows.append(row(c.name, c.objectives, c.policy,
                        simulate(sc, cands[0], episodes, seed)))
    for triples in refs.values():  # once per distinct scenario, named by its first study
        for name, sc, cand in triples:
            rows.append(row(f"(reference, {name})", "", cand.label,
                            simulate(sc, cand, episodes, seed)))
    return rows


