"""The co-simulation engine: interacting SimPy event streams whose events run compiled batch
kernels ([`cosim.kernels`][cosim.kernels]) over a batch of E episodes x N subnetworks.

What is simulated. Time is counted in ticks of 1/I ms (I = the scheme's sub-slots per TTI;
the TTI is the 1 ms plant step, numerology mu = 0: a shorter TTI is expressed as sub-slots).
Six streams (SimPy processes) hand over to each other through recurring events
([`RecurringEvent`][cosim.engine.RecurringEvent]); within one integer millisecond t each does its
work once:

* plant      ADVANCE  x(t) = A x(t-1) + B u(t-1) + w(t-1)  (paper eq. (1)), fires ``sampled``;
             later COST  eta(t) = x(t)'Q x(t) + u(t)'R u(t) and the sample's metrics,
             fires ``costed``, then a Timeout to ms t + 1
* actuator   ACTUATE  (loop delay d >= 1 only) u(t) = -K x~ (eq. (2)) from the newest packet
             delivered in TTI t - d, else u(t) = u(t-1) (held), fires ``actuated``
* sensors    SENSE    every T ms (per-plant phase) x(t) + measurement noise into the FIFO
             buffers of L packets, fires ``sensed``
* radio      TTI      for each sub-slot j (a Timeout of one tick): the channel state's gains
             of TTI t, the scheme's powers, the shared medium's SINR (eq. (5)), the buffers
             drain B log2(1 + SINR) x duration bits; fires ``slot`` per sub-slot and
             ``tti_done`` after the last (``radio.link_model: finite_blocklength``: each
             completed packet is then received with probability 1 - epsilon,
             cosim/kernels/link.py)
* downlink   DOWNLINK (``radio.downlink: over_the_air`` only) after the uplink's sub-slots,
             the access points with a new command send it to their actuators in the last
             ``radio.downlink_share`` of the TTI (cosim/kernels/downlink.py); a lost command
             leaves the force held; fires ``downlinked``
* decision   DECIDE   the newest packet delivered in TTI t (any sub-slot) whose command
             reached the actuator: with d = 0 it sets u(t) = -K x~ at once (the paper's
             loop), with d >= 1 it waits d ms in the delay queue; then the age of information
             of TTI t (cosim/kernels/ages.py); fires ``decided``

What each stream waits on is the only thing the loop delay d = ``plant.control_delay_ms``
changes, and it is all in one table, [`TIMELINE`][cosim.engine.TIMELINE]:

    stream     waits on (d = 0)   waits on (d >= 1)
    plant/cost decided            sensed
    actuator   (not started)      sampled
    sensors    sampled            actuated
    radio      sensed             costed
    downlink   tti_done           tti_done     (over the air only)
    decision   tti_done           tti_done     (over the air: downlinked)

so a millisecond runs ADVANCE, SENSE, TTI, DECIDE, COST with d = 0 (the force decided in
TTI t acts over [t, t + 1) and eta(t) counts it), and ADVANCE, ACTUATE, SENSE, COST, TTI,
DECIDE with d >= 1. A scheme sees the newest cost computed before its TTI: eta(t) for
d >= 1, eta(t-1) for d = 0 (eta(-1) = x(0)'Q x(0)). A packet completed in any sub-slot of
TTI t counts as delivered in TTI t: the plant is a 1 ms discrete-time model, so its force
changes only at millisecond boundaries. In a round-robin sub-slot only its owner's buffer
is touched. The timeline and its sources: docs/model.md#timeline.

Each step above is one call of a compiled kernel over the [episode, subnetwork] batch (no
Python loop over plants or episodes; the Python work per event is O(1)). Trace, progress
and any other observer are separate processes that wait on the same signals: the hot path
has no ``if trace``. Episodes are independent given their random streams ([`cosim.rng`][cosim.rng]),
so results do not depend on batching or on the process count.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Sequence
from functools import lru_cache
from time import perf_counter
from typing import Any, TypeVar

import numpy as np
import simpy

from cosim import kernels, plant_plugin
from cosim.episodes import NoiseSource, UniformBlocks, draw_setup
from cosim.fading import ChannelState
from cosim.kernels import layout
from cosim.medium import RadioMedium
from cosim.mobility import Motion
from cosim.moving_lists import MovingLists
from cosim.plant import PlantModel, build_plant, lqr_cost
from cosim.radio import dbm_to_mw, noise_power_mw
from cosim.results import BatchResult, SimulationResult, Trace, merge
from cosim.rng import Stream, counter_keys
from cosim.scenario import TTI_MS, Scenario, ScenarioError, SchemeSpec
from cosim.scenario.classes import class_plants
from cosim.schemes import (
    Allocation,
    Scheme,
    SchemeFailure,
    SlotView,
    check_allocation,
    make_scheme,
)
from cosim.sizing import medium_choice
from cosim.sparse_medium import SparseMedium

TIMELINE: dict[str, tuple[str | None, str]] = {
    # stream:   (waits on with d = 0, waits on with d >= 1); None: not started
    "cost": ("decided", "sensed"),
    "actuator": (None, "sampled"),
    "sensors": ("sampled", "actuated"),
    "radio": ("sensed", "costed"),
    "downlink": ("tti_done", "tti_done"),  # radio.downlink: over_the_air only
    "decision": ("tti_done", "tti_done"),
}
"""The loop delay's wiring of the streams: what each waits on within a millisecond."""

OVER_THE_AIR = {"decision": "downlinked"}
"""With ``radio.downlink: over_the_air`` the decision waits on the downlink instead (with the
ideal downlink the downlink stream is not started)."""

SIGNALS = ("sampled", "actuated", "sensed", "costed", "slot", "tti_done", "downlinked",
           "decided")
"""The recurring events the streams fire (and observers may wait on)."""


def wiring(delay: int, over_the_air: bool = False) -> dict[str, str | None]:
    """The [`TIMELINE`][cosim.engine.TIMELINE] column of a loop delay of ``delay`` ms: stream ->
    signal; ``over_the_air``: with the downlink's stream
    ([`OVER_THE_AIR`][cosim.engine.OVER_THE_AIR]), else without it."""
    out = {stream: waits[0 if delay == 0 else 1] for stream, waits in TIMELINE.items()}
    if over_the_air:
        out.update(OVER_THE_AIR)
    else:
        out["downlink"] = None
    return out


@lru_cache(maxsize=8)
def _histogram_bins(lo: float, hi: float, bins: int) -> tuple[np.ndarray, np.ndarray]:
    """Edges and cell table of the log10 histograms
    ([`cosim.kernels.histogram`][cosim.kernels.histogram]), made once per process."""
    edges = kernels.histogram_edges(lo, hi, bins)
    return edges, kernels.histogram_table(edges)


class RecurringEvent:
    """A recurring event of one stream: ``event`` is its next occurrence (wait on it with
    ``yield signal.event``), ``fire`` triggers it and opens the next one. An occurrence
    nobody waits for is not scheduled at all (observers cost nothing when absent)."""

    __slots__ = ("env", "event")

    def __init__(self, env: simpy.Environment) -> None:
        self.env = env
        self.event = env.event()

    def fire(self, value: Any = None) -> None:
        ev = self.event
        if ev.callbacks:
            self.event = self.env.event()
            ev.succeed(value)


class BatchState:
    """The state of a batch in the packed arrays the kernels work on
    ([`cosim.kernels.layout`][cosim.kernels.layout] names their rows), with named views:

    - ``plant_f[row, e, n]`` (float): the cost ``eta`` and the controller's ``eta_view`` of
      it, the mean-cost sum, the head packet's bits left, the last ``sinr``; the plant state
      ``x`` (n rows), the controller's newest state ``x_view``, the inbox (newest delivered
      state) and the inputs ``u`` (m rows);
    - ``plant_i[row, e, n]`` (int): buffer head and ``count``, dropped / generated /
      delivered packets, the inbox flag and sampling time, the sensing phase, ``tx``;
    - ``ring_x[e, n, L, n_states]``, ``ring_t[e, n, L]``: each buffer's L packets (state,
      time);
    - ``delay_x``, ``delay_i``: the decisions waiting d ms (loop delay d >= 1);
    - ``meter_f[e, col]``, ``meter_i[e, col]``: per-episode meters (SINR dB sum, age sum,
      downlink SINR dB sum; transmissions, updates, the failure tests' exceedances);
      ``hist[F, bins + 2]``: the |x_f| counts of the F failure tests;
    - ``dl_sinr[e, n]``: the downlink SINR of this TTI's commands (0: none sent), ``dl_last``
      each access point's last one;
      ``aoi[e, col]``: the age-of-information sums and maxima, ``aoi_hist[class, 2, steps + 1]`` the
      ages' counts at the controller and at the actuator (cosim/kernels/ages.py).
    """

    def __init__(self, e: int, n: int, capacity: int, delay: int, bins: int,
                 states: int = 4, inputs: int = 1, failures: int = 2, steps: int = 1,
                 classes: int = 0) -> None:
        xv0, got0, u0, rows = layout.plant_rows(states, inputs)
        self.plant_f = np.zeros((rows, e, n))
        self.plant_i = np.zeros((layout.PLANT_I_ROWS, e, n), dtype=np.int64)
        self.nonempty = np.zeros((e, n), dtype=bool)
        self.ring_x = np.zeros((e, n, capacity, states))
        self.ring_t = np.zeros((e, n, capacity), dtype=np.int64)
        slots = max(delay, 1)
        self.delay_x = np.zeros((slots, states, e, n))
        self.delay_i = np.zeros((slots, 2, e, n), dtype=np.int64)
        self.meter_f = np.zeros((e, layout.METER_F_COLS))
        self.dl_both = np.zeros((2, e, n))
        self.dl_sinr, self.dl_last = self.dl_both[0], self.dl_both[1]
        self.aoi = np.zeros((e, 4), dtype=np.int64)
        # [class (one without classes), controller | actuator, age] + the older ones
        self.aoi_hist = np.zeros((max(1, classes), 2, steps + 1), dtype=np.int64)
        # with C subnetwork classes, each class's exceedance counts follow: EXCEED0 + F (1 + c) + f
        self.meter_i = np.zeros((e, layout.EXCEED0 + failures * (1 + classes)), dtype=np.int64)
        self.hist = np.zeros((failures, bins + 2), dtype=np.int64)
        f, i = self.plant_f, self.plant_i
        self.x, self.u = f[layout.X0:xv0], f[u0:rows]
        self.eta, self.eta_view = f[layout.ETA], f[layout.ETAV]
        self.x_view, self.sinr = f[xv0:got0], f[layout.SINR]
        self.count, self.tx = i[layout.COUNT], i[layout.TX]
        self.got_time, self.delivered = i[layout.GOT_TIME], i[layout.DELIVERED]
        self.lost = i[layout.LOST]
        self.act_time = i[layout.ACT_TIME]

    @property
    def buffers(self) -> tuple[np.ndarray, ...]:
        """The group of arrays the buffer and radio kernels take (cosim/kernels/buffers.py):
        (plant_f, plant_i, nonempty, ring_x, ring_t)."""
        return self.plant_f, self.plant_i, self.nonempty, self.ring_x, self.ring_t

    @property
    def meters(self) -> tuple[np.ndarray, np.ndarray]:
        """The per-episode meters as the radio kernels take them: (meter_f, meter_i)."""
        return self.meter_f, self.meter_i

    def backlog_bits(self, packet_bits: float | np.ndarray) -> np.ndarray:
        """Bits waiting in each buffer (``packet_bits``: one size, or each plant's [E, N])."""
        return np.where(self.count > 0,
                        self.plant_f[layout.HEAD_BITS] + (self.count - 1) * packet_bits, 0.0)


_Batch = TypeVar("_Batch", bound="BatchSimulation")  # a subclass' observers take the subclass


class BatchSimulation:
    """One batch of episodes of one scheme, wired as interacting SimPy processes."""

    # the recurring events of SIGNALS, made by start()
    sampled: RecurringEvent
    actuated: RecurringEvent
    sensed: RecurringEvent
    costed: RecurringEvent
    slot: RecurringEvent
    tti_done: RecurringEvent
    downlinked: RecurringEvent
    decided: RecurringEvent

    def __init__(self, scenario: Scenario, scheme: Scheme, seed: int, episodes: Sequence[int],
                 trace: bool | str = False, progress: Callable[[float], None] | None = None
                 ) -> None:
        self.sc, self.scheme, self.seed = scenario, scheme, seed
        self.steps = scenario.horizon_steps
        self.subslots = scheme.subslots
        self.progress = progress
        moving = scenario.deployment.mobility.moving  # the motion makes the gains, not the setup
        setup = draw_setup(scenario, seed, episodes, static_channel=not moving)
        self.setup = setup
        e, n = len(episodes), scenario.deployment.subnetworks
        self.shape = (e, n)
        met = scenario.metrics
        self.model: PlantModel = build_plant(scenario.plant, met)
        self.model_vec = layout.pack_model(self.model)
        # subnetwork classes (docs/model.md#subnetwork-classes): each plant's own model vector
        # [e, n, :] (its class's, the class index appended), period and packet size
        self.classes = setup.classes
        self.class_models: tuple[PlantModel, ...] = ()
        if setup.classes is not None:
            self.class_models = tuple(build_plant(p, met) for p in class_plants(
                scenario.deployment, scenario.plant, met))
            vecs = np.stack([np.append(layout.pack_model(m), c)
                             for c, m in enumerate(self.class_models)])
            self.model_vec = np.ascontiguousarray(vecs[setup.classes])
        classes_n = max(1, len(self.class_models))  # [episode, class]: the classes' SINR meters
        self.class_sinr_db = np.zeros((e, classes_n))
        self.class_tx = np.zeros((e, classes_n), dtype=np.int64)
        self.edges, self.table = _histogram_bins(*met.histogram_range_log10, met.histogram_bins)
        radio = scenario.radio
        self.p_max_mw = float(dbm_to_mw(radio.p_max_dbm))
        self.subbands = radio.subbands  # K; each sub-band B / K with the noise k T (B / K) F
        mob = scenario.deployment.mobility
        noise = noise_power_mw(radio.subband_hz, radio.noise_figure_db, radio.temperature_k)
        index, dropped = setup.index, setup.dropped  # the sparse medium's lists
        self.motion: Motion | None = None  # moving subnetworks: their gains every update_ms
        if mob.moving and index is not None:  # on the sparse medium: lists that follow them
            lists = MovingLists(scenario, seed, episodes, setup.layouts, noise, bool(trace))
            self.motion, index, dropped = lists, lists.index, lists.dropped
        elif mob.moving:
            self.motion = Motion(scenario, seed, episodes, setup.layouts, bool(trace))
        large = setup.large_scale if self.motion is None else self.motion.large()
        static = setup.gain if self.motion is None else large
        self.channel = ChannelState(scenario.channel, large, static, seed, episodes,
                                    1e-3 * TTI_MS, self.subbands, self.motion, mob.speed_mps)
        gain = self.channel.gain_at(0)
        assert gain is not None  # every fading model has gains at TTI 0
        self.medium: RadioMedium = (
            RadioMedium(gain, noise, radio.subband_hz)
            if index is None or dropped is None else
            SparseMedium(gain, index, dropped, noise, radio.subband_hz))
        self.packet_bits = float(8 * scenario.traffic.packet_bytes)
        self.plant_bits = np.full((e, n), self.packet_bits) if setup.packet_bytes is None \
            else 8.0 * setup.packet_bytes  # each plant's packet size in bits
        # the TTI's split (docs/model.md#tti-split): over the air, the downlink has its last
        # downlink_share, the uplink's sub-slots the rest
        self.over_the_air = radio.downlink == "over_the_air"
        uplink_ms = TTI_MS * (1.0 - radio.downlink_share) if self.over_the_air else TTI_MS
        self.radio_vec = np.array([self.medium.noise_mw, radio.subband_hz,
                                   1e-3 * uplink_ms / self.subslots, self.packet_bits])
        # the finite-blocklength link (cosim/kernels/link.py): its per-episode draw words
        self.fbl = radio.link_model == "finite_blocklength"
        self.link_keys = (counter_keys(seed, episodes, Stream.LINK_ERROR) if self.fbl
                          else np.zeros((e, 4), dtype=np.uint64))
        self.link = (self.radio_vec, self.fbl, self.link_keys, self.plant_bits)  # radio group
        plant = scenario.plant
        self.measurement = UniformBlocks(seed, episodes, n, Stream.MEASUREMENT,
                                         plant.per_state("measurement_noise"))
        self.process = NoiseSource(seed, episodes, n, Stream.PROCESS, "normal",
                                   plant.per_state("process_noise_std"), step_major=True)
        # the downlink's group (cosim/kernels/downlink.py): radio vector, link model, draws
        self.dl_max_mw = float(dbm_to_mw(radio.downlink_power_dbm))
        self.dl_power = np.full((e, n), self.dl_max_mw)  # the fixed power, unless the scheme's
        # downlink_power: uplink (docs/model.md#downlink): each access point at the largest
        # power its sensor had in the TTI's sub-slots, at most dl_max_mw (github
        # abodedaniel/CADIC, static_infactory_env_wCartPole.py, lines 914, 929)
        self.dl_follows = self.over_the_air and radio.downlink_power == "uplink"
        self.ul_power = np.zeros((e, n))
        self.dl_mask = np.ones((e, n), dtype=np.int64)  # K = 1: the one band
        self.downlink_link = (
            np.array([self.medium.noise_mw, radio.subband_hz,
                      1e-3 * TTI_MS * radio.downlink_share, 8.0 * radio.downlink_packet_bytes]),
            self.fbl, counter_keys(seed, episodes, Stream.DOWNLINK_ERROR) if self.over_the_air
            and self.fbl else np.zeros((e, 4), dtype=np.uint64))
        self.last_alloc: Allocation | None = None  # the uplink's last decision of the TTI
        self.delay = scenario.plant.control_delay_ms
        self.waits_on = wiring(self.delay, self.over_the_air)
        classes = len(self.class_models)  # per-class exceedance columns follow the overall
        st = BatchState(e, n, scenario.traffic.buffer_packets, self.delay, met.histogram_bins,
                        self.model.n_states, self.model.n_inputs, len(self.model.failure),
                        self.steps, classes)
        self.state = st
        st.x[:] = setup.x0
        st.plant_i[layout.PHASE] = setup.phase
        st.plant_f[layout.HEAD_BITS] = self.plant_bits
        st.eta[:] = lqr_cost(self.model, st.x, st.u)  # eta(-1): x(0), no force yet
        for c, m in enumerate(self.class_models):  # each plant's own Q, R
            st.eta[:] = np.where(setup.classes == c, lqr_cost(m, st.x, st.u), st.eta)
        self.sensing_offsets = frozenset(int(v) for v in np.unique(setup.phase))
        # K > 1: the mask each plant transmitted with in the last sub-slot, and "every band"
        self.used = np.zeros((e, n), dtype=np.int64)
        self.all_bands = np.full((e, n), (1 << self.subbands) - 1, dtype=np.int64)
        self.trace = Trace.empty(e, self.steps, n, self.model.n_states, self.model.n_inputs,
                                 self.model.states, thin=trace == "thin") if trace else None
        self._no_noise = (np.zeros((1, 1, self.model.n_states, 1)), 0)  # a noise that is off
        self.plugin = None  # a plant from a plugin: (dynamics, step, parameters)
        if plant_plugin.is_plugin(plant.dynamics):
            cls, params, _ = plant_plugin.load(plant.dynamics, plant.parameters)
            self.plugin = (plant.dynamics, cls.step, params)

    # ---- the event streams (each waits on what TIMELINE says for this loop delay) -------
    def plant_process(self):
        """The plant samples every 1 ms: ADVANCE to x(t), then, once the signal of its row in
        [`TIMELINE`][cosim.engine.TIMELINE] has fired, the COST of ms t; then a Timeout to the next
        ms."""
        st, plant_f, model, ticks = self.state, self.state.plant_f, self.model_vec, self.subslots
        cost_after = self.signal("cost")
        process, has_w = self.process, self.process.active
        no_w = self._no_noise
        plant_bits, edges, table = plant_f.view(np.int64), self.edges, self.table
        advance = kernels.advance if self.plugin is None else self._plugin_advance
        cost = kernels.cost
        if self.classes is not None:
            advance, cost = kernels.advance_each, kernels.cost_each
        for t in range(self.steps):
            if t:
                yield self.env.timeout(t * ticks - self.env.now)
                w, row = process.block(t - 1) if has_w else no_w
                advance(plant_f, model, w, row, has_w)
            self.sampled.fire(t)
            yield cost_after.event
            cost(plant_f, plant_bits, model, st.meter_i, st.hist, edges, table)
            self.ms_done = t + 1
            self.costed.fire(t)

    def _plugin_advance(self, plant_f: np.ndarray, model: np.ndarray, w: np.ndarray, row: int,
                        has_w: bool) -> None:
        """ADVANCE of a plant from a plugin: its step over the batch, x_next = f(x, u, params)
        on [episodes, subnetworks, states] views (checked: x's shape), then the noise, bounds
        and wrap of [`settle`][cosim.kernels.plant.settle]."""
        assert self.plugin is not None
        name, step, params = self.plugin
        n, m = self.model.n_states, self.model.n_inputs
        u0 = layout.X0 + 3 * n
        x = plant_f[layout.X0:layout.X0 + n].transpose(1, 2, 0)
        u = plant_f[u0:u0 + m].transpose(1, 2, 0)
        nxt = plant_plugin.check_step(name, step, x, u, params)
        kernels.settle(plant_f, nxt, model, w, row, has_w)

    def actuator_process(self):
        """(d >= 1) ACTUATE: the decision of TTI t - d sets the force of ms t."""
        st, d, model = self.state, self.delay, self.model_vec
        after, actuate = self.signal("actuator"), kernels.actuate
        if self.classes is not None:
            actuate = kernels.actuate_each
        for t in range(self.steps):
            yield after.event
            if t >= d:
                actuate(st.plant_f, st.delay_x, st.delay_i, t, d, model, st.meter_f, st.meter_i,
                        st.act_time)
            self.actuated.fire(t)

    def sensor_process(self):
        """SENSE: the sensors due at t (phase t mod T) enqueue their noisy states."""
        st = self.state
        period = self.sc.traffic.period_ms
        offsets = self.sensing_offsets
        meas, noisy, no_noise = self.measurement, self.measurement.active, self._no_noise
        after, enqueue = self.signal("sensors"), kernels.enqueue
        bits, lower, width = self.packet_bits, meas.lower, meas.width
        if self.classes is not None:  # each plant's own period and packet size
            yield from self._class_sensors(after, meas, noisy, no_noise)
            return
        for t in range(self.steps):
            yield after.event
            if t % period in offsets:
                noise, row = meas.block(t) if noisy else no_noise
                enqueue(st.buffers, t, period, noise, row, noisy, lower, width, bits)
            self.sensed.fire(t)

    def _class_sensors(self, after, meas, noisy, no_noise):
        """SENSE with subnetwork classes: plant (e, n) senses when t mod its period is its
        phase, its packet of its own size."""
        st, enqueue = self.state, kernels.enqueue_each
        assert self.setup.period is not None
        period, bits = self.setup.period, self.plant_bits
        for t in range(self.steps):
            yield after.event
            noise, row = meas.block(t) if noisy else no_noise
            enqueue(st.buffers, t, period, noise, row, noisy, meas.lower, meas.width, bits)
            self.sensed.fire(t)

    def radio_process(self):
        """The TTI of every ms, split into the scheme's sub-slots (Timeouts of 1 tick),
        through the shared medium; ``slot`` fires after each sub-slot, ``tti_done`` after
        the TTI."""
        st, subslots, scheme = self.state, self.subslots, self.scheme
        medium, channel = self.medium, self.channel
        after = self.signal("radio")
        subslot: Callable = kernels.subslot
        view = SlotView(0, 0, st.nonempty, st.eta, st.eta_view, medium, self.p_max_mw,
                        self.setup.episodes, self.seed, st,
                        self.packet_bits if self.classes is None else self.plant_bits)
        feedback = scheme.FEEDBACK  # the per-TTI copy of the delivered counts, when read
        delivered_before = st.delivered.copy()
        buffers, link, meters = st.buffers, self.link, st.meters
        slot, tti_done = self.slot, self.tti_done
        multi = self.subbands > 1  # K co-channel sets (cosim/kernels/subband_medium.py)
        subband_slot: Callable = kernels.subslot_subbands
        used, all_bands = self.used, self.all_bands
        if isinstance(medium, SparseMedium):  # the neighbour lists' kernels
            subslot, subband_slot = _sparse_kernels(medium)  # (cosim/kernels/sparse_medium.py)
        for t in range(self.steps):
            yield after.event
            if t:  # t = 0: the gains are the medium's from __init__
                gain = channel.gain_at(t)
                if gain is not None:  # the fading moved (cosim/fading.py)
                    medium.set_gain(gain)
                    scheme.channel_changed(medium)
            if feedback:
                view.delivered_last = st.delivered - delivered_before
                delivered_before[:] = st.delivered
                view.lost_last = st.lost.astype(bool)
                st.lost[:] = 0
            if self.dl_follows:
                self.ul_power[:] = 0.0
            for j in range(subslots):
                if j:
                    yield self.env.timeout(1)
                view.t, view.subslot = t, j
                try:
                    alloc = scheme.allocate(view)
                    if t == 0:  # the first decisions of a batch: shapes, dtypes, ranges
                        check_allocation(alloc, self.shape, self.p_max_mw, self.subbands,
                                     self.dl_max_mw)
                except Exception as exc:  # noqa: BLE001 - the scheme's fault, named
                    raise SchemeFailure.of(scheme, t, exc) from exc
                if self.dl_follows:  # the power of the TTI's senders (before the drain
                    # empties the buffers that ``active`` may be a view of), for their commands
                    np.maximum(self.ul_power, np.where(alloc.active & st.nonempty,
                                                       alloc.power_mw, 0.0), out=self.ul_power)
                if multi:
                    if feedback and alloc.subbands is not None:  # for sinr_db_subbands
                        view.last = (medium.gain, alloc.power_mw, alloc.subbands,
                                     st.nonempty & alloc.active)
                    mask = all_bands if alloc.subbands is None else alloc.subbands
                    subband_slot(buffers, link, meters, medium.gain,
                                 (alloc.power_mw, mask, alloc.active, alloc.isolated), used,
                                 t * subslots + j)
                else:
                    subslot(buffers, link, meters, medium.gain,
                            (alloc.power_mw, alloc.active, alloc.isolated,
                             -1 if alloc.only is None else alloc.only), t * subslots + j)
                slot.fire(alloc)
            self.last_alloc = alloc
            tti_done.fire(t)

    def downlink_process(self):
        """(``radio.downlink: over_the_air``) DOWNLINK after each TTI's uplink: the access
        points with a new command send it on the sub-bands of their uplink's last sub-slot at
        the scenario's power (``radio.downlink_power: uplink``: their sensor's power of the
        TTI; the scheme's ``Allocation.downlink_power_mw`` before either); a lost
        command clears the inbox flag, so the decision keeps the force."""
        st, medium, after = self.state, self.medium, self.signal("downlink")
        downlink, link = kernels.downlink, self.downlink_link
        e, n = self.shape
        multi = self.subbands > 1
        # placed actuators: their own links (docs/model.md#actuators), else the uplink's
        # matrix read the other way (the actuator sits with its sensor)
        placed = self.setup.downlink_gain
        if isinstance(medium, SparseMedium):  # the neighbour lists' downlink
            yield from self._sparse_downlink(after, placed)
            return
        for t in range(self.steps):
            yield after.event
            power, mask, isolated = self._downlink_decision(self.last_alloc)
            both = medium.gain if placed is None else placed
            gain = both if multi else both.reshape(e, n, n, 1)
            downlink(st.plant_i, st.dl_both, st.meter_f, gain, power, mask, isolated, link, t)
            self.downlinked.fire(t)

    def _downlink_decision(self, alloc: Allocation | None
                           ) -> tuple[np.ndarray, np.ndarray, bool]:
        """The downlink's powers, sub-band masks and isolation of the TTI whose uplink ended
        with ``alloc`` ([`downlink_process`][cosim.engine.BatchSimulation.downlink_process])."""
        assert alloc is not None  # the radio stream decided this TTI
        power = self.dl_power if alloc.downlink_power_mw is None else alloc.downlink_power_mw
        if self.dl_follows and alloc.downlink_power_mw is None:  # the uplink's power
            power = np.minimum(self.ul_power, self.dl_max_mw)
        mask = self.dl_mask
        if self.subbands > 1:
            mask = self.all_bands if alloc.subbands is None else alloc.subbands
        # the no-interference benchmark isolates the downlink too; a round-robin sub-slot's
        # isolation (its one transmitter) is the uplink's only: the commands share the band
        return power, mask, alloc.isolated and alloc.only is None

    def _sparse_downlink(self, after: RecurringEvent, placed: np.ndarray | None
                         ) -> Generator[Any, Any, None]:
        """The downlink stream on the sparse medium (cosim/kernels/downlink.py,
        ``downlink_sparse``): with the actuators at their sensors the uplink's lists read the
        other way, their current gains (the fading's), and the uplink's dropped links summed
        by transmitter; placed actuators: their own lists
        ([`cosim.neighbours.actuator_lists`][cosim.neighbours.actuator_lists])."""
        st, medium, link, setup = self.state, self.medium, self.downlink_link, self.setup
        assert isinstance(medium, SparseMedium) and setup.downlink_dropped is not None
        downlink = kernels.downlink_sparse
        multi = self.subbands > 1
        for t in range(self.steps):
            yield after.event
            power, mask, isolated = self._downlink_decision(self.last_alloc)
            gain, index = (medium.gain, medium.index) if placed is None else \
                (placed, setup.downlink_index)
            lists = (gain if multi else gain[..., None], index, setup.downlink_dropped,
                     placed is None)
            downlink(st.plant_i, st.dl_both, st.meter_f, lists, power, mask, isolated, link, t)
            self.downlinked.fire(t)

    def decision_process(self):
        """DECIDE after each TTI: its newest delivered state sets the force (d = 0) or waits
        in the delay queue (d >= 1)."""
        st, d, model = self.state, self.delay, self.model_vec
        after, decide, ages = self.signal("decision"), kernels.decide, kernels.ages
        cls = (np.zeros(self.shape, dtype=np.int64) if self.classes is None
               else np.ascontiguousarray(self.classes, dtype=np.int64))
        if self.classes is not None:
            decide = kernels.decide_each
        for t in range(self.steps):
            yield after.event
            decide(st.plant_f, st.plant_i, st.delay_x, st.delay_i, t, d, model, st.meter_f,
                   st.meter_i)
            ages(st.plant_i, st.aoi, st.aoi_hist, t, cls)
            self.decided.fire(t)

    def signal(self, stream: str) -> RecurringEvent:
        """The signal ``stream`` waits on at this loop delay
        ([`TIMELINE`][cosim.engine.TIMELINE])."""
        name = self.waits_on[stream]
        if name is None:
            raise ValueError(f"the {stream} stream does not run at a loop delay of {self.delay}")
        return getattr(self, name)

    # ---- observers -----------------------------------------------------------------------
    def trace_plant(self, tr: Trace) -> Generator[Any, Any, None]:
        """Records every ms's state, force and cost in ``tr`` (on ``costed``; a thin trace:
        the cost only)."""
        st = self.state
        for t in range(self.steps):
            yield self.costed.event
            tr.eta[:, t] = st.eta
            if not tr.thin:
                tr.states[:, t] = st.x.transpose(1, 0, 2)
                tr.inputs[:, t] = st.u.transpose(1, 0, 2)

    def trace_ages(self, tr: Trace) -> Generator[Any, Any, None]:
        """Records every TTI's ages of information (and, over the air, the downlink SINR of
        its commands) in ``tr`` (on ``decided``)."""
        st = self.state
        for t in range(self.steps):
            yield self.decided.event
            tr.aoi_controller_ms[:, t] = t - st.got_time
            tr.aoi_actuator_ms[:, t] = t - st.act_time
            if self.over_the_air:
                with np.errstate(divide="ignore"):
                    tr.downlink_sinr_db[:, t] = np.where(
                        st.dl_sinr > 0, 10.0 * np.log10(np.where(st.dl_sinr > 0, st.dl_sinr, 1.0)),
                        np.nan)

    def trace_radio(self, tr: Trace) -> Generator[Any, Any, None]:
        """Records in ``tr`` each TTI's largest transmit power, the SINR of its last
        transmission and the backlog after it (on every ``slot``; the last one ends the TTI; a
        thin trace: the power only)."""
        st = self.state
        for t in range(self.steps):
            power = np.zeros(self.shape)
            sinr_db = np.full(self.shape, np.nan)
            bands = np.zeros(self.shape, dtype=np.int64)
            for _ in range(self.subslots):
                alloc = yield self.slot.event
                tx = st.tx.astype(bool)
                power = np.maximum(power, np.where(tx, alloc.power_mw, 0))
                if tr.thin:
                    continue
                with np.errstate(divide="ignore"):
                    sinr_db = np.where(tx, 10.0 * np.log10(st.sinr), sinr_db)
                bands |= self.used if self.subbands > 1 else st.tx
            tr.power_mw[:, t] = power
            if tr.thin:
                continue
            tr.sinr_db[:, t] = sinr_db
            tr.subbands[:, t] = bands
            tr.backlog[:, t] = st.backlog_bits(self.packet_bits if self.classes is None
                                               else self.plant_bits)

    def class_radio(self) -> Generator[Any, Any, None]:
        """(subnetwork classes) Each class's transmissions and the sum of their SINRs in dB,
        per episode, after every sub-slot (``class_sinr_db[e, c]``, ``class_tx[e, c]``)."""
        st, classes = self.state, np.ascontiguousarray(self.classes, dtype=np.int64)
        for _ in range(self.steps * self.subslots):
            yield self.slot.event
            kernels.class_sinr(st.plant_f, st.plant_i, classes, self.class_sinr_db,
                               self.class_tx)

    def progress_process(self, progress: Callable[[float], None]
                         ) -> Generator[Any, Any, None]:
        """Reports finished fractions of the horizon to ``progress`` about 50 times per
        batch."""
        tick = max(1, self.steps // 50)
        for t in range(tick, self.steps + 1, tick):
            yield self.env.timeout(t * self.subslots - self.env.now)
            progress(tick / self.steps)

    # ---- running ------------------------------------------------------------------------
    def start(self: _Batch, observers: Sequence[Callable[[_Batch], Generator]] = ()
              ) -> simpy.Environment:
        """Make the SimPy environment and start the streams without running it: the caller
        advances it ([`run`][cosim.engine.BatchSimulation.run] to the end; [`cosim.rl`][cosim.rl]
        one ms at a time with ``env.run(until=(t + 1) * I)``, which stops before any event of ms t +
        1). Each of ``observers`` is called with this simulation and returns a generator: a process
        started before the streams, which may wait on their signals (``sampled``,
        ``actuated``, ``sensed``, ``costed``, ``slot``, ``tti_done``, ``decided``) and read
        the state; the trace and progress are such observers."""
        env = self.env = simpy.Environment()
        for name in SIGNALS:
            setattr(self, name, RecurringEvent(env))
        self.scheme.start_batch(self.medium)
        # observers and consumers first: every stream waits before the plant's first event
        if self.trace is not None:
            env.process(self.trace_plant(self.trace))
            env.process(self.trace_radio(self.trace))
            if not self.trace.thin:
                env.process(self.trace_ages(self.trace))
        if self.classes is not None:  # each class's SINRs (after every sub-slot)
            env.process(self.class_radio())
        if self.progress is not None:
            env.process(self.progress_process(self.progress))
        for observer in observers:
            env.process(observer(self))
        env.process(self.decision_process())
        if self.waits_on["actuator"] is not None:
            env.process(self.actuator_process())
        if self.waits_on["downlink"] is not None:
            env.process(self.downlink_process())
        env.process(self.radio_process())
        env.process(self.sensor_process())
        env.process(self.plant_process())
        self.ms_done = 0
        return env

    def run(self, observers: Sequence[Callable[[BatchSimulation], Generator]] = ()
            ) -> BatchResult:
        """Run the batch to its horizon (``observers``:
        [`start`][cosim.engine.BatchSimulation.start])."""
        start = perf_counter()
        self.start(observers).run()
        if self.ms_done != self.steps:  # a stream waited for an event nobody fired
            raise RuntimeError(f"the event streams stalled after {self.ms_done} of {self.steps} ms")
        return self.result(perf_counter() - start)

    def result(self, elapsed_s: float) -> BatchResult:
        """The batch's accumulators after its J ms (``elapsed_s``: the time it took)."""
        st = self.state
        return BatchResult(
            episodes=self.setup.episodes,
            mean_lqr=st.plant_f[layout.COST] / self.steps,
            exceed=st.meter_i[:, layout.EXCEED0:layout.EXCEED0 + len(self.model.failure)].copy(),
            classes=None if self.classes is None else self.classes.copy(),
            class_exceed=None if self.classes is None else st.meter_i[
                :, layout.EXCEED0 + len(self.model.failure):].reshape(
                    self.shape[0], len(self.class_models), len(self.model.failure)).copy(),
            sinr_db_sum=st.meter_f[:, layout.SINR_DB_SUM].copy(),
            tx_count=st.meter_i[:, layout.TX_COUNT].copy(),
            age_sum=st.meter_f[:, layout.AGE_SUM].copy(),
            updates=st.meter_i[:, layout.UPDATES].copy(),
            aoi=st.aoi.copy(),
            aoi_hist=st.aoi_hist.sum(axis=0),
            class_aoi_hist=None if self.classes is None else st.aoi_hist.copy(),
            class_sinr_db_sum=None if self.classes is None else self.class_sinr_db.copy(),
            class_tx_count=None if self.classes is None else self.class_tx.copy(),
            uplink_errors=st.plant_i[layout.UL_ERRORS].copy(),
            downlink_sent=st.plant_i[layout.DL_SENT].copy() if self.over_the_air else None,
            downlink_errors=st.plant_i[layout.DL_ERRORS].copy() if self.over_the_air else None,
            downlink_sinr_db_sum=st.meter_f[:, layout.DL_SINR_DB_SUM].copy()
            if self.over_the_air else None,
            hist=st.hist.copy(),
            generated=st.plant_i[layout.GENERATED].copy(),
            delivered=st.plant_i[layout.DELIVERED].copy(),
            dropped=st.plant_i[layout.DROPPED].copy(),
            trace=self.trace,
            stats=self.scheme.stats(),
            elapsed_s=elapsed_s,
            ap=np.stack([lay.ap for lay in self.setup.layouts]),
            sensor=np.stack([lay.sensor for lay in self.setup.layouts]),
            ap_track=None if self.motion is None or self.motion.track is None
            else np.stack(self.motion.track, axis=1),
        )


def _sparse_kernels(medium: SparseMedium) -> tuple[Callable, Callable]:
    """The sparse medium's radio kernels with its neighbour lists bound, called as the dense
    kernels are."""
    from cosim.kernels.sparse_medium import subslot_sparse, subslot_sparse_subbands

    index, dropped = medium.index, medium.dropped

    def single(buffers, link, meters, gain, decision, tick):
        subslot_sparse(buffers, link, meters, (gain, index, dropped), decision, tick)

    def multi(buffers, link, meters, gain, decision, used, tick):
        subslot_sparse_subbands(buffers, link, meters, (gain, index, dropped), decision, used,
                                tick)

    return single, multi


def sparse_refusal(spec: SchemeSpec, cls: type[Scheme] | None = None
                   ) -> tuple[str, str] | None:
    """(key, why) if ``spec`` cannot run on the sparse medium, else ``None``: its class (``cls``,
    or the one ``spec.kind`` resolves to), or a sub-band scheme's allocator or power, does not
    declare ``sparse`` in its ``MEDIA``
    ([`Scheme.media_refusal`][cosim.schemes.base.Scheme.media_refusal]). Every built-in
    declares it (MPR solves within each interference neighbourhood, docs/mpr.md#sparse; the
    sub-band allocators run on the neighbour graph, cosim/kernels/subband_sparse.py); a plugin
    is dense only unless it declares it: it may read ``medium.gain`` as [E, M, N(, K)], which
    the sparse medium lays out as [E, N, slot(, K)]."""
    from cosim.schemes import scheme_class

    scheme = cls if cls is not None else scheme_class(spec.kind)
    refused = scheme.media_refusal(spec.params, "sparse")
    if refused is None:
        return None
    return f"schemes.{spec.name}.{refused[0]}", refused[1]


def _run_batch(args: tuple[type, Scenario, SchemeSpec, int, list[int], bool | str]
               ) -> BatchResult:
    """One batch in a worker process; its progress goes to the parent (episodes done)."""
    from cosim.workers import report_progress

    batch_class, scenario, spec, seed, episodes, trace = args
    scheme = make_scheme(spec.name, spec.kind, spec.params)
    return batch_class(scenario, scheme, seed, episodes, trace,
                       _scaled(report_progress, len(episodes))).run()


DEFAULT_BATCH = 100

SINGLE_BAND_ONLY = ("mpr",)
"""Scheme kinds that work on one band (K = 1); with K > 1 MPR is the ``mpr`` power of a
``subband`` scheme, solved within each co-channel set."""


def _scaled(progress: Callable[[float], None], k: int) -> Callable[[float], None]:
    """A batch reports fractions of its horizon; the caller counts episodes."""
    return lambda f: progress(f * k)


def check_runnable(scenario: Scenario, spec: SchemeSpec, cls: type[Scheme] | None = None
                   ) -> None:
    """[`ScenarioError`][cosim.scenario.ScenarioError] if the scheme cannot run on the scenario's
    radio: a single-band-only scheme with K > 1 sub-bands, a sub-band scheme with K = 1, a
    scheme that reads the whole gain matrix on the sparse medium, or the downlink over the air
    there with moving subnetworks (the downlink's lists are the episode's; static ones run,
    docs/model.md#sparse-interference). ``cls``: the scheme's class when it is not the one
    ``spec.kind`` names by import (an instance given to [`simulate`][cosim.engine.simulate])."""
    if scenario.radio.subbands > 1 and spec.kind in SINGLE_BAND_ONLY:
        raise ScenarioError(scenario.source, f"schemes.{spec.name}",
                            f"a {spec.kind} scheme works on one band: with sub-bands use "
                            "kind: subband, power: mpr (MPR within each co-channel set), or "
                            "run it with radio.subbands: 1")
    if scenario.radio.subbands == 1 and spec.kind == "subband":
        raise ScenarioError(scenario.source, f"schemes.{spec.name}",
                            "a subband scheme needs radio.subbands >= 2")
    medium, why = medium_choice(scenario)
    refused = sparse_refusal(spec, cls) if medium == "sparse" else None
    if refused is not None:
        raise ScenarioError(scenario.source, refused[0],
                            f"{refused[1]}, which the sparse medium does not hold ({why}); set "
                            "radio.interference.medium: dense")
    placed = scenario.deployment.actuator_distance_m is not None
    if placed and scenario.radio.downlink != "over_the_air":
        raise ScenarioError(scenario.source, "deployment.actuator_distance_m",
                            "placed actuators receive the commands over the air: set "
                            "radio.downlink: over_the_air (or leave actuator_distance_m out)")
    if placed and (scenario.deployment.mobility.moving or (
            scenario.channel.fading_model != "static" and scenario.channel.fading != "none")):
        raise ScenarioError(scenario.source, "deployment.actuator_distance_m",
                            "placed actuators keep the episode's static links: they need "
                            "deployment.mobility.model: static and channel.fading_model: static")
    if medium == "sparse" and scenario.radio.downlink == "over_the_air" and \
            scenario.deployment.mobility.moving:
        raise ScenarioError(scenario.source, "radio.interference.medium",
                            "the downlink over the air on the sparse medium keeps the episode's "
                            f"lists ({why}): it needs static subnetworks; set medium: dense")


def scheme_spec(scenario: Scenario, scheme: str | SchemeSpec | type[Scheme] | Scheme
                ) -> tuple[SchemeSpec, Scheme | None]:
    """The validated spec of ``scheme`` (and the instance itself when one was given): the
    name of one of ``scenario``'s schemes, a [`SchemeSpec`][cosim.scenario.SchemeSpec], a
    [`Scheme`][cosim.schemes.base.Scheme] subclass (its default parameters) or an instance.
    [`ScenarioError`][cosim.scenario.ScenarioError] (one line, the key) for anything unusable."""
    from cosim.registry import PluginError
    from cosim.schema import FieldError
    from cosim.schemes import scheme_class

    source = scenario.source
    if isinstance(scheme, str):
        return scenario.scheme(scheme), None
    if isinstance(scheme, Scheme):
        cls = type(scheme)
        spec = SchemeSpec(scheme.name, f"{cls.__module__}:{cls.__qualname__}", scheme.params)
        instance: Scheme | None = scheme
    elif isinstance(scheme, type) and issubclass(scheme, Scheme):
        name = str(getattr(scheme, "kind", None) or scheme.__name__)
        spec = SchemeSpec(name, f"{scheme.__module__}:{scheme.__qualname__}", {})
        instance = None
    elif isinstance(scheme, SchemeSpec):
        spec, instance = scheme, None
    else:
        raise ScenarioError(source, "scheme", "must be a scheme's name, a SchemeSpec, a "
                            f"Scheme subclass or instance, not {type(scheme).__name__}")
    key = f"schemes.{spec.name}"
    try:
        cls = type(instance) if instance is not None else scheme_class(spec.kind)
        params = cls.validate_params(dict(spec.params), key)
    except PluginError as exc:
        raise ScenarioError(source, f"{key}.kind", exc.message) from None
    except FieldError as exc:
        raise ScenarioError(source, exc.key, exc.message) from None
    return SchemeSpec(spec.name, spec.kind, params), instance


def simulate(scenario: Scenario, scheme: str | SchemeSpec | type[Scheme] | Scheme,
             episodes: int | None = None,
             seed: int | None = None, trace: bool | str = False, first_episode: int = 0,
             batch_size: int = DEFAULT_BATCH, jobs: int = 1,
             progress: Callable[[float], None] | None = None,
             batch_class: type | None = None, client: Any = None) -> SimulationResult:
    """Simulate ``episodes`` episodes of one scheme of ``scenario``: ``scheme`` is the name
    of one of its schemes, a spec, a [`Scheme`][cosim.schemes.base.Scheme] subclass or an
    instance ([`scheme_spec`][cosim.engine.scheme_spec]; with ``jobs`` > 1 each worker makes its own
    from the class's import path, so the class must be importable there).

    Episode i (for i = first_episode, ...) is a function of (scenario, seed, i) only:
    the result is the same for any ``batch_size``, any number of worker processes
    ``jobs`` and on any Dask cluster (``client``). ``progress`` receives finished
    fractions of an episode as they complete.
    Returns a [`SimulationResult`][cosim.results.SimulationResult] with ``mean_lqr[episode, plant]``
    and, when ``trace`` is true, per-step arrays of shape [episode, step, plant].
    ``batch_class`` runs the batches (default [`BatchSimulation`][cosim.engine.BatchSimulation]; a
    subclass may add observers or replace a stream).

    Parameters
    ----------
    scenario : Scenario
        The loaded scenario ([`load_scenario`][cosim.scenario.load_scenario]).
    scheme : str, SchemeSpec, Scheme subclass or Scheme
        Which scheme runs: the name of one of the scenario's schemes, a spec, a class
        (found again by its import path ``module:Class``, so it must be importable; made with
        its default parameters) or an instance (with ``jobs`` > 1 rebuilt in each worker
        from its class's import path and its parameters).
    episodes : int, optional
        Episodes to simulate (default: the scenario's).
    seed : int, optional
        The seed (default: the scenario's).
    trace : bool or "thin", default False
        Keep per-step arrays ([`Trace`][cosim.results.Trace]; memory grows with episodes x
        steps x plants); ``"thin"``: only each plant's cost and transmit power (what the map of
        a large hall shows, [`cosim.hall_recording`][cosim.hall_recording]).
    first_episode : int, default 0
        The index of the first episode (episodes first_episode .. first_episode + episodes - 1).
    batch_size : int, default DEFAULT_BATCH
        Episodes advanced together in one process (speed only; results do not depend on it).
    jobs : int, default 1
        Worker processes (at most one per batch).
    progress : callable, optional
        Called with the finished fraction of an episode, summing to ``episodes``.
    batch_class : type, optional
        The class that runs a batch (default
        [`BatchSimulation`][cosim.engine.BatchSimulation]).
    client : distributed.Client, optional
        Run the batches on the workers of this Dask cluster instead (``jobs`` is then
        unused; [`cosim.cluster.run_tasks`][cosim.cluster.run_tasks]: a batch whose worker
        dies is run again elsewhere, with the same bits). ``progress`` then moves a batch at
        a time.

    Returns
    -------
    SimulationResult
        ``mean_lqr[episode, plant]``, the accumulators of the Table II row
        ([`SimulationResult.summary`][cosim.results.SimulationResult.summary]) and, with
        ``trace``, ``trace``.

    Raises
    ------
    ScenarioError
        ``scheme`` is no scheme of the scenario, its parameters are invalid, or it cannot
        run on the scenario's radio (a single-band scheme with K > 1 sub-bands, a sub-band
        scheme with one band).
    ValueError
        ``episodes``, ``batch_size`` or ``jobs`` is below 1, or ``trace`` is none of False,
        True and ``"thin"``.
    SchemeFailure
        The scheme raised or returned an unusable
        [`Allocation`][cosim.schemes.base.Allocation] while it ran.

    Examples
    --------
    >>> from cosim import load_scenario, simulate
    >>> sc = load_scenario("scenarios/n30.yaml", overrides=["horizon_steps=100"])
    >>> res = simulate(sc, "cica", episodes=2, seed=1, trace=True)
    >>> res.mean_lqr.shape, res.trace.theta.shape  # [episode, plant], [episode, step, plant]
    ((2, 30), (2, 100, 30))
    >>> row = res.summary()
    >>> row["scheme"], row["episodes"], row["p99_mean_lqr"] > 0
    ('cica', 2, True)

    Episode i depends on (scenario, seed, i) only, not on how the episodes are batched:

    >>> import numpy as np
    >>> one = simulate(sc, "cica", episodes=1, seed=1, first_episode=1)
    >>> bool(np.array_equal(one.mean_lqr[0], res.mean_lqr[1]))
    True
    """
    batch_class = BatchSimulation if batch_class is None else batch_class
    spec, instance = scheme_spec(scenario, scheme)
    check_runnable(scenario, spec, None if instance is None else type(instance))
    episodes = scenario.episodes if episodes is None else episodes
    seed = scenario.seed if seed is None else seed
    if episodes < 1 or batch_size < 1 or jobs < 1:
        raise ValueError("episodes, batch_size and jobs must be >= 1")
    if trace not in (False, True, "thin"):
        raise ValueError(f"trace must be False, True or 'thin', got {trace!r}")
    idx = list(range(first_episode, first_episode + episodes))
    batches = [idx[i:i + batch_size] for i in range(0, len(idx), batch_size)]
    start = perf_counter()
    parts: list[BatchResult] = []
    jobs = min(jobs, len(batches))  # a worker process per batch at most
    if client is not None:  # on a Dask cluster: the batches as independent tasks
        from cosim.cluster import run_tasks

        tasks = [(batch_class, scenario, spec, seed, b, trace) for b in batches]
        done = None if progress is None else (lambda i, _: progress(len(batches[i])))
        parts = run_tasks(client, _run_batch, tasks, name="batch", on_result=done)
    elif jobs == 1:
        scheme_obj = instance or make_scheme(spec.name, spec.kind, spec.params)
        for batch in batches:
            per_ep = None if progress is None else _scaled(progress, len(batch))
            parts.append(batch_class(scenario, scheme_obj, seed, batch, trace, per_ep).run())
    else:  # worker processes that die with us and stop at once on Ctrl-C / SIGTERM
        from cosim.workers import run_parallel

        tasks = [(batch_class, scenario, spec, seed, b, trace) for b in batches]
        parts = run_parallel(_run_batch, tasks, jobs, on_progress=progress)
    return merge(spec.name, spec.kind, parts, scenario, perf_counter() - start)

