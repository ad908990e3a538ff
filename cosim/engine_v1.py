"""The previous (v1) engine, kept for comparison: numpy arrays per event, SimPy as a clock.

It is the reference the compiled engine (:mod:`cosim.engine`) is checked against
(tests/test_engine_v2.py) and the "v1" side of ``cosim bench --engine v1,v2``.
Its numbers are the ones every result before engine v2 was computed with.

The co-simulation engine: SimPy event streams that advance whole batches of episodes.

Time is counted in ticks of 1/I ms (I = the scheme's sub-slots per TTI). Within one
integer millisecond t the streams fire in this order (the SimPy event priority), for a
loop delay of d = ``plant.control_delay_ms`` milliseconds:

1. ``ADVANCE``  plant:      x(t) = A x(t-1) + B u(t-1) + w(t-1)            (eq. (1))
2. ``ACTUATE``  controller: (d >= 1) u(t) = -K x~ from the newest packet completed in
                TTI t-d, else u(t) = u(t-1) (held; eq. (2))
3. ``SENSE``    sensors:    every T ms (per-plant phase) enqueue x(t) + noise
4. ``COST``     plant:      (d >= 1) eta(t) = x'Qx + u'Ru, accumulated into the mean cost
5. ``TTI``      radio:      for each sub-slot j at t + j/I: the channel state gives the
                gains of TTI t, the scheme sets powers, the shared medium resolves the
                SINR, buffers drain rate x duration
6. ``DECIDE``   controller: takes the newest packet completed in TTI t (any sub-slot);
                with d = 0 it sets u(t) = -K x~ at once (the paper's loop, MODEL-NOTES 5),
                with d >= 1 the force is queued for t + d
7. ``COST``     plant:      (d = 0) eta(t) = x'Qx + u'Ru with the force just set

A scheme sees the newest cost computed before its TTI: eta(t) for d >= 1, eta(t-1) for
d = 0 (eta(-1) = x(0)'Q x(0)). A packet completed in any sub-slot of TTI t counts as
delivered in TTI t: the plant is a 1 ms discrete-time model, so its force changes only at
millisecond boundaries.

Every event advances arrays of shape [episode batch, subnetwork]; there is no Python
loop over plants or episodes. Episodes are independent given their random streams
(:mod:`cosim.rng`), so results do not depend on batching or on the process count.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from time import perf_counter
from typing import Any

import numpy as np
import simpy
from simpy.events import Event

from cosim.buffers import PacketBuffers
from cosim.controller import Controllers
from cosim.episodes import NoiseSource, draw_setup
from cosim.fading import ChannelState
from cosim.medium import RadioMedium
from cosim.metrics import Meter
from cosim.plant import PlantModel, build_plant, lqr_cost, step
from cosim.radio import dbm_to_mw, noise_power_mw
from cosim.results import BatchResult, SimulationResult, Trace
from cosim.rng import Stream
from cosim.scenario import TTI_MS, Scenario, SchemeSpec
from cosim.schemes import Scheme, SlotView

ADVANCE, ACTUATE, SENSE, COST_EARLY, TTI, DECIDE, COST_LATE = range(7)


class At(Event):
    """An event that fires at absolute tick ``when`` with SimPy priority ``phase``."""

    def __init__(self, env: simpy.Environment, when: int, phase: int) -> None:
        super().__init__(env)
        self._ok = True
        self._value = None
        env.schedule(self, phase, when - env.now)


class BatchSimulation:
    """One batch of episodes of one scheme, wired as interacting SimPy processes."""

    def __init__(self, scenario: Scenario, scheme: Scheme, seed: int, episodes: Sequence[int],
                 trace: bool = False, progress: Callable[[float], None] | None = None) -> None:
        self.sc, self.scheme, self.seed = scenario, scheme, seed
        self.J = scenario.horizon_steps
        self.I = scheme.subslots
        self.progress = progress
        setup = draw_setup(scenario, seed, episodes)
        self.setup = setup
        e, n = len(episodes), scenario.deployment.subnetworks
        self.shape = (e, n)
        self.model: PlantModel = build_plant(scenario.plant)
        radio = scenario.radio
        self.p_max_mw = float(dbm_to_mw(radio.p_max_dbm))
        self.channel = ChannelState(scenario.channel, setup.large_scale, setup.gain, seed,
                                    episodes, 1e-3 * TTI_MS)
        self.medium = RadioMedium(self.channel.gain_at(0), noise_power_mw(
            radio.bandwidth_hz, radio.noise_figure_db, radio.temperature_k), radio.bandwidth_hz)
        self.buffers = PacketBuffers(self.shape, scenario.traffic.buffer_packets,
                                     8 * scenario.traffic.packet_bytes)
        self.measurement = NoiseSource(seed, episodes, n, Stream.MEASUREMENT, "uniform",
                                       scenario.plant.measurement_noise)
        self.process = NoiseSource(seed, episodes, n, Stream.PROCESS, "normal",
                                   scenario.plant.process_noise_std)
        self.delay = scenario.plant.control_delay_ms
        self.cost_phase = COST_LATE if self.delay == 0 else COST_EARLY
        # plant state, component-major [4, E, N]; its cost, true and as the controller sees it
        self.x = setup.x0.copy()
        self.ctrl = Controllers(self.model, self.shape, self.delay)
        self.eta = lqr_cost(self.model, self.x, self.ctrl.u)  # eta(-1): x(0), no force yet
        self.eta_view = np.zeros(self.shape)
        self.meter = Meter(scenario.metrics, e, n)
        self.trace = Trace.empty(e, self.J, n) if trace else None

    # ---- the event streams -------------------------------------------------------------
    def at(self, t_ms: int, phase: int, subslot: int = 0) -> At:
        return At(self.env, t_ms * self.I + subslot, phase)

    def plant_process(self):
        """Cost at every ms, then the state update to the next ms (1 ms sampling)."""
        tick = max(1, self.J // 50)
        ctrl = self.ctrl
        for t in range(self.J):
            yield self.at(t, self.cost_phase, self.I - 1 if self.delay == 0 else 0)
            self.eta = lqr_cost(self.model, self.x, ctrl.u)
            self.eta_view = lqr_cost(self.model, ctrl.x_view, ctrl.u)
            self.meter.plant_step(self.x, self.eta)
            if self.trace is not None:
                tr = self.trace
                tr.eta[:, t], tr.x[:, t], tr.theta[:, t] = self.eta, self.x[0], self.x[2]
                tr.force[:, t] = ctrl.u
            if self.progress is not None and (t + 1) % tick == 0:
                self.progress(tick / self.J)
            if t + 1 < self.J:
                yield self.at(t + 1, ADVANCE)
                self.x = step(self.model, self.x, ctrl.u, self.process.at(t))

    def sensor_process(self, offset: int):
        """Sensors whose phase is ``offset`` sample their plant every T ms."""
        period = self.sc.traffic.period_ms
        due = self.setup.phase == offset
        if not due.any():
            return
        for t in range(offset, self.J, period):
            yield self.at(t, SENSE)
            self.buffers.enqueue(due, self.x + self.measurement.at(t) if
                                 self.measurement.active else self.x, t)

    def radio_process(self):
        """The TTI of every ms, split into the scheme's sub-slots, through the medium."""
        dur_s = 1e-3 / self.I
        for t in range(self.J):
            for j in range(self.I):
                yield self.at(t, TTI, j)
                if j == 0:  # the controller has consumed what TTI t-1 delivered
                    gain = self.channel.gain_at(t) if t > 0 else None  # t = 0: in __init__
                    if gain is not None:  # the fading moved (Sec. IV-A1, fading.py)
                        self.medium.set_gain(gain)
                        self.scheme.channel_changed(self.medium)
                    self.ctrl.new_tti()
                    if self.trace is not None:  # what the trace shows of this TTI
                        tti_power = np.zeros(self.shape)
                        tti_sinr_db = np.full(self.shape, np.nan)
                view = SlotView(t, j, self.buffers.nonempty, self.eta, self.eta_view,
                                self.medium, self.p_max_mw)
                alloc = self.scheme.allocate(view)
                active = alloc.active & view.nonempty
                sinr = self.medium.sinr(alloc.power_mw, active, alloc.isolated)
                bits = np.where(active, self.medium.rate(sinr) * dur_s, 0.0)
                self.ctrl.receive(self.buffers.transmit(bits))
                with np.errstate(divide="ignore"):
                    sinr_db = 10.0 * np.log10(sinr)
                self.meter.transmissions(active, sinr_db)
                if self.trace is not None:
                    tti_power = np.maximum(tti_power, np.where(active, alloc.power_mw, 0))
                    tti_sinr_db = np.where(active, sinr_db, tti_sinr_db)
            if self.trace is not None:
                tr = self.trace
                tr.power_mw[:, t], tr.sinr_db[:, t] = tti_power, tti_sinr_db
                tr.backlog[:, t] = self.buffers.backlog_bits

    def controller_process(self):
        """After TTI t the controller takes the newest packet it delivered; the force it
        computes acts from t + d (at once for d = 0, else at ACTUATE of t + d)."""
        d, last = self.delay, self.I - 1
        for t in range(self.J):
            if d >= 1 and t >= d:
                yield self.at(t, ACTUATE)
                self.meter.control_updates(*self.ctrl.actuate(t))
            yield self.at(t, DECIDE, last)
            self.ctrl.decide(t)
            if d == 0:
                self.meter.control_updates(*self.ctrl.actuate(t))

    # ---- running ------------------------------------------------------------------------
    def run(self) -> BatchResult:
        start = perf_counter()
        self.env = simpy.Environment()
        self.scheme.start_batch(self.medium)
        self.env.process(self.plant_process())
        for offset in range(self.sc.traffic.period_ms):
            self.env.process(self.sensor_process(offset))
        self.env.process(self.radio_process())
        self.env.process(self.controller_process())
        self.env.run()
        b = self.buffers
        return BatchResult(
            episodes=self.setup.episodes,
            **self.meter.totals(self.J),
            generated=b.generated.copy(),
            delivered=b.delivered.copy(),
            dropped=b.dropped.copy(),
            trace=self.trace,
            stats=self.scheme.stats(),
            elapsed_s=perf_counter() - start,
            ap=np.stack([lay.ap for lay in self.setup.layouts]),
            sensor=np.stack([lay.sensor for lay in self.setup.layouts]),
        )


def simulate(scenario: Scenario, scheme: str | SchemeSpec, **kwargs: Any) -> SimulationResult:
    """:func:`cosim.engine.simulate` (same arguments, same batching and worker processes)
    with this engine's :class:`BatchSimulation`."""
    from cosim.engine import simulate as simulate_v2

    return simulate_v2(scenario, scheme, batch_class=BatchSimulation, **kwargs)
