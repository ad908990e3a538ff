"""The agents' reward: minus the LQR cost of the ms the action acted on.

Per agent n of episode e after ms t: r = -eta_n(t) (``reward="cost"``; the mean of -r over
the horizon is the paper's per-plant mean LQR cost, (1/J) sum_t eta(t), Sec. IV-C) or
r = -ln(1 + eta_n(t)) (``"log_cost"``: the same order, the heavy tail of fallen plants
compressed), minus ``power_penalty`` x p_n(t) in mW. ``team`` = w in [0, 1] (``True``: 1)
mixes in the team reward, the mean of the N rewards of the episode:
r_n <- (1 - w) r_n + w mean_m r_m; w = 1 gives every agent of an episode the same reward.
"""

from __future__ import annotations

import numpy as np

KINDS = ("cost", "log_cost")


class Reward:
    """The reward rule of the module docstring, checked once when made."""

    def __init__(self, kind: str = "cost", power_penalty: float = 0.0,
                 team: bool | float = False) -> None:
        if kind not in KINDS:
            raise ValueError(f"reward must be one of {', '.join(KINDS)}, got {kind!r}")
        if not (np.isfinite(power_penalty) and power_penalty >= 0):
            raise ValueError(f"power_penalty must be a finite number >= 0 (per mW), got "
                             f"{power_penalty!r}")
        w = float(team)
        if not 0.0 <= w <= 1.0:
            raise ValueError(f"team_reward must be True, False or a weight in [0, 1], got "
                             f"{team!r}")
        self.kind, self.power_penalty, self.team = kind, float(power_penalty), w

    def __call__(self, cost: np.ndarray, power_mw: np.ndarray) -> np.ndarray:
        """Rewards [E, N] of the costs ``cost[e, n]`` and powers ``power_mw[e, n]``."""
        r = -cost if self.kind == "cost" else -np.log1p(cost)
        if self.power_penalty:
            r = r - self.power_penalty * power_mw
        if self.team == 1.0:
            r = np.repeat(r.mean(axis=1, keepdims=True), r.shape[1], axis=1)
        elif self.team:
            r = (1.0 - self.team) * r + self.team * r.mean(axis=1, keepdims=True)
        return r
