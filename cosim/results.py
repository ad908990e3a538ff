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
    attributes); the ages of information (int, ms) at the controller and at the actuator
    after each TTI's decision (docs/model.md#aoi), and ``downlink_sinr_db`` the SINR of each
    command sent over the air (dB; NaN when none was sent, always with the ideal downlink).

    A ``thin`` trace (``simulate(trace="thin")``, what the map of a large hall needs) holds only
    ``eta`` and ``power_mw``; its other arrays have no steps (shape [episode, 0, ...]), so its
    memory is 16 bytes per plant-step instead of about 100 for the cart-pole."""

    eta: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    power_mw: np.ndarray
    sinr_db: np.ndarray
    backlog: np.ndarray
    subbands: np.ndarray
    aoi_controller_ms: np.ndarray
    aoi_actuator_ms: np.ndarray
    downlink_sinr_db: np.ndarray
    state_names: tuple[str, ...] = ()
    thin: bool = False

    @classmethod
    def empty(cls, e: int, j: int, n: int, n_states: int = 4, n_inputs: int = 1,
              state_names: tuple[str, ...] = ("x", "x_dot", "theta", "theta_dot"),
              thin: bool = False) -> Trace:
        """A trace of ``j`` steps of ``e`` episodes of ``n`` plants, to be filled in (all of it,
        or with ``thin`` only ``eta`` and ``power_mw``)."""
        rest = 0 if thin else j  # the steps of the arrays a thin trace leaves out
        arrays = {f.name: np.zeros((e, rest, n)) for f in _ARRAYS}
        arrays["eta"], arrays["power_mw"] = np.zeros((e, j, n)), np.zeros((e, j, n))
        arrays["sinr_db"][:] = np.nan
        arrays["downlink_sinr_db"][:] = np.nan
        for name in ("subbands", "aoi_controller_ms", "aoi_actuator_ms"):
            arrays[name] = np.zeros((e, rest, n), dtype=np.int64)
        arrays["states"] = np.zeros((e, rest, n_states, n))
        arrays["inputs"] = np.zeros((e, rest, n_inputs, n))
        return cls(**arrays, state_names=tuple(state_names), thin=thin)

    @classmethod
    def concat(cls, parts: Sequence[Trace]) -> Trace:
        """The traces of consecutive batches as one (episodes first)."""
        return cls(**{f.name: np.concatenate([getattr(p, f.name) for p in parts])
                      for f in _ARRAYS}, state_names=parts[0].state_names, thin=parts[0].thin)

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


_ARRAYS = [f for f in fields(Trace) if f.name not in ("state_names", "thin")]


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
    # The optional accumulators below, like the optional set-up arrays of
    # cosim.episodes.BatchSetup, are one dataclass field each (None where the feature is off):
    # field declarations of the same shape, not logic written twice.
    # age of information (cosim/kernels/ages.py): [episode, (sum, sum, max, max) at the
    # controller and the actuator], and the ages' counts [controller | actuator, age]
    aoi: np.ndarray | None = None
    aoi_hist: np.ndarray | None = None
    uplink_errors: np.ndarray | None = None  # [episode, plant]: uplink packets not decoded
    # over the air only (None with the ideal downlink): [episode, plant] commands sent and
    # lost, [episode] the sum of the commands' SINRs in dB
    downlink_sent: np.ndarray | None = None
    downlink_errors: np.ndarray | None = None
    downlink_sinr_db_sum: np.ndarray | None = None
    # subnetwork classes only (None without): [episode, plant] each plant's class and
    # [episode, class, failure test] its class's exceedance counts
    classes: np.ndarray | None = None
    class_exceed: np.ndarray | None = None
    # [class, controller | actuator, age]: each class's age counts (their sum: ``aoi_hist``)
    class_aoi_hist: np.ndarray | None = None
    # [episode, class]: the SINR in dB of each class's transmissions summed, and their count
    class_sinr_db_sum: np.ndarray | None = None
    class_tx_count: np.ndarray | None = None


_PER_EPISODE = ("episodes", "mean_lqr", "exceed", "sinr_db_sum", "tx_count",
                "age_sum", "updates", "generated", "delivered", "dropped", "ap", "sensor")
_PER_EPISODE_OPTIONAL = ("aoi", "uplink_errors", "downlink_sent", "downlink_errors",
                         "class_sinr_db_sum", "class_tx_count",
                         "downlink_sinr_db_sum", "classes", "class_exceed")


def hist_ages(counts: np.ndarray) -> dict[str, float]:
    """Mean, p99 and max of the ages of information whose counts are ``counts[side, age]``
    (side 0: at the controller, 1: at the actuator; ages in ms, docs/model.md#aoi), exactly
    as the per-episode sums and maxima give them over all plants."""
    out: dict[str, float] = {}
    for row, side in enumerate(("controller", "actuator")):
        c = counts[row]
        total = int(c.sum())
        seen = np.flatnonzero(c)
        nan = float("nan")
        out[f"mean_aoi_{side}_ms"] = float(np.arange(len(c)) @ c / total) if total else nan
        out[f"p99_aoi_{side}_ms"] = hist_percentile(c, 99)
        out[f"max_aoi_{side}_ms"] = float(seen[-1]) if len(seen) else nan
    return out


def hist_percentile(counts: np.ndarray, q: float) -> float:
    """The ``q``-th percentile of the integers whose counts are ``counts[v]`` (v = 0, 1, ...),
    with numpy's default linear interpolation (``np.percentile`` of the expanded values)."""
    total = int(counts.sum())
    if total == 0:
        return float("nan")
    pos = q / 100.0 * (total - 1)
    lo = int(np.floor(pos))
    cum = np.cumsum(counts)
    v_lo = int(np.searchsorted(cum, lo, side="right"))  # the value at sorted index lo
    v_hi = int(np.searchsorted(cum, min(lo + 1, total - 1), side="right"))
    return float(v_lo + (pos - lo) * (v_hi - v_lo))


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
    over_the_air: bool = False
    class_names: tuple[str, ...] = ()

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
            **self._aoi_summary(),
            **(self._downlink_summary() if self.over_the_air else {}),
            "elapsed_s": float(self.elapsed_s),
            "plant_steps_per_s": float(samples / self.elapsed_s) if self.elapsed_s else 0.0,
        }
        out.update({f"stat_{k}": v for k, v in self.stats.items()})
        return out

    def class_summaries(self) -> dict[str, dict[str, Any]]:
        """Each subnetwork class's metrics (``deployment.classes``; empty without): over the
        plants of that class in every episode, the percentiles of the mean LQR cost, the
        fallen share, the failure rate (each test with the class's own threshold), the
        packet accounting and the plant count; [`summary`][cosim.results.SimulationResult.summary]
        is over all plants."""
        if self.classes is None or self.class_exceed is None:
            return {}
        out: dict[str, dict[str, Any]] = {}
        for c, name in enumerate(self.class_names):
            mine = self.classes == c
            m = self.mean_lqr[mine]
            plants = int(mine.sum())
            samples = plants * self.horizon_steps
            gen, dlv = int(self.generated[mine].sum()), int(self.delivered[mine].sum())
            drop = int(self.dropped[mine].sum())
            exceed = self.class_exceed[:, c].sum(axis=0)
            nan = float("nan")
            row: dict[str, Any] = {
                "class": name,
                "plants": plants,
                "p99_mean_lqr": float(np.percentile(m, 99)) if plants else nan,
                "median_mean_lqr": float(np.median(m)) if plants else nan,
                "mean_mean_lqr": float(np.mean(m)) if plants else nan,
                "max_mean_lqr": float(np.max(m)) if plants else nan,
                "fallen_share": float(np.mean(m > self.fallen_cost)) if plants else nan,
                "failure_rate": float(exceed.max() / samples) if samples and len(exceed)
                else nan,
                **{f"p_{t}_exceed": float(exceed[f] / samples) if samples else nan
                   for f, (t, _) in enumerate(self.failure)},
                "packets_generated": gen,
                "packets_delivered": dlv,
                "delivered_share": dlv / gen if gen else nan,
                "packets_dropped": drop,
                "dropped_share": drop / gen if gen else nan,
            }
            if self.class_tx_count is not None and self.class_sinr_db_sum is not None:
                tx = int(self.class_tx_count[:, c].sum())
                row["mean_sinr_db"] = float(self.class_sinr_db_sum[:, c].sum() / tx) if tx \
                    else nan
            if self.class_aoi_hist is not None:
                row.update(hist_ages(self.class_aoi_hist[c]))
            if self.uplink_errors is not None and self.over_the_air:
                row["uplink_errors"] = int(self.uplink_errors[mine].sum())
            if self.downlink_errors is not None:
                row["downlink_errors"] = int(self.downlink_errors[mine].sum())
            out[name] = row
        return out

    def _aoi_summary(self) -> dict[str, float]:
        """The ages of information over every plant and TTI (docs/model.md#aoi): mean, p99
        (from their exact counts) and max, at the controller and at the actuator."""
        if self.aoi is None or self.aoi_hist is None:
            return {}
        samples = self.plant_steps
        out = {}
        for side, (s_col, m_col, row) in {"controller": (0, 2, 0), "actuator": (1, 3, 1)}.items():
            out[f"mean_aoi_{side}_ms"] = float(self.aoi[:, s_col].sum() / samples)
            out[f"p99_aoi_{side}_ms"] = hist_percentile(self.aoi_hist[row], 99)
            out[f"max_aoi_{side}_ms"] = float(self.aoi[:, m_col].max())
        return out

    def _downlink_summary(self) -> dict[str, float | int]:
        """The downlink over the air: commands sent, lost (and their share), the mean SINR
        of the commands in dB, and the uplink packets not decoded."""
        assert self.downlink_sent is not None and self.downlink_errors is not None
        assert self.downlink_sinr_db_sum is not None and self.uplink_errors is not None
        sent, lost = int(self.downlink_sent.sum()), int(self.downlink_errors.sum())
        return {
            "uplink_errors": int(self.uplink_errors.sum()),
            "downlink_commands": sent,
            "downlink_errors": lost,
            "downlink_error_share": lost / sent if sent else float("nan"),
            "mean_downlink_sinr_db": float(self.downlink_sinr_db_sum.sum() / sent) if sent
            else float("nan"),
        }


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
    joined: dict[str, Any] = {
        k: np.concatenate([getattr(p, k) for p in parts]) for k in _PER_EPISODE}
    for k in _PER_EPISODE_OPTIONAL:  # None in results stored before they existed
        got = [getattr(p, k) for p in parts]
        joined[k] = np.concatenate(got) if all(g is not None for g in got) else None
    aoi_hists = [p.aoi_hist for p in parts]
    class_aoi = [p.class_aoi_hist for p in parts]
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
        aoi_hist=None if any(h is None for h in aoi_hists)
        else np.sum([h for h in aoi_hists if h is not None], axis=0),
        class_aoi_hist=None if any(h is None for h in class_aoi)
        else np.sum([h for h in class_aoi if h is not None], axis=0),
        trace=Trace.concat(traces) if len(traces) == len(parts) else None,
        stats=stats,
        elapsed_s=elapsed_s,
        scheme=scheme,
        kind=kind,
        horizon_steps=scenario.horizon_steps,
        failure=scenario.plant.failure_thresholds(scenario.metrics),
        histogram_range_log10=scenario.metrics.histogram_range_log10,
        fallen_cost=scenario.metrics.fallen_cost,
        over_the_air=scenario.radio.downlink == "over_the_air",
        class_names=tuple(c.name for c in scenario.deployment.classes),
    )
