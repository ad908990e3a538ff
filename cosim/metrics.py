"""What a run measures while it runs: per-episode accumulators updated by the engine's events.

The Table II numbers (cosim/results.py) are computed from these at the end: the per-plant
mean LQR cost (1/J) sum_t eta(t) (paper Sec. III-A), the exceedance counts behind the failure
rate FR = max(P(|x| > x_thr), P(|theta| > theta_thr)) (Sec. IV-C), fixed-bin histograms of
|x| and |theta| for the CCDFs (Fig. 3), the SINR of every transmission and the age of the
state behind every control action.
"""

from __future__ import annotations

import numpy as np

from cosim.scenario import Metrics


class LogHistogram:
    """Counts of |value| in fixed log10 bins over [lo, hi), with an underflow bin first and
    an overflow bin last."""

    def __init__(self, lo: float, hi: float, bins: int) -> None:
        self.bins = bins
        self.lo = lo
        self._scale = bins / (hi - lo)
        self.counts = np.zeros(bins + 2, dtype=np.int64)

    def add(self, v: np.ndarray) -> None:
        with np.errstate(divide="ignore"):
            idx = np.floor((np.log10(np.abs(v)) - self.lo) * self._scale)
        idx = np.clip(idx, -1, self.bins).astype(np.int64) + 1
        self.counts += np.bincount(idx.ravel(), minlength=self.bins + 2)


class Meter:
    """Accumulators of one batch of ``e`` episodes of ``n`` plants."""

    def __init__(self, cfg: Metrics, e: int, n: int) -> None:
        self.cfg = cfg
        self.cost_sum = np.zeros((e, n))
        self.exceed_x = np.zeros(e, dtype=np.int64)
        self.exceed_theta = np.zeros(e, dtype=np.int64)
        self.sinr_db_sum = np.zeros(e)
        self.tx_count = np.zeros(e, dtype=np.int64)
        self.age_sum = np.zeros(e)
        self.updates = np.zeros(e, dtype=np.int64)
        self.hist_x = LogHistogram(*cfg.histogram_range_log10, cfg.histogram_bins)
        self.hist_theta = LogHistogram(*cfg.histogram_range_log10, cfg.histogram_bins)

    def plant_step(self, x: np.ndarray, eta: np.ndarray) -> None:
        """One 1 ms sample of every plant: state ``x[:, e, n]`` and cost ``eta[e, n]``."""
        cart, theta = x[0], x[2]
        self.cost_sum += eta
        self.exceed_x += np.count_nonzero(np.abs(cart) > self.cfg.x_threshold_m, axis=1)
        self.exceed_theta += np.count_nonzero(np.abs(theta) > self.cfg.theta_threshold_rad,
                                              axis=1)
        self.hist_x.add(cart)
        self.hist_theta.add(theta)

    def transmissions(self, active: np.ndarray, sinr_db: np.ndarray) -> None:
        """The SINR (dB) of every sensor that transmitted in a (sub-)slot."""
        self.sinr_db_sum += np.sum(np.where(active, sinr_db, 0.0), axis=1)
        self.tx_count += np.count_nonzero(active, axis=1)

    def control_updates(self, updated: np.ndarray, age_ms: np.ndarray) -> None:
        """New control actions, and the age of the state behind each."""
        self.age_sum += np.sum(np.where(updated, age_ms, 0), axis=1)
        self.updates += np.count_nonzero(updated, axis=1)

    def totals(self, horizon_steps: int) -> dict[str, np.ndarray]:
        """The batch's accumulators, as :class:`~cosim.results.BatchResult` fields."""
        return {
            "mean_lqr": self.cost_sum / horizon_steps,
            "exceed_x": self.exceed_x,
            "exceed_theta": self.exceed_theta,
            "sinr_db_sum": self.sinr_db_sum,
            "tx_count": self.tx_count,
            "age_sum": self.age_sum,
            "updates": self.updates,
            "hist_x": self.hist_x.counts,
            "hist_theta": self.hist_theta.counts,
        }
