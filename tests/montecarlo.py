"""Long runs compared across machines by their statistics, within their Monte Carlo error.

A long closed loop is chaotic near the edge of stability: a last-bit difference in the LQR gain
(another BLAS kernel, docs/reproducibility.md) can change the fate of a plant near the edge,
and under CICA (whose powers follow the plants' costs) that of its neighbours too. Per-plant
costs of such runs are not comparable across machines; their statistics are, within the error
that the finite number of episodes leaves:

- the count of fallen plants (mean cost above the scenario's ``metrics.fallen_cost``) within
  3 binomial standard deviations of the committed count, and at least 2 plants;
- the median and the p99 of the per-plant mean cost inside the 99 % bootstrap interval of the
  committed run's (episodes resampled with replacement, 1000 resamples, a fixed seed).
"""

from __future__ import annotations

import math

import numpy as np

RESAMPLES = 1000
LEVEL = 0.99


def bootstrap_interval(costs: np.ndarray, q: float) -> tuple[float, float]:
    """The :data:`LEVEL` bootstrap interval of the ``q``-th percentile of ``costs``
    [episodes, plants], episodes resampled."""
    rng = np.random.default_rng(0)
    episodes = costs.shape[0]
    picks = rng.integers(0, episodes, (RESAMPLES, episodes))
    stats = np.percentile(costs[picks].reshape(RESAMPLES, -1), q, axis=1)
    tail = 100 * (1 - LEVEL) / 2
    low, high = np.percentile(stats, [tail, 100 - tail])
    return float(low), float(high)


def disagreements(got: np.ndarray, want: np.ndarray, fallen_cost: float) -> list[str]:
    """What in ``got`` [episodes, plants] falls outside the Monte Carlo error of ``want``
    (empty when they agree)."""
    out = []
    fallen_want, fallen_got = int((want > fallen_cost).sum()), int((got > fallen_cost).sum())
    share = fallen_want / want.size
    allowed = max(2.0, 3 * math.sqrt(want.size * share * (1 - share)))
    if abs(fallen_got - fallen_want) > allowed:
        out.append(f"fallen {fallen_got} against {fallen_want} (allowed +-{allowed:.1f})")
    for name, q in (("median", 50), ("p99", 99)):
        low, high = bootstrap_interval(want, q)
        value = float(np.percentile(got, q))
        if not low <= value <= high:
            out.append(f"{name} {value:.4g} outside [{low:.4g}, {high:.4g}]")
    return out
