"""Everything random about a batch of episodes, drawn per episode from its own streams.

:func:`draw_setup` gives the static part (layout, channel gains, traffic phases,
initial states); :class:`NoiseSource` hands out per-step measurement and process
noise, drawn in fixed-size chunks from each episode's generator, so an episode's
numbers never depend on which other episodes share its batch.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from cosim.channel import large_scale_gain, rayleigh_power
from cosim.deployment import Layout, place
from cosim.rng import Stream, generator
from cosim.scenario import Scenario

NOISE_CHUNK_STEPS = 250  # fixed: the draw order must not depend on batch or horizon


@dataclass
class BatchSetup:
    """Static data of a batch: ``gain[e, m, n]`` (with the episode-static fading),
    ``large_scale[e, m, n]`` (path loss and shadowing only), ``phase[e, n]``, ``x0[:, e, n]``."""

    episodes: np.ndarray
    layouts: list[Layout]
    gain: np.ndarray
    large_scale: np.ndarray
    phase: np.ndarray
    x0: np.ndarray


def draw_setup(scenario: Scenario, seed: int, episodes: Sequence[int]) -> BatchSetup:
    """Deployment, channel, phases and initial states of ``episodes`` (setup, not hot path)."""
    n = scenario.deployment.subnetworks
    layouts, gains, larges, phases, x0 = [], [], [], [], []
    for ep in episodes:
        layout = place(scenario.deployment, generator(seed, ep, Stream.DEPLOYMENT))
        layouts.append(layout)
        rng = generator(seed, ep, Stream.CHANNEL)
        large = large_scale_gain(layout, scenario.channel, rng)
        larges.append(large)
        static = rayleigh_power(rng, large.shape) if scenario.channel.fading == "rayleigh" else 1.0
        gains.append(static * large)
        if scenario.traffic.phase == "random":
            rng = generator(seed, ep, Stream.PHASE)
            phases.append(rng.integers(0, scenario.traffic.period_ms, n))
        else:
            phases.append(np.zeros(n, dtype=np.int64))
        s = scenario.plant.initial_state_spread
        x0.append(generator(seed, ep, Stream.INITIAL_STATE).uniform(-s, s, (4, n)))
    return BatchSetup(
        episodes=np.asarray(episodes, dtype=np.int64),
        layouts=layouts,
        gain=np.stack(gains),
        large_scale=np.stack(larges),
        phase=np.stack(phases),
        x0=np.stack(x0, axis=1),
    )


class NoiseSource:
    """Per-step noise of a batch, component-major: ``at(t)`` has shape [4, E, N]."""

    def __init__(self, seed: int, episodes: Sequence[int], n: int, stream: Stream,
                 kind: str, scale: float) -> None:
        self.gens = [generator(seed, ep, stream) for ep in episodes]
        self.n, self.kind, self.scale = n, kind, scale
        self.chunk_start = -NOISE_CHUNK_STEPS
        self.chunk: np.ndarray | None = None
        self.active = scale > 0

    def _draw(self, g: np.random.Generator) -> np.ndarray:
        shape = (NOISE_CHUNK_STEPS, 4, self.n)
        if self.kind == "uniform":
            return g.uniform(-self.scale, self.scale, shape)
        return g.normal(0.0, self.scale, shape)

    def at(self, t: int) -> np.ndarray | None:
        """The noise of step ``t`` (steps must be asked for in increasing order)."""
        if not self.active:
            return None
        while t >= self.chunk_start + NOISE_CHUNK_STEPS:
            self.chunk_start += NOISE_CHUNK_STEPS
            # one call per episode and chunk (every 250 steps), then [step, comp, episode, n]
            self.chunk = np.stack([self._draw(g) for g in self.gens], axis=2)
        return self.chunk[t - self.chunk_start]


class FadingSource:
    """Block Rayleigh fading: |h|^2 of every link redrawn every ``block_ms`` TTIs.

    ``at(t)`` gives the [E, N, N] fading of the block holding TTI t (t increasing). Each
    episode draws from its own ``FADING`` stream, 16 blocks at a time.
    """

    CHUNK_BLOCKS = 16

    def __init__(self, seed: int, episodes: Sequence[int], n: int, block_ms: int) -> None:
        self.gens = [generator(seed, ep, Stream.FADING) for ep in episodes]
        self.n, self.block_ms = n, block_ms
        self.chunk_start = -self.CHUNK_BLOCKS
        self.chunk: np.ndarray | None = None

    def at(self, t: int) -> np.ndarray:
        block = t // self.block_ms
        while block >= self.chunk_start + self.CHUNK_BLOCKS:
            self.chunk_start += self.CHUNK_BLOCKS
            shape = (self.CHUNK_BLOCKS, self.n, self.n)
            self.chunk = np.stack([rayleigh_power(g, shape) for g in self.gens], axis=1)
        return self.chunk[block - self.chunk_start]
