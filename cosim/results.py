"""What a simulation returns, and the numbers of the paper's Table II computed from it."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from cosim.scenario import Scenario


@dataclass
class Trace:
    """Per-step arrays of shape [episode, step, plant]: the states, the force, the power
    (mW, while transmitting; 0 when silent), the SINR (dB, NaN when silent; with K > 1
    sub-bands the power-weighted mean of the linear SINRs of the used sub-bands, in dB), the
    buffer backlog (bits, after the TTI) and ``subbands``, the bit mask of the sub-bands a
    plant transmitted on (bit k: sub-band k; 1 with a single band; 0 when silent)."""

    eta: np.ndarray
    x: np.ndarray
    theta: np.ndarray
    force: np.ndarray
    power_mw: np.ndarray
    sinr_db: np.ndarray
    backlog: np.ndarray
    subbands: np.ndarray

    @classmethod
    def empty(cls, e: int, j: int, n: int) -> Trace:
        arrays = {f.name: np.zeros((e, j, n)) for f in fields(cls)}
        arrays["sinr_db"][:] = np.nan
        arrays["subbands"] = np.zeros((e, j, n), dtype=np.int64)
        return cls(**arrays)

    @classmethod
    def concat(cls, parts: Sequence[Trace]) -> Trace:
        return cls(**{f.name: np.concatenate([getattr(p, f.name) for p in parts])
                      for f in fields(cls)})


@dataclass
class BatchResult:
    """Raw accumulators of one batch; per-episode arrays have the batch's episodes first."""

    episodes: np.ndarray
    mean_lqr: np.ndarray
    exceed_x: np.ndarray
    exceed_theta: np.ndarray
    sinr_db_sum: np.ndarray
    tx_count: np.ndarray
    age_sum: np.ndarray
    updates: np.ndarray
    generated: np.ndarray
    delivered: np.ndarray
    dropped: np.ndarray
    hist_x: np.ndarray
    hist_theta: np.ndarray
    trace: Trace | None
    stats: dict[str, Any]
    elapsed_s: float
    ap: np.ndarray
    sensor: np.ndarray
    ap_track: np.ndarray | None = None  # moving, traced: AP positions [E, U + 1, N, 2]


_PER_EPISODE = ("episodes", "mean_lqr", "exceed_x", "exceed_theta", "sinr_db_sum", "tx_count",
                "age_sum", "updates", "generated", "delivered", "dropped", "ap", "sensor")


@dataclass
class SimulationResult(BatchResult):
    """All episodes of one scheme. ``mean_lqr[episode, plant]`` is the paper's
    per-plant mean LQR cost (1/J) sum_t eta(t)."""

    scheme: str = ""
    kind: str = ""
    horizon_steps: int = 0
    x_threshold_m: float = 0.0
    theta_threshold_rad: float = 0.0
    histogram_range_log10: tuple[float, float] = (0.0, 0.0)
    fallen_cost: float = float("inf")

    @property
    def plant_steps(self) -> int:
        return int(self.mean_lqr.size * self.horizon_steps)

    def summary(self) -> dict[str, Any]:
        """Table II row and more: percentiles of the per-plant mean LQR cost, the failure
        rate FR = max(P(|x| > x_thr), P(|theta| > theta_thr)) over all steps, plants and
        episodes (paper Sec. IV-C), mean SINR over transmissions, packet accounting."""
        m = self.mean_lqr.ravel()
        samples = self.plant_steps
        gen = int(self.generated.sum())
        tx = int(self.tx_count.sum())
        upd = int(self.updates.sum())
        out = {
            "scheme": self.scheme,
            "kind": self.kind,
            "episodes": int(len(self.episodes)),
            "p99_mean_lqr": float(np.percentile(m, 99)),
            "median_mean_lqr": float(np.median(m)),
            "mean_mean_lqr": float(np.mean(m)),
            "max_mean_lqr": float(np.max(m)),
            "fallen_share": float(np.mean(m > self.fallen_cost)),
            "failure_rate": float(max(self.exceed_x.sum(), self.exceed_theta.sum()) / samples),
            "p_x_exceed": float(self.exceed_x.sum() / samples),
            "p_theta_exceed": float(self.exceed_theta.sum() / samples),
            "mean_sinr_db": float(self.sinr_db_sum.sum() / tx) if tx else float("nan"),
            "packets_generated": gen,
            "packets_delivered": int(self.delivered.sum()),
            "delivered_share": float(self.delivered.sum() / gen) if gen else float("nan"),
            "packets_dropped": int(self.dropped.sum()),
            "dropped_share": float(self.dropped.sum() / gen) if gen else float("nan"),
            "mean_age_ms": float(self.age_sum.sum() / upd) if upd else float("nan"),
            "elapsed_s": float(self.elapsed_s),
            "plant_steps_per_s": float(samples / self.elapsed_s) if self.elapsed_s else 0.0,
        }
        out.update({f"stat_{k}": v for k, v in self.stats.items()})
        return out


RENAMED_SUMMARY_KEYS: dict[str, str] = {"diverged_share": "fallen_share"}
"""Summary fields that runs and sweeps saved before had under another name: old -> new.
Deprecated, read until cosim 0.3 by :func:`upgraded_summary` (``cosim run --compare``, the
sweep plots); cosim writes the new names only."""


def upgraded_summary(row: Mapping[str, Any]) -> dict[str, Any]:
    """A saved summary row (``summary.json``'s schemes, a sweep table's row) with the fields
    of :data:`RENAMED_SUMMARY_KEYS` under their current names (values unchanged)."""
    return {RENAMED_SUMMARY_KEYS.get(k, k): v for k, v in row.items()}


def merge(scheme: str, kind: str, parts: Sequence[BatchResult], scenario: Scenario,
          elapsed_s: float) -> SimulationResult:
    """Join batch results (in episode order) into one :class:`SimulationResult`."""
    parts = sorted(parts, key=lambda p: int(p.episodes[0]))
    joined = {k: np.concatenate([getattr(p, k) for p in parts]) for k in _PER_EPISODE}
    stats: dict[str, Any] = {}
    for p in parts:
        for k, v in p.stats.items():
            stats[k] = stats.get(k, 0) + v
    traces = [p.trace for p in parts if p.trace is not None]
    tracks = [p.ap_track for p in parts if p.ap_track is not None]
    return SimulationResult(
        **joined,
        ap_track=np.concatenate(tracks) if len(tracks) == len(parts) else None,
        hist_x=np.sum([p.hist_x for p in parts], axis=0),
        hist_theta=np.sum([p.hist_theta for p in parts], axis=0),
        trace=Trace.concat(traces) if len(traces) == len(parts) else None,
        stats=stats,
        elapsed_s=elapsed_s,
        scheme=scheme,
        kind=kind,
        horizon_steps=scenario.horizon_steps,
        x_threshold_m=scenario.metrics.x_threshold_m,
        theta_threshold_rad=scenario.metrics.theta_threshold_rad,
        histogram_range_log10=scenario.metrics.histogram_range_log10,
        fallen_cost=scenario.metrics.fallen_cost,
    )
