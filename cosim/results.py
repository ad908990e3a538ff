"""What a simulation returns, and the numbers of the paper's Table II computed from it."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from cosim.scenario import Scenario


@dataclass
class Trace:
    """Per-step arrays of shape [episode, step, plant]: the cost, the power (mW, while
    transmitting; 0 when silent), the SINR (dB, NaN when silent; with K > 1 sub-bands the
    power-weighted mean of the linear SINRs of the used sub-bands, in dB), the buffer
    backlog (bits, after the TTI) and ``subbands``, the bit mask of the sub-bands a plant
    transmitted on (bit k: sub-band k; 1 with a single band; 0 when silent); ``states``
    [episode, step, state, plant] and ``inputs`` [episode, step, input, plant], the states
    named by ``state_names`` (the cart-pole's ``x`` and ``theta`` and its ``force`` also as
    attributes)."""

    eta: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    power_mw: np.ndarray
    sinr_db: np.ndarray
    backlog: np.ndarray
    subbands: np.ndarray
    state_names: tuple[str, ...] = ()

    @classmethod
    def empty(cls, e: int, j: int, n: int, n_states: int = 4, n_inputs: int = 1,
              state_names: tuple[str, ...] = ("x", "x_dot", "theta", "theta_dot")) -> Trace:
        arrays = {f.name: np.zeros((e, j, n)) for f in _ARRAYS}
        arrays["sinr_db"][:] = np.nan
        arrays["subbands"] = np.zeros((e, j, n), dtype=np.int64)
        arrays["states"] = np.zeros((e, j, n_states, n))
        arrays["inputs"] = np.zeros((e, j, n_inputs, n))
        return cls(**arrays, state_names=tuple(state_names))

    @classmethod
    def concat(cls, parts: Sequence[Trace]) -> Trace:
        return cls(**{f.name: np.concatenate([getattr(p, f.name) for p in parts])
                      for f in _ARRAYS}, state_names=parts[0].state_names)

    def state(self, name: str) -> np.ndarray:
        """The state called ``name``, [episode, step, plant]."""
        if name not in self.state_names:
            raise KeyError(f"no state {name!r} (states: {', '.join(self.state_names)})")
        return self.states[:, :, self.state_names.index(name)]

    @property
    def x(self) -> np.ndarray:
        """The cart position (the state named x)."""
        return self.state("x")

    @property
    def theta(self) -> np.ndarray:
        """The pole angle (the state named theta)."""
        return self.state("theta")

    @property
    def force(self) -> np.ndarray:
        """The first input (the cart-pole's force), [episode, step, plant]."""
        return self.inputs[:, :, 0]


_ARRAYS = [f for f in fields(Trace) if f.name != "state_names"]


@dataclass
class BatchResult:
    """Raw accumulators of one batch; per-episode arrays have the batch's episodes first."""

    episodes: np.ndarray
    mean_lqr: np.ndarray
    exceed: np.ndarray  # [episode, failure test]: samples with |x_f| > its threshold
    sinr_db_sum: np.ndarray
    tx_count: np.ndarray
    age_sum: np.ndarray
    updates: np.ndarray
    generated: np.ndarray
    delivered: np.ndarray
    dropped: np.ndarray
    hist: np.ndarray  # [failure test, bins + 2]: the |x_f| histogram of every sample
    trace: Trace | None
    stats: dict[str, Any]
    elapsed_s: float
    ap: np.ndarray
    sensor: np.ndarray
    ap_track: np.ndarray | None = None  # moving, traced: AP positions [E, U + 1, N, 2]


_PER_EPISODE = ("episodes", "mean_lqr", "exceed", "sinr_db_sum", "tx_count",
                "age_sum", "updates", "generated", "delivered", "dropped", "ap", "sensor")


@dataclass
class SimulationResult(BatchResult):
    """All episodes of one scheme. ``mean_lqr[episode, plant]`` is the paper's
    per-plant mean LQR cost (1/J) sum_t eta(t).

    What [`simulate`][cosim.engine.simulate] returns. Per-episode arrays have the episodes
    first, in order; [`summary`][cosim.results.SimulationResult.summary] is the Table II row.

    Attributes
    ----------
    scheme, kind : str
        The scheme's name in the scenario and its kind.
    episodes : numpy.ndarray
        The episode indices, [episode].
    mean_lqr : numpy.ndarray
        [episode, plant]: each plant's mean LQR cost over the horizon.
    generated, delivered, dropped : numpy.ndarray
        [episode, plant]: packets generated, delivered to the controller, dropped from a
        full buffer.
    trace : Trace or None
        Per-step arrays, when [`simulate`][cosim.engine.simulate] was asked for them.
    elapsed_s : float
        Wall time of the run.

    Examples
    --------
    >>> from cosim import load_scenario, simulate
    >>> sc = load_scenario("scenarios/n30.yaml", overrides=["horizon_steps=100"])
    >>> res = simulate(sc, "fixed", episodes=1, seed=3)
    >>> res.scheme, res.kind, res.mean_lqr.shape, res.trace is None
    ('fixed', 'fixed', (1, 30), True)
    """

    scheme: str = ""
    kind: str = ""
    horizon_steps: int = 0
    failure: tuple[tuple[str, float], ...] = ()  # (state, threshold) of each failure test
    histogram_range_log10: tuple[float, float] = (0.0, 0.0)
    fallen_cost: float = float("inf")

    @property
    def plant_steps(self) -> int:
        return int(self.mean_lqr.size * self.horizon_steps)

    def _test(self, state: str) -> int:
        names = [name for name, _ in self.failure]
        if state not in names:
            raise AttributeError(f"no failure test on state {state!r} (tests: {names})")
        return names.index(state)

    @property
    def x_threshold_m(self) -> float:
        """The cart-pole's |x| threshold (its failure test on state x)."""
        return self.failure[self._test("x")][1]

    @property
    def theta_threshold_rad(self) -> float:
        return self.failure[self._test("theta")][1]

    @property
    def exceed_x(self) -> np.ndarray:
        """Samples per episode with |x| over its threshold (the cart-pole's test on x)."""
        return self.exceed[:, self._test("x")]

    @property
    def exceed_theta(self) -> np.ndarray:
        return self.exceed[:, self._test("theta")]

    @property
    def hist_x(self) -> np.ndarray:
        """The |x| histogram (bins of ``histogram_range_log10``, under- and overflow)."""
        return self.hist[self._test("x")]

    @property
    def hist_theta(self) -> np.ndarray:
        return self.hist[self._test("theta")]

    def summary(self) -> dict[str, Any]:
        """Table II row and more: percentiles of the per-plant mean LQR cost, the failure
        rate FR = max(P(|x| > x_thr), P(|theta| > theta_thr)) over all steps, plants and
        episodes (paper Sec. IV-C; for any plant the max over its failure tests, each also
        as ``p_<state>_exceed``), mean SINR over transmissions, packet accounting."""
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
            "failure_rate": float(self.exceed.sum(axis=0).max() / samples) if self.failure
            else float("nan"),
            **{f"p_{name}_exceed": float(self.exceed[:, f].sum() / samples)
               for f, (name, _) in enumerate(self.failure)},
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
Deprecated, read until cosim 0.3 by [`upgraded_summary`][cosim.results.upgraded_summary] (``cosim
run --compare``, the sweep plots); cosim writes the new names only."""


def upgraded_summary(row: Mapping[str, Any]) -> dict[str, Any]:
    """A saved summary row (``summary.json``'s schemes, a sweep table's row) with the fields
    of [`RENAMED_SUMMARY_KEYS`][cosim.results.RENAMED_SUMMARY_KEYS] under their current names
    (values unchanged)."""
    return {RENAMED_SUMMARY_KEYS.get(k, k): v for k, v in row.items()}


def merge(scheme: str, kind: str, parts: Sequence[BatchResult], scenario: Scenario,
          elapsed_s: float) -> SimulationResult:
    """Join batch results (in episode order) into one
    [`SimulationResult`][cosim.results.SimulationResult]."""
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
        hist=np.sum([p.hist for p in parts], axis=0),
        trace=Trace.concat(traces) if len(traces) == len(parts) else None,
        stats=stats,
        elapsed_s=elapsed_s,
        scheme=scheme,
        kind=kind,
        horizon_steps=scenario.horizon_steps,
        failure=scenario.plant.failure_thresholds(scenario.metrics),
        histogram_range_log10=scenario.metrics.histogram_range_log10,
        fallen_cost=scenario.metrics.fallen_cost,
    )
