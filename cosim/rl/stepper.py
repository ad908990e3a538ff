"""The engine stepped one ms at a time: the core under every [`cosim.rl`][cosim.rl] environment.

The idea: the environments run cosim's own [`BatchSimulation`][cosim.engine.BatchSimulation] (its
SimPy event streams and compiled kernels; no second model of the physics) and stop its SimPy
environment between milliseconds. With one sub-slot per TTI every event of ms t happens at
SimPy time t, and ``env.run(until=t + 1)`` stops before any event of ms t + 1 (SimPy's stop
event is urgent), so one [`EpisodeStepper.step`][cosim.rl.stepper.EpisodeStepper.step] runs exactly
one ms of every episode: ADVANCE, SENSE, TTI, DECIDE, COST (docs/model.md#timeline). The powers of
the TTI are the agents' actions, handed to the engine by
[`ActionScheme`][cosim.rl.stepper.ActionScheme], an ordinary [`Scheme`][cosim.schemes.base.Scheme].

A batch holds E episode *slots*. Slot e plays episode ``first_episode + e`` first; every
episode is a function of (seed, episode index) and the actions alone (its draws come from
its own [`cosim.rng`][cosim.rng] streams, as in [`cosim.engine.simulate`][cosim.engine.simulate]).
When every slot ends at the same step (the horizon; always with one slot) the batch is drawn anew
for the next E episode indices. When only some end (a plant fell, ``terminate_on_fall``), each of
them is restarted in place with the next index: its rows of the packed state are replaced by those
of a fresh one-episode batch, its sensing phase shifted to the batch clock, its measurement
noise generator swapped (the rest of the current noise chunk redrawn from the new one), and
its plant state written back to x(0) right after the ADVANCE of its first ms (an observer on
the ``sampled`` signal): the episode then runs as it would from t = 0 (tests/test_rl.py
checks it against [`simulate`][cosim.engine.simulate]). That needs a channel that does not move
and no process noise (their draws follow the batch clock);
[`EpisodeStepper`][cosim.rl.stepper.EpisodeStepper] refuses the other cases when it is made.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from time import perf_counter
from typing import Any

import numpy as np

from cosim.engine import BatchSimulation
from cosim.kernels.layout import ACT_TIME, COST, GOT_TIME, PHASE, TX
from cosim.kernels.subband_sparse import heard_sparse
from cosim.radio import noise_power_mw
from cosim.results import BatchResult
from cosim.rl.observe import feature_names, observe, observe_heard
from cosim.scenario import Scenario
from cosim.schemes.base import Allocation, Scheme, SlotView
from cosim.sparse_medium import SparseMedium

CLOCK_MS = 2**40
"""The streams' horizon when slots restart in place (the batch clock outruns any episode)."""


class ActionScheme(Scheme):
    """The agents' powers (mW) and sub-band masks as a scheme:
    [`set`][cosim.rl.stepper.ActionScheme.set] stores an action, ``allocate`` hands it to the
    engine. A sensor transmits when its buffer holds data and its power is > 0 (power 0: silent)."""

    kind = "actions"

    def __init__(self, shape: tuple[int, int], subbands: int,
                 allocator: Any = None) -> None:
        super().__init__("actions", {})
        self.allocator = allocator  # a subband scheme whose masks the agents use
        self.power = np.zeros(shape)
        self.on = np.zeros(shape, dtype=bool)
        self.active = np.zeros(shape, dtype=bool)
        self.all_bands = (1 << subbands) - 1
        self.mask = np.full(shape, self.all_bands, dtype=np.int64) if subbands > 1 else None
        self.alloc = Allocation(self.power, self.active, subbands=self.mask)

    def set(self, power: np.ndarray, mask: np.ndarray | None = None) -> None:
        """The powers [E, N] (mW) and masks [E, N] (bit k: sub-band k; ``None``: every
        sub-band) of the next TTI; validated by the caller
        ([`cosim.rl.actions`][cosim.rl.actions])."""
        np.copyto(self.power, power)
        np.greater(self.power, 0.0, out=self.on)
        if self.mask is not None:
            self.mask[:] = self.all_bands if mask is None else mask

    def start_batch(self, medium: Any) -> None:
        if self.allocator is not None:
            self.allocator.start_batch(medium)

    def channel_changed(self, medium: Any) -> None:
        if self.allocator is not None:
            self.allocator.channel_changed(medium)

    def allocate(self, view: SlotView) -> Allocation:
        np.logical_and(view.nonempty, self.on, out=self.active)
        if self.allocator is not None and self.mask is not None:  # its sub-bands; it senses
            self.mask[:] = self.allocator.allocate(view).subbands  # the agents' powers next
            self.allocator.last = (self.power.copy(), self.mask.copy(), view.nonempty.copy())
        return self.alloc


class SteppedBatch(BatchSimulation):
    """A [`BatchSimulation`][cosim.engine.BatchSimulation] whose streams run for ``clock_ms`` ms and
    whose slots can be restarted in place ([`restart`][cosim.rl.stepper.SteppedBatch.restart], the
    module docstring)."""

    def __init__(self, scenario: Scenario, scheme: Scheme, seed: int, episodes: Sequence[int],
                 clock_ms: int) -> None:
        super().__init__(scenario, scheme, seed, episodes)
        self.steps = clock_ms
        if clock_ms > scenario.horizon_steps:  # shifted phases: any offset may be due
            self.sensing_offsets = frozenset(range(scenario.traffic.period_ms))
        self.pending: list[tuple[int, np.ndarray]] = []

    def x0_writer(self):
        """Observer on ``sampled``: the restarted slots' x(0), right after the ADVANCE of
        their first ms (registered before the streams, so it runs before SENSE)."""
        x = self.state.x
        while True:
            yield self.sampled.event
            for e, x0 in self.pending:
                x[:, e] = x0
            self.pending.clear()

    def restart(self, e: int, episode: int) -> None:
        """Slot ``e`` plays ``episode`` from the next ms on, as from t = 0."""
        fresh = BatchSimulation(self.sc, self.scheme, self.seed, [episode])
        st, fs, t0 = self.state, fresh.state, self.ms_done
        st.plant_f[:, e] = fs.plant_f[:, 0]
        st.plant_i[:, e] = fs.plant_i[:, 0]
        # due when (t - t0) mod T = phase, i.e. t mod T = (phase + t0) mod T
        st.plant_i[PHASE, e] = (fs.plant_i[PHASE, 0] + t0) % self.sc.traffic.period_ms
        st.plant_i[GOT_TIME, e] = t0
        st.plant_i[ACT_TIME, e] = t0  # the ages of information count from the restart
        st.aoi[e], st.dl_both[:, e] = 0, 0.0
        st.nonempty[e] = False
        st.ring_x[e], st.ring_t[e] = 0.0, 0
        st.delay_x[:, :, e], st.delay_i[:, :, e] = 0.0, 0
        st.meter_f[e], st.meter_i[e] = 0.0, 0
        self.used[e] = 0
        self.setup.episodes[e] = episode
        self.medium.gain[e] = fresh.medium.gain[0]
        if isinstance(self.medium, SparseMedium) and isinstance(fresh.medium, SparseMedium):
            self.medium.index[e] = fresh.medium.index[0]  # the new episode's neighbour lists
            self.medium.dropped[e] = fresh.medium.dropped[0]
        placed, fresh_placed = self.setup.downlink_gain, fresh.setup.downlink_gain
        if placed is not None and fresh_placed is not None:  # placed actuators' own links
            placed[e] = fresh_placed[0]
        for name in ("downlink_index", "downlink_dropped"):  # the sparse medium's downlink
            mine, theirs = getattr(self.setup, name), getattr(fresh.setup, name)
            if mine is not None and theirs is not None:
                mine[e] = theirs[0]
        self.medium.set_gain(self.medium.gain)
        meas = self.measurement
        if meas.active:  # the new generator's first draws at the new episode's first ms
            g = fresh.measurement.gens[0]
            meas.gens[e] = g
            rows = meas.start + meas.steps - t0
            if rows > 0:
                meas.chunk[meas.steps - rows:, e] = g.random((rows, *meas.chunk.shape[2:]))
        self.pending.append((e, fs.x[:, 0].copy()))


@dataclass
class StepOutcome:
    """One ms of every slot: ``obs[e, n, f]`` for the next decision (after any restart),
    ``cost[e, n]`` the LQR cost of the ms, ``fallen[e, n]`` (cost > ``metrics.fallen_cost``
    with ``terminate_on_fall``: terminated), ``truncated[e, n]`` (the other plants of an
    ended slot), ``ended[e]``; for the ended slots ``final_obs`` (their last observation),
    ``episode`` and ``length`` (ms) and ``mean_lqr[e, n]`` (the engine's mean-cost sum over
    the episode divided by its length: ``simulate``'s ``mean_lqr`` at the horizon)."""

    obs: np.ndarray
    cost: np.ndarray
    fallen: np.ndarray
    truncated: np.ndarray
    ended: np.ndarray
    final_obs: np.ndarray | None
    episode: np.ndarray
    length: np.ndarray
    mean_lqr: np.ndarray | None


class EpisodeStepper:
    """E episode slots of ``scenario`` stepped one ms at a time (the module docstring).
    ``terminate_on_fall``: a slot ends when one of its plants falls (its cost exceeds
    ``metrics.fallen_cost``); else only at ``horizon_steps``. ``autoreset``: ended slots
    start their next episode at once (else the batch stops:
    [`reset`][cosim.rl.stepper.EpisodeStepper.reset] again). When all slots reach the horizon
    together (always with ``terminate_on_fall=False``) the batch's
    [`BatchResult`][cosim.results.BatchResult] is kept in ``last_batch``: the accumulators
    [`cosim.engine.simulate`][cosim.engine.simulate] merges into its result (Table II's numbers).

    Parameters
    ----------
    scenario : Scenario
        The loaded scenario.
    episodes : int
        Episode slots E, stepped together.
    terminate_on_fall : bool
        A slot ends when one of its plants falls.
    autoreset : bool, default True
        Ended slots start their next episode at once.
    allocator : optional
        The allocator of a ``kind: subband`` scheme that picks the sub-bands (the RL
        environments' ``subbands_from``); default: the agents' masks, or every sub-band.

    Raises
    ------
    ValueError
        ``episodes`` < 1, or ``terminate_on_fall`` with several episodes on a scenario whose
        draws follow the batch clock (fading over time, process noise, motion, short packets).
    """

    def __init__(self, scenario: Scenario, episodes: int, terminate_on_fall: bool,
                 autoreset: bool = True, allocator: Any = None) -> None:
        if episodes < 1:
            raise ValueError(f"episodes must be >= 1, got {episodes}")
        self.sc = scenario
        self.episodes, self.subnetworks = episodes, scenario.deployment.subnetworks
        self.horizon_steps, self.subbands = scenario.horizon_steps, scenario.radio.subbands
        self.classes = bool(scenario.deployment.classes)  # the observation's class column
        self.features = feature_names(self.subbands, self.classes)
        self.terminate_on_fall = terminate_on_fall
        self.fallen_cost = scenario.metrics.fallen_cost
        self.in_place = terminate_on_fall and episodes > 1
        if self.in_place:
            ch, pl = scenario.channel, scenario.plant
            if not (ch.fading_model == "static" or ch.fading != "rayleigh") or \
                    max(pl.per_state("process_noise_std")) > 0 or \
                    scenario.deployment.mobility.moving or scenario.deployment.classes or \
                    scenario.radio.link_model != "shannon":
                raise ValueError(
                    "terminate_on_fall=True with episodes > 1 restarts a fallen episode in "
                    "place, which needs channel.fading_model: static, "
                    "plant.process_noise_std: 0, deployment.mobility.model: static, no "
                    "deployment.classes and radio.link_model: shannon (their draws and "
                    "motion follow the batch clock); give terminate_on_fall=False (every "
                    "episode then runs to horizon_steps)")
        self.autoreset = autoreset
        self.scheme = ActionScheme((self.episodes, self.subnetworks), self.subbands, allocator)
        self.sim: SteppedBatch | None = None
        self.last_batch: BatchResult | None = None  # of the last batch that ran to J together
        self.over = False
        radio = scenario.radio  # the noise of one sub-band, k T (B / K) F (cosim.radio)
        self.noise_mw = noise_power_mw(radio.subband_hz, radio.noise_figure_db,
                                       radio.temperature_k)

    # ---- episodes ------------------------------------------------------------------------
    def reset(self, seed: int, first_episode: int = 0) -> np.ndarray:
        """Slots 0 .. E-1 play episodes ``first_episode`` .. ``first_episode + E - 1`` of
        ``seed``; returns the first observation [E, N, F]."""
        self.seed, self.next_episode = int(seed), int(first_episode)
        self._draw()
        self.over = False
        return self.observe()

    def _draw(self) -> None:
        eps = list(range(self.next_episode, self.next_episode + self.episodes))
        self.next_episode += self.episodes
        clock = CLOCK_MS if self.in_place else self.horizon_steps
        self.sim = SteppedBatch(self.sc, self.scheme, self.seed, eps, clock)
        self.sim.start([SteppedBatch.x0_writer] if self.in_place else [])
        self.drawn_at = perf_counter()
        self.now = 0
        self.t0 = np.zeros(self.episodes, dtype=np.int64)
        self.episode = np.asarray(eps, dtype=np.int64)
        self.scheme.set(np.zeros((self.episodes, self.subnetworks)))

    def observe(self) -> np.ndarray:
        """The features of every agent for the next decision, [E, N, F]
        ([`cosim.rl.observe`][cosim.rl.observe])."""
        sim = self.sim
        assert sim is not None  # reset() draws it
        st, gain = sim.state, sim.medium.gain
        out = np.empty((self.episodes, self.subnetworks, len(self.features)))
        gain4 = gain if gain.ndim == 4 else gain[..., None]
        if isinstance(sim.medium, SparseMedium):  # the kept links plus the background
            heard = np.empty((self.episodes, self.subnetworks, self.subbands))
            heard_sparse(gain4, sim.medium.index, sim.medium.dropped, self._band_powers(sim),
                         sim.medium.noise_mw, heard)
            observe_heard(st.plant_f, st.plant_i, heard, self.now, self.t0, out)
        else:
            observe(st.plant_f, st.plant_i, gain4, self.scheme.power, sim.used,
                    self.subbands > 1, sim.medium.noise_mw, self.now, self.t0, out)
        if self.classes:  # each agent's class index (cosim.rl.observe, feature 5)
            out[..., -1] = sim.classes
        return out

    def _band_powers(self, sim: SteppedBatch) -> np.ndarray:
        """p[e, m, k]: the last TTI's power of each transmitting sensor on each sub-band, split
        evenly over its mask (the engine's rule, cosim/kernels/subband_medium.py)."""
        tx = sim.state.plant_i[TX] != 0
        if self.subbands == 1:
            return np.where(tx, self.scheme.power, 0.0)[..., None]
        on = ((sim.used[..., None] >> np.arange(self.subbands)) & 1).astype(bool)
        share = self.scheme.power / np.maximum(on.sum(axis=-1), 1)
        return np.where(on & tx[..., None], share[..., None], 0.0)

    def global_state(self) -> np.ndarray:
        """The centralised critic's state of each slot: every agent's features, [E, N F]."""
        return self.observe().reshape(self.episodes, -1)

    # ---- one ms --------------------------------------------------------------------------
    def step(self, power: np.ndarray, mask: np.ndarray | None = None) -> StepOutcome:
        """Run one ms of every slot with the powers ``power[e, n]`` (mW) and sub-band masks
        ``mask[e, n]`` (K > 1; ``None``: every sub-band), then restart the slots that
        ended. The arguments must be valid ([`cosim.rl.actions`][cosim.rl.actions] checks them)."""
        sim = self.sim
        if sim is None or self.over:
            raise RuntimeError("reset() must be called before step()" if sim is None else
                               "the episode is over: call reset() before step()")
        self.scheme.set(power, mask)
        self.now += 1
        sim.env.run(until=self.now)  # one sub-slot per TTI: ms t is SimPy time t
        if sim.ms_done != self.now:
            raise RuntimeError(f"the event streams stalled at ms {sim.ms_done}")
        cost = sim.state.eta.copy()
        length = self.now - self.t0
        ended = length >= self.horizon_steps
        if self.terminate_on_fall:
            fallen = cost > self.fallen_cost
            ended |= fallen.any(axis=1)
        else:
            fallen = np.zeros(cost.shape, dtype=bool)
        # the plants of an ended slot that did not fall are cut short: truncated
        truncated = ended[:, None] & ~fallen
        obs = self.observe()
        if not ended.any():
            return StepOutcome(obs, cost, fallen, truncated, ended, None, self.episode,
                               length, None)
        mean = sim.state.plant_f[COST] / length[:, None]  # the engine's mean-cost sum
        episode = self.episode.copy()
        if sim.steps == self.horizon_steps == self.now:  # all at the horizon: simulate's result
            self.last_batch = sim.result(perf_counter() - self.drawn_at)
        if not self.autoreset:
            self.over = True
            return StepOutcome(obs, cost, fallen, truncated, ended, obs, episode, length, mean)
        if ended.all():
            self._draw()
        else:
            for e in np.flatnonzero(ended):
                sim.restart(int(e), self.next_episode)
                self.episode[e] = self.next_episode
                self.t0[e] = self.now
                self.next_episode += 1
        return StepOutcome(self.observe(), cost, fallen, truncated, ended, obs, episode,
                           length, mean)
