"""Random streams that make an episode a function of (seed, episode index) alone.

Every episode owns one independent ``numpy.random.Generator`` per purpose
(deployment, channel, traffic phase, initial state, measurement noise, process
noise), derived from ``SeedSequence(seed, spawn_key=(episode, stream))``. Results
therefore do not depend on how episodes are batched or spread over processes,
and all schemes see the same deployments and noises (common random numbers).
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import IntEnum

import numpy as np

FADING_CHUNK = 16
"""Fading draws of the numpy ``stream`` generator made per episode at a time (fixed: part of
the draw order; cosim/fading.py)."""


class Stream(IntEnum):
    DEPLOYMENT = 0
    CHANNEL = 1
    PHASE = 2
    INITIAL_STATE = 3
    MEASUREMENT = 4
    PROCESS = 5
    FADING = 6
    ALLOCATION = 7  # a scheme's own random draws (sub-band allocators)
    FADING_COUNTER = 8  # the counter-based fading draws (cosim/kernels/counter_rng.py)
    LINK_ERROR = 9  # the finite-blocklength packet-error draws
    MOBILITY = 10  # headings and waypoint choices of moving subnetworks
    SHADOW_MAP = 11  # the shadowing map and the LOS uniforms of moving subnetworks
    DOWNLINK_ERROR = 12  # the finite-blocklength draws of the commands over the air
    CLASSES = 13  # each subnetwork's class and packet size (deployment.classes)
    ACTUATORS = 14  # the placed actuators' positions (deployment.actuator_distance_m)
    ACTUATOR_CHANNEL = 15  # their links from the access points: LOS, shadowing, fading
    MOVING_LOS = 16  # the per-link LOS uniforms of moving subnetworks on the sparse medium


def generator(seed: int, episode: int, stream: Stream) -> np.random.Generator:
    """The generator of one purpose of one episode."""
    ss = np.random.SeedSequence(entropy=seed, spawn_key=(int(episode), int(stream)))
    return np.random.Generator(np.random.PCG64(ss))


def _odd_gamma(word: int) -> int:
    """A SplitMix increment from a random word: odd, and with at least 24 bit changes
    between neighbouring bits (SplitMix64's ``mix_gamma``, Steele et al. 2014: increments
    with few transitions make poor streams)."""
    g = word | 1
    if bin(g ^ (g >> 1)).count("1") < 24:
        g ^= 0xAAAAAAAAAAAAAAAA
    return g


def counter_keys(seed: int, episodes: Sequence[int], stream: Stream) -> np.ndarray:
    """The counter-based generator's words of each episode for one purpose, [E, 4] uint64:
    (key, gamma) of the main SplitMix stream and (key2, gamma2) of its retry stream
    ([`cosim.kernels.counter_rng`][cosim.kernels.counter_rng]), from ``SeedSequence(seed,
    spawn_key=(episode, stream))`` like every other stream, so a draw is a function of (seed,
    episode, counter)."""
    out = np.empty((len(episodes), 4), dtype=np.uint64)
    for i, ep in enumerate(episodes):
        ss = np.random.SeedSequence(entropy=seed, spawn_key=(int(ep), int(stream)))
        w = [int(v) for v in ss.generate_state(4, np.uint64)]
        out[i] = (w[0], _odd_gamma(w[1]), w[2], _odd_gamma(w[3]))
    return out
