"""The two minimised objectives of a tuning trial, computed from its per-plant mean LQR costs.

A trial simulates its training episodes and yields eta_bar, the per-plant mean LQR costs
eta_bar_n = (1/J) sum_t eta_n(t) of every plant of every episode (paper Sec. III-A). The study
minimises two functions of them (``--objectives``):

``paper`` (the default; the paper's objectives, Sec. III-A, the display defining f1 and f2
    under problem (10), eq. (11) in the order of conference.tex's numbered displays):
    f1 = mean of eta_bar, f2 = max of eta_bar.
``fallen-then-cost``: f1 = the fallen share, the fraction of plants whose eta_bar exceeds the
    scenario's ``metrics.fallen_cost`` (the plants that fell); f2 = the mean eta_bar of the
    plants that did not fall (``metrics.fallen_cost`` itself if every plant fell, the
    largest value a standing plant can have). Neither value is dominated by the saturation
    level a fallen plant runs into, so both stay informative when every trial loses a few
    plants.
``log-cost``: f1 = mean of log10(eta_bar), f2 = max of log10(eta_bar). A fallen plant weighs
    about log10(1e8) = 8 rather than 1e8, so f1 still ranks the standing plants.

Saturation: once more than [`SATURATION_SHARE`][cosim.tuning.objectives.SATURATION_SHARE] (1 %) of a
trial's plants have fallen, its 99th percentile (the paper's selection criterion) is itself the cost
of a fallen plant, and the paper's f1 and f2 are dominated by the saturation level. A study where
most complete trials are like that has a flat, noisy landscape;
[`saturation`][cosim.tuning.objectives.saturation] counts them and the report warns.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

SATURATION_SHARE = 0.01
"""Fallen share above which a trial's p99 is a fallen plant's cost (its objectives saturate)."""

LOG_FLOOR = 1e-300
"""Lower bound on eta_bar before log10 (a mean LQR cost is >= 0; exactly 0 cannot occur with
measurement noise, but log10(0) must not turn an objective into -inf)."""

OBJECTIVES_ATTR = "cosim_objectives"
"""Study user attribute naming the objectives a study was made with; a study without it was
made before ``--objectives`` existed, with the paper's."""


@dataclass(frozen=True)
class ObjectiveSet:
    """One choice of (f1, f2): its name, what each value is, and how to draw them."""

    name: str
    f1_label: str
    f2_label: str
    description: str
    log_axes: bool


OBJECTIVE_SETS: dict[str, ObjectiveSet] = {
    s.name: s for s in (
        ObjectiveSet("paper", "f1: mean of per-plant mean LQR cost",
                     "f2: max of per-plant mean LQR cost",
                     "paper Sec. III-A eq. (11): f1 = mean, f2 = max of the per-plant mean "
                     "LQR costs", True),
        ObjectiveSet("fallen-then-cost", "f1: fallen share (mean LQR cost > fallen_cost)",
                     "f2: mean of per-plant mean LQR cost of the standing plants",
                     "f1 = share of plants whose mean LQR cost exceeds metrics.fallen_cost, "
                     "f2 = mean of the per-plant mean LQR costs of the other plants", False),
        ObjectiveSet("log-cost", "f1: mean of log10 per-plant mean LQR cost",
                     "f2: max of log10 per-plant mean LQR cost",
                     "f1 = mean, f2 = max of log10 of the per-plant mean LQR costs", False),
    )
}
DEFAULT_OBJECTIVES = "paper"


def objective_set(name: str) -> ObjectiveSet:
    """The [`ObjectiveSet`][cosim.tuning.objectives.ObjectiveSet] called ``name``; ``ValueError``
    naming the known ones."""
    try:
        return OBJECTIVE_SETS[name]
    except KeyError:
        raise ValueError(f"unknown objectives {name!r} (known: "
                         f"{', '.join(OBJECTIVE_SETS)})") from None


def fallen_share(mean_lqr: np.ndarray, fallen_cost: float) -> float:
    """Share of plants whose per-plant mean LQR cost exceeds ``fallen_cost`` (they fell);
    the same count as ``fallen_share`` of [`summary`][cosim.results.SimulationResult.summary]."""
    m = np.asarray(mean_lqr, dtype=float).ravel()
    return float(np.mean(m > fallen_cost))


def objective_values(name: str, mean_lqr: np.ndarray, fallen_cost: float) -> tuple[float, float]:
    """(f1, f2) of the objectives ``name`` over all per-plant mean LQR costs ``mean_lqr``
    (any shape, e.g. [episode, plant]; pooled over all plants of all episodes)."""
    objective_set(name)
    m = np.asarray(mean_lqr, dtype=float).ravel()
    if m.size == 0:
        raise ValueError("no per-plant costs to compute objectives from")
    if name == "paper":
        return float(np.mean(m)), float(np.max(m))
    if name == "fallen-then-cost":
        fell = m > fallen_cost
        standing = m[~fell]
        f2 = float(np.mean(standing)) if standing.size else float(fallen_cost)
        return float(np.mean(fell)), f2
    logs = np.log10(np.maximum(m, LOG_FLOOR))  # log-cost
    return float(np.mean(logs)), float(np.max(logs))


def trial_saturated(user_attrs: dict[str, Any], fallen_cost: float) -> bool:
    """Whether a trial has more than [`SATURATION_SHARE`][cosim.tuning.objectives.SATURATION_SHARE]
    of its plants fallen: from its ``fallen`` user attribute, or, for trials recorded before it
    existed, from its ``p99`` (above ``fallen_cost`` exactly when more than about 1 % of the plants
    fell)."""
    if "fallen" in user_attrs:
        return float(user_attrs["fallen"]) > SATURATION_SHARE
    return float(user_attrs["p99"]) > fallen_cost


@dataclass(frozen=True)
class Saturation:
    """How many complete trials of a study have saturated objectives."""

    saturated_trials: int
    complete_trials: int
    share_threshold: float
    fallen_cost: float
    objectives: str = DEFAULT_OBJECTIVES

    @property
    def warn(self) -> bool:
        """Most (more than half of the) complete trials are saturated."""
        return self.complete_trials > 0 and 2 * self.saturated_trials > self.complete_trials

    def message(self) -> str | None:
        """The warning sentence, or ``None`` when the objectives do not saturate."""
        if not self.warn:
            return None
        head = (f"{self.saturated_trials} of {self.complete_trials} complete trials lost more "
                f"than {self.share_threshold:.0%} of their plants (mean LQR cost > "
                f"fallen_cost = {self.fallen_cost:g}), so their p99 is a fallen plant's "
                "cost")
        if self.objectives == "fallen-then-cost":
            return (f"training p99 saturates: {head}; the fallen-then-cost objectives do not, "
                    "but training's choice (lowest p99) is noise: trust the validation table")
        return (f"objectives saturate: {head} and f1, f2 ({self.objectives}) are dominated by "
                "the fallen plants; the training landscape is flat: trust the validation "
                "table, not the training ranking")

    def to_dict(self) -> dict[str, Any]:
        return {"objectives": self.objectives,
                "saturated_trials": self.saturated_trials,
                "complete_trials": self.complete_trials,
                "share_threshold": self.share_threshold,
                "fallen_cost": self.fallen_cost,
                "warning": self.message()}


def saturation(trials_attrs: list[dict[str, Any]], fallen_cost: float,
               objectives: str = DEFAULT_OBJECTIVES) -> Saturation:
    """Count the saturated trials among the user attributes of the complete trials of a study
    made with ``objectives`` (which only words the warning)."""
    n = sum(trial_saturated(a, fallen_cost) for a in trials_attrs)
    return Saturation(n, len(trials_attrs), SATURATION_SHARE, float(fallen_cost), objectives)
