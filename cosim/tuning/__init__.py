"""Learning the CICA policy (k, eta0) with Optuna's multi-objective TPE (paper Algorithm 1).

- [`cosim.tuning.study`][cosim.tuning.study]: the training setup, the storage, the study (created or
  resumed), the Optuna objective and the worker loop that stops at exactly the requested number of
  complete trials.
- [`cosim.tuning.objectives`][cosim.tuning.objectives]: the two minimised objectives of a trial
  (``paper``: f1 = mean, f2 = max of the per-plant mean LQR costs, paper eq. (11);
  ``fallen-then-cost``; ``log-cost``) and the saturation count behind the report's warning.
- [`cosim.tuning.validation`][cosim.tuning.validation]: the held-out validation seed, the candidates
  (Pareto front, the paper's policy, fixed power as reference), their validation table and the rule
  that chooses the policy from it.
- [`cosim.tuning.report`][cosim.tuning.report]: the Pareto front, the paper's selection rule (lowest
  99th percentile on the front, Sec. III-B: training's choice), the validated choice, the
  ``cosim run`` line, chosen.yaml (no absolute paths), validation.csv and the PNGs.
- [`cosim.tuning.compare`][cosim.tuning.compare]: ``cosim tune-report``, several studies' choices
  side by side, optionally re-simulated on an unseen seed.

This package module itself stays light (no optuna, no matplotlib) so that building the CLI
parser does not import them; the names below are loaded from the submodules on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

from cosim.data import paper_results
from cosim.scenario import Scenario

_LAZY = {
    "TuneSetup": "study", "TrialOutcome": "study", "TuningError": "study",
    "count_trials": "study", "evaluate_policy": "study", "open_storage": "study",
    "open_study": "study", "run_worker": "study",
    "pareto_front": "report", "run_command": "report", "select_lowest_p99": "report",
    "write_report": "report",
}

__all__ = ["paper_training", "training_seed", *_LAZY]


def paper_training() -> dict[str, Any]:
    """The paper's training specification (Sec. IV-A3; trials T, start-up trials S, EI
    candidates C, episodes, ranges K and Lambda) and its learned k*, eta0* (``trained_cica``),
    from ``cosim/data/paper-results.json``."""
    data = paper_results()
    return {**data["training"], "trained_cica": data["trained_cica"]}


def training_seed(scenario: Scenario) -> int:
    """The default training seed: the scenario's evaluation seed + 1 (never equal to it)."""
    return scenario.seed + 1


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f"cosim.tuning.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'cosim.tuning' has no attribute {name!r}")
