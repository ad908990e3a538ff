"""Held-out validation of a study's candidates, and the choice of the policy from it.

Training ranks policies on the training episodes (the training seed); a study whose
objectives saturate ranks them by noise there. So after the search, every study evaluates

- the candidates: the Pareto front of the study (each policy of it) and the paper's learned
  policy (CICA: k = 0.12, eta0 = 56, a point of the search space), and
- a reference that is never chosen: fixed power (the scenario's ``fixed`` scheme, or Pmax),

on ``--validation-episodes`` episodes (default
[`DEFAULT_EPISODES`][cosim.tuning.validation.DEFAULT_EPISODES]) of the *validation seed*, which is
neither the training seed nor the scenario's evaluation seed (default: the scenario's seed + 2, see
[`default_validation_seed`][cosim.tuning.validation.default_validation_seed]). Each row reports the
p99, median and mean of the per-plant mean LQR costs, the fallen share (plants whose mean LQR cost
exceeds ``metrics.fallen_cost``) and the failure rate (paper Sec. IV-C), all from
[`summary`][cosim.results.SimulationResult.summary].

The rule (``SELECTION_RULE``): of the candidates, the one with the lowest validation fallen
share; ties go to the lowest validation p99, then the lowest validation median, then to the
earlier candidate (the front in the order of its f1, then the paper's policy). The chosen
policy and the report come from this table, not from training.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from cosim.errors import UsageError
from cosim.policy import Policy
from cosim.scenario import Scenario, SchemeSpec

DEFAULT_EPISODES = 60
"""Validation episodes per candidate (60 x N = 30 = 1800 plants: a fallen share resolves to
0.06 %)."""

SEED_OFFSET = 2
"""Default validation seed = the scenario's (evaluation) seed + 2 (training: + 1)."""

SELECTION_RULE = ("lowest validation fallen share among the Pareto front and the paper's "
                  "policy; ties: lowest validation p99, then lowest validation median, then "
                  "the earlier candidate")

FRONT, PAPER, FIXED = "front", "paper", "fixed"


class ValidationError(UsageError):
    """A validation request that cannot be served (a seed that is not held out, ...)."""


def default_validation_seed(scenario: Scenario, train_seed: int) -> int:
    """The scenario's seed + 2, or the next seed above it that is not the training seed."""
    seed = scenario.seed + SEED_OFFSET
    while seed in (scenario.seed, train_seed):
        seed += 1
    return seed


def check_validation_seed(seed: int, scenario: Scenario, train_seed: int) -> int:
    """``seed`` if it is held out (>= 0, neither the evaluation nor the training seed)."""
    if seed < 0:
        raise ValidationError(f"--validation-seed: must be >= 0, not {seed}")
    if seed == scenario.seed:
        raise ValidationError(f"--validation-seed: {seed} is the scenario's evaluation seed; "
                              "validation must use other episodes")
    if seed == train_seed:
        raise ValidationError(f"--validation-seed: {seed} is the training seed; validation "
                              "must use other episodes")
    return seed


@dataclass(frozen=True)
class Candidate:
    """One policy of the validation table. ``kind`` is ``FRONT`` (a trial of the Pareto
    front), ``PAPER`` (the paper's policy) or ``FIXED`` (reference, never chosen;
    no ``policy``)."""

    label: str
    kind: str
    spec: SchemeSpec
    trial: int | None = None
    policy: Policy | None = None

    @property
    def selectable(self) -> bool:
        return self.kind != FIXED

    def values(self, names: Sequence[str]) -> dict[str, float | None]:
        """The policy's parameters by name (``None`` for the reference, which has none)."""
        got = {} if self.policy is None else self.policy.values()
        return {n: got.get(n) for n in names}


def fixed_reference(scenario: Scenario) -> SchemeSpec:
    """The scenario's ``fixed`` scheme if it has one of kind fixed, else fixed power at Pmax."""
    for s in scenario.schemes:
        if s.name == "fixed" and s.kind == "fixed":
            return s
    return SchemeSpec("fixed", "fixed", {"power_mw": 10 ** (scenario.radio.p_max_dbm / 10)})


def make_candidates(scenario: Scenario, scheme: str, front: Sequence[tuple[int, Policy]],
                    paper: Policy | None) -> list[Candidate]:
    """The validation candidates: ``front`` as (trial number, policy) in its order, then the
    paper's policy (when the paper has one of this type), then the fixed-power reference."""
    spec = scenario.scheme(scheme)
    out = [Candidate(f"trial {n}", FRONT, pol.apply(spec), n, pol) for n, pol in front]
    if paper is not None:
        label = ", ".join(f"{v:g}" for v in paper.values().values())
        out.append(Candidate(f"paper ({label})", PAPER, paper.apply(spec), None, paper))
    fixed = fixed_reference(scenario)
    mw = fixed.params.get("power_mw", 1.0)
    out.append(Candidate(f"fixed {mw:g} mW", FIXED, fixed))
    return out


@dataclass(frozen=True)
class ValidationRow:
    """One candidate's numbers on the validation episodes."""

    candidate: Candidate
    episodes: int
    seed: int
    p99: float
    median: float
    mean: float
    fallen: float
    failure_rate: float

    def to_dict(self, names: Sequence[str]) -> dict[str, Any]:
        """The row as plain data, the policy's parameters ``names`` (e.g. k, eta0) by name."""
        c = self.candidate
        return {"policy": c.label, "kind": c.kind, "trial": c.trial, **c.values(names),
                "episodes": self.episodes, "seed": self.seed,
                "p99": self.p99, "median": self.median, "mean": self.mean,
                "fallen_share": self.fallen, "failure_rate": self.failure_rate}


Evaluator = Callable[[Scenario, Candidate, int, int], ValidationRow]
"""(scenario, candidate, episodes, seed) -> its
[`ValidationRow`][cosim.tuning.validation.ValidationRow]."""


def simulate_candidate(scenario: Scenario, candidate: Candidate, episodes: int, seed: int,
                       batch_size: int | None = None, jobs: int = 1,
                       client: Any = None) -> ValidationRow:
    """Simulate ``candidate`` on episodes 0 .. episodes-1 of ``seed`` and summarise it
    (``batch_size`` None: the engine's default; ``client``: its batches on that Dask cluster,
    [`cosim.engine.simulate`][cosim.engine.simulate])."""
    from cosim.engine import DEFAULT_BATCH, simulate  # late: the CLI starts without the engine

    batch_size = DEFAULT_BATCH if batch_size is None else batch_size
    res = simulate(scenario, candidate.spec, episodes=episodes, seed=seed,
                   batch_size=batch_size, jobs=jobs, client=client)
    s = res.summary()
    return ValidationRow(candidate, episodes, seed, p99=s["p99_mean_lqr"],
                         median=s["median_mean_lqr"], mean=s["mean_mean_lqr"],
                         fallen=s["fallen_share"], failure_rate=s["failure_rate"])


def validate(scenario: Scenario, candidates: Sequence[Candidate], episodes: int, seed: int,
             evaluate: Evaluator | None = None, batch_size: int | None = None,
             jobs: int = 1) -> list[ValidationRow]:
    """Every candidate on the same validation episodes (common random numbers), in order.
    ``evaluate`` replaces the simulation (tests feed their own numbers)."""
    if episodes < 1:
        raise ValidationError(f"--validation-episodes: must be >= 1, not {episodes}")
    if evaluate is None:
        def evaluate(sc: Scenario, c: Candidate, e: int, s: int) -> ValidationRow:
            return simulate_candidate(sc, c, e, s, batch_size, jobs)
    return [evaluate(scenario, c, episodes, seed) for c in candidates]


def select_on_validation(rows: Sequence[ValidationRow]) -> ValidationRow:
    """The row chosen by ``SELECTION_RULE`` (fixed power is never chosen)."""
    pool = [(r.fallen, r.p99, r.median, i, r) for i, r in enumerate(rows)
            if r.candidate.selectable]
    if not pool:
        raise ValidationError("no candidate to choose from")
    return min(pool, key=lambda x: x[:4])[4]


def format_table(rows: Sequence[ValidationRow], chosen: ValidationRow | None,
                 names: Sequence[str]) -> str:
    """The validation table as text, a column per policy parameter in ``names``; ``*`` marks
    the chosen row."""
    head = " ".join(f"{n:>9}" for n in names)
    lines = [f"  {'policy':<20} {head} {'fallen':>8} {'p99':>10} {'median':>10} "
             f"{'failure':>9}"]
    for r in rows:
        c = r.candidate
        mark = "*" if r is chosen else " "
        vals = " ".join("" .rjust(9) if v is None else f"{v:>9.4g}"
                        for v in c.values(names).values())
        lines.append(f"{mark} {c.label:<20} {vals} {r.fallen:>8.2%} {r.p99:>10.4g} "
                     f"{r.median:>10.4g} {r.failure_rate:>9.3g}")
    return "\n".join(lines)


def csv_fields(names: Sequence[str]) -> list[str]:
    """The columns of validation.csv for a policy with parameters ``names`` (CICA: policy,
    kind, trial, k, eta0, episodes, ...)."""
    return ["policy", "kind", "trial", *names, "episodes", "seed", "p99", "median", "mean",
            "fallen_share", "failure_rate", "chosen"]


def table_csv(rows: Sequence[ValidationRow], chosen: ValidationRow | None,
              names: Sequence[str]) -> str:
    """The validation table as CSV text (one row per policy, ``chosen`` 1 or 0)."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=csv_fields(names), lineterminator="\n")
    w.writeheader()
    for r in rows:
        d = {k: ("" if v is None else (repr(v) if isinstance(v, float) else v))
             for k, v in r.to_dict(names).items()}
        w.writerow({**d, "chosen": int(r is chosen)})
    return buf.getvalue()
