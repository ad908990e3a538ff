"""Random streams that make an episode a function of (seed, episode index) alone.

Every episode owns one independent :class:`numpy.random.Generator` per purpose
(deployment, channel, traffic phase, initial state, measurement noise, process
noise), derived from ``SeedSequence(seed, spawn_key=(episode, stream))``. Results
therefore do not depend on how episodes are batched or spread over processes,
and all schemes see the same deployments and noises (common random numbers).
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np


class Stream(IntEnum):
    DEPLOYMENT = 0
    CHANNEL = 1
    PHASE = 2
    INITIAL_STATE = 3
    MEASUREMENT = 4
    PROCESS = 5
    FADING = 6
    ALLOCATION = 7  # a scheme's own random draws (sub-band allocators)


def generator(seed: int, episode: int, stream: Stream) -> np.random.Generator:
    """The generator of one purpose of one episode."""
    ss = np.random.SeedSequence(entropy=seed, spawn_key=(int(episode), int(stream)))
    return np.random.Generator(np.random.PCG64(ss))
