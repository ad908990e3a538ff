"""Everything random about a batch of episodes, drawn per episode from its own streams.

[`draw_setup`][cosim.episodes.draw_setup] gives the static part (layout, channel gains, traffic
phases, initial states); [`NoiseSource`][cosim.episodes.NoiseSource] hands out per-step measurement
and process noise, drawn in fixed-size chunks from each episode's generator, so an episode's
numbers never depend on which other episodes share its batch.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from cosim.channel import large_scale_gain, with_static_fading
from cosim.deployment import Layout, place, place_actuators
from cosim.neighbours import Neighbours, actuator_lists, neighbour_channel, static_fading
from cosim.radio import noise_power_mw
from cosim.rng import Stream, generator
from cosim.scenario import Scenario
from cosim.sizing import medium_choice, slots

NOISE_CHUNK_STEPS = 250  # fixed: the draw order must not depend on batch or horizon


@dataclass
class BatchSetup:
    """Static data of a batch: ``gain[e, m, n]`` (with the episode-static fading; with K > 1
    sub-bands ``gain[e, m, n, k]``), ``large_scale[e, m, n]`` (path loss and shadowing only,
    common to the sub-bands), ``phase[e, n]``, ``x0[:, e, n]``. On the sparse medium
    (cosim/neighbours.py) ``gain`` and ``large_scale`` hold the kept links only, [e, n, j]
    (slot j of receiver n, its transmitter ``index[e, n, j]``), and ``dropped[e, n]`` the
    dropped large-scale gains summed; both are ``None`` on the dense medium. With
    ``deployment.classes``: each subnetwork's class ``classes[e, n]``, sensor period
    ``period[e, n]`` and packet size ``packet_bytes[e, n]``
    ([`draw_classes`][cosim.episodes.draw_classes]; else ``None``). With placed actuators
    (``deployment.actuator_distance_m``, docs/model.md#actuators): their positions
    ``actuator[e, n, :]`` and ``downlink_gain[e, m, n]`` (``[e, m, n, k]``) from access point
    n to actuator m, the orientation of ``gain`` (else ``None``: the downlink uses ``gain``,
    the actuator being where the sensor is). On the sparse medium
    (docs/model.md#sparse-interference) the downlink's dropped sums ``downlink_dropped[e, n]``:
    with the actuators at their sensors the uplink's dropped links summed by transmitter (the
    transposed lists' background); with placed actuators their own lists, actuator n's
    access points ``downlink_index[e, n, j]`` (slot 0: its own), ``downlink_gain[e, n, j(,
    k)]`` their gains and ``downlink_dropped[e, n]`` the dropped ones' large-scale gains
    ([`cosim.neighbours.actuator_lists`][cosim.neighbours.actuator_lists])."""

    episodes: np.ndarray
    layouts: list[Layout]
    gain: np.ndarray
    large_scale: np.ndarray
    phase: np.ndarray
    x0: np.ndarray
    index: np.ndarray | None = None
    dropped: np.ndarray | None = None
    classes: np.ndarray | None = None
    period: np.ndarray | None = None
    packet_bytes: np.ndarray | None = None
    actuator: np.ndarray | None = None
    downlink_gain: np.ndarray | None = None
    downlink_index: np.ndarray | None = None
    downlink_dropped: np.ndarray | None = None


def draw_classes(scenario: Scenario, rng: np.random.Generator
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One episode's class, sensor period and packet size of each subnetwork, from its
    ``CLASSES`` stream: with shares each subnetwork draws its class independently with those
    probabilities (``Generator.choice``), with counts a uniform random permutation of the
    counts' classes; then each subnetwork draws one uniform u and takes size
    ``floor(u len)`` of its class's list (a fixed number of draws whatever the classes)."""
    cls_spec, n = scenario.deployment.classes, scenario.deployment.subnetworks
    traffic = scenario.traffic
    if cls_spec[0].count > 0:
        cls = rng.permutation(np.repeat(np.arange(len(cls_spec)), [c.count for c in cls_spec]))
    else:
        cls = rng.choice(len(cls_spec), size=n, p=[c.share for c in cls_spec])
    u = rng.random(n)
    period = np.array([c.period_ms or traffic.period_ms for c in cls_spec], dtype=np.int64)[cls]
    sizes = np.empty(n, dtype=np.int64)
    for k, c in enumerate(cls_spec):
        choices = np.array(c.packet_choices or (traffic.packet_bytes,), dtype=np.int64)
        mine = cls == k
        sizes[mine] = choices[np.minimum((u[mine] * len(choices)).astype(np.int64),
                                         len(choices) - 1)]
    return cls.astype(np.int64), period, sizes


def draw_setup(scenario: Scenario, seed: int, episodes: Sequence[int],
               static_channel: bool = True) -> BatchSetup:
    """Deployment, channel, phases and initial states of ``episodes`` (setup, not hot path).
    ``static_channel=False`` (moving subnetworks, whose gains the engine's motion makes:
    cosim/mobility.py, cosim/moving_lists.py) leaves the static channel out: ``gain`` and
    ``large_scale`` are then [e, 0] and, on the sparse medium, ``index`` and ``dropped`` hold
    empty lists (every slot -1, D_n = 0); the other streams are drawn as ever."""
    n, n_states = scenario.deployment.subnetworks, scenario.plant.n_states
    layouts, gains, larges, phases, x0 = [], [], [], [], []
    sparse = medium_choice(scenario)[0] == "sparse"
    radio = scenario.radio
    noise = noise_power_mw(radio.subband_hz, radio.noise_figure_db, radio.temperature_k)
    lists: list[Neighbours] = []
    placed = scenario.deployment.actuator_distance_m is not None
    actuators: list[np.ndarray] = []
    dl_gains: list[np.ndarray] = []
    dl_lists: list[Neighbours] = []
    drawn = [draw_classes(scenario, generator(seed, ep, Stream.CLASSES)) for ep in episodes] \
        if scenario.deployment.classes else None
    for i, ep in enumerate(episodes):
        layout = place(scenario.deployment, generator(seed, ep, Stream.DEPLOYMENT))
        layouts.append(layout)
        rng = generator(seed, ep, Stream.CHANNEL)
        if not static_channel:  # the motion makes the gains (the CHANNEL stream is not read)
            slot_n = slots(scenario)
            if sparse:
                lists.append(Neighbours(index=np.full((n, slot_n), -1, dtype=np.int64),
                                        large=np.zeros((n, 0)), dropped=np.zeros(n)))
            larges.append(np.zeros(0))
            gains.append(np.zeros(0))
        elif sparse:  # the kept links only: O(N k) (cosim/neighbours.py)
            nb = neighbour_channel(layout, scenario, rng, noise)
            lists.append(nb)
            larges.append(nb.large)
            gains.append(static_fading(nb, scenario, rng))
        else:
            large = large_scale_gain(layout, scenario.channel, rng)
            larges.append(large)
            gains.append(with_static_fading(large, scenario.channel, rng, radio.subbands))
        if placed:  # the access point to actuator links: the channel model on their own draws
            act = place_actuators(scenario.deployment, layout.ap,
                                  generator(seed, ep, Stream.ACTUATORS))
            actuators.append(act)
            rng = generator(seed, ep, Stream.ACTUATOR_CHANNEL)
            if sparse:  # actuator n's k strongest access points (cosim/neighbours.py)
                dl_nb, dl_gain = actuator_lists(layout.ap, act, scenario, rng, noise)
                dl_lists.append(dl_nb)
                dl_gains.append(dl_gain)
            else:
                dl_large = large_scale_gain(Layout(ap=layout.ap, sensor=act), scenario.channel,
                                            rng)
                dl_gains.append(with_static_fading(dl_large, scenario.channel, rng,
                                                   radio.subbands))
        if scenario.traffic.phase == "random":
            rng = generator(seed, ep, Stream.PHASE)
            high = scenario.traffic.period_ms if drawn is None else drawn[i][1]
            phases.append(rng.integers(0, high, n))
        else:
            phases.append(np.zeros(n, dtype=np.int64))
        s = _scale(scenario.plant.per_state("initial_state_spread"))
        x0.append(generator(seed, ep, Stream.INITIAL_STATE).uniform(-s, s, (n_states, n)))
    return BatchSetup(
        episodes=np.asarray(episodes, dtype=np.int64),
        layouts=layouts,
        gain=np.stack(gains),
        large_scale=np.stack(larges),
        phase=np.stack(phases),
        x0=np.stack(x0, axis=1),
        index=np.stack([nb.index for nb in lists]) if sparse else None,
        dropped=np.stack([nb.dropped for nb in lists]) if sparse else None,
        classes=None if drawn is None else np.stack([d[0] for d in drawn]),
        period=None if drawn is None else np.stack([d[1] for d in drawn]),
        packet_bytes=None if drawn is None else np.stack([d[2] for d in drawn]),
        actuator=np.stack(actuators) if placed else None,
        downlink_gain=np.stack(dl_gains) if placed else None,
        downlink_index=np.stack([nb.index for nb in dl_lists]) if dl_lists else None,
        downlink_dropped=_downlink_dropped(lists, dl_lists) if sparse else None,
    )


def _downlink_dropped(lists: list[Neighbours], placed: list[Neighbours]) -> np.ndarray:
    """[e, n]: the placed actuators' dropped sums, else the uplink's dropped links summed by
    transmitter (zeros where the lists do not count them: moving subnetworks)."""
    if placed:
        return np.stack([nb.dropped for nb in placed])
    return np.stack([np.zeros_like(nb.dropped) if nb.out is None else nb.out for nb in lists])


def _scale(values: Sequence[float]) -> float | np.ndarray:
    """One number when every state has the same (numpy then draws with a scalar, as cosim
    always has), else a column [n, 1] that broadcasts over the subnetworks."""
    if len(set(values)) == 1:
        return float(values[0])
    return np.asarray(values, dtype=float)[:, None]


class ChunkedDraws:
    """Rows of per-episode random draws, made ``chunk`` rows at a time from each episode's
    own generator (one call per episode and chunk) and stacked on ``axis``; rows must be
    asked for in increasing order. The draw order depends on neither batch nor horizon."""

    def __init__(self, gens: list[np.random.Generator], chunk: int, axis: int,
                 draw: Callable[[np.random.Generator], np.ndarray]) -> None:
        self.gens, self.size, self.axis, self.draw = gens, chunk, axis, draw
        self.start = -chunk
        self.chunk: np.ndarray | None = None

    def row(self, i: int) -> np.ndarray:
        chunk, j = self.block(i)
        return chunk[j] if self.axis else chunk[:, j]

    def block(self, i: int) -> tuple[np.ndarray, int]:
        """The chunk holding row ``i`` and the row's index in it (no view is made)."""
        chunk = self.chunk
        while chunk is None or i >= self.start + self.size:
            self.start += self.size
            chunk = self.chunk = np.stack([self.draw(g) for g in self.gens], axis=self.axis)
        return chunk, i - self.start


class NoiseSource:
    """Per-step noise of a batch, component-major: ``at(t)`` has shape [n_states, E, N].
    With ``step_major`` the chunks are stacked [step, E, n_states, N] instead (each step's
    rows contiguous; [`block`][cosim.episodes.NoiseSource.block] hands them to the compiled engine);
    the draws are the same. ``scales``: one scale per state (or one for all)."""

    def __init__(self, seed: int, episodes: Sequence[int], n: int, stream: Stream,
                 kind: str, scales: float | Sequence[float], step_major: bool = False
                 ) -> None:
        scales = (scales,) * 4 if isinstance(scales, int | float) else tuple(scales)
        scale = _scale(scales)
        shape = (NOISE_CHUNK_STEPS, len(scales), n)
        if kind == "uniform":
            def draw(g: np.random.Generator) -> np.ndarray:
                return g.uniform(-scale, scale, shape)
        else:
            def draw(g: np.random.Generator) -> np.ndarray:
                return g.normal(0.0, scale, shape)
        self.active = max(scales) > 0
        # stacked as [step, component, episode, n]
        self._rows = ChunkedDraws([generator(seed, ep, stream) for ep in episodes],
                                   NOISE_CHUNK_STEPS, 1 if step_major else 2, draw)

    def at(self, t: int) -> np.ndarray | None:
        """The noise of step ``t`` (steps must be asked for in increasing order)."""
        return self._rows.row(t) if self.active else None

    def block(self, t: int) -> tuple[np.ndarray, int]:
        """(chunk, row) holding step ``t``'s noise at chunk[row] (step-major: [E, 4, N])."""
        return self._rows.block(t)


class UniformBlocks:
    """Uniform noise U[-scale, scale) of a batch for the compiled engine: the draws of
    ``NoiseSource(kind="uniform")``, kept as the generator's raw U[0, 1) numbers u in one
    preallocated episode-major chunk [E, step, 4, N] (refilled in place, no stacking); the
    noise is ``lower + width * u``, numpy's own formula for ``Generator.uniform``, so the
    values are the same bit for bit (tests/test_engine.py,
    ``test_raw_uniform_blocks_are_numpys_uniform_draws``). The chunk is step-major,
    [step, E, n_states, N]: one step's numbers are contiguous, as the sensors read them.
    ``scales``: one per state; ``lower`` and ``width`` are per state."""

    def __init__(self, seed: int, episodes: Sequence[int], n: int, stream: Stream,
                 scales: float | Sequence[float], steps: int = 25) -> None:
        # a generator's doubles are one stream: ``steps`` per refill change no value
        # (NOISE_CHUNK_STEPS of NoiseSource neither); a small chunk stays in cache
        scales = (scales,) * 4 if isinstance(scales, int | float) else tuple(scales)
        self.gens = [generator(seed, ep, stream) for ep in episodes]
        scale = np.asarray(scales, dtype=float)
        self.active = bool(scale.max() > 0)
        self.lower, self.width = -scale, scale - (-scale)
        self.steps = steps
        self.chunk = np.zeros((steps, len(self.gens), len(scales), n))
        self._one = np.empty((steps, len(scales), n))
        self.start = -steps

    def block(self, t: int) -> tuple[np.ndarray, int]:
        """(chunk, row): step ``t``'s raw numbers are chunk[row] (t in increasing order)."""
        while t >= self.start + self.steps:
            self.start += self.steps
            for e, g in enumerate(self.gens):
                g.random(out=self._one)
                self.chunk[:, e] = self._one
        return self.chunk, t - self.start
