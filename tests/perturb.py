"""A test-only hook that moves the engine's inputs by a relative 1e-11 or so, the size of the
differences that another BLAS kernel or library build makes (docs/reproducibility.md): the
LQR gain K (the DARE solve), the channel gains, or the initial states.

    with nudged("gain", relative=1e-11):
        res = engine.simulate(...)

The engine is not changed: the hook wraps the functions it calls (``cosim.plant.lqr_gain``,
``cosim.engine.draw_setup``) for the duration of the block, and clears the plant cache on
entry and exit so that no nudged gain outlives it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

from cosim import engine, plant

INPUTS = ("lqr_gain", "channel_gain", "initial_state")
"""What :func:`nudged` can move."""


def nudge(a: np.ndarray, relative: float) -> np.ndarray:
    """``a`` with every entry moved by ``relative`` of its magnitude (at least one ulp), up and
    down in turn (entry i up when i is even): not a common scale factor, which some results
    would absorb."""
    a = np.asarray(a, dtype=float)
    sign = np.where(np.arange(a.size).reshape(a.shape) % 2 == 0, 1.0, -1.0)
    return a + sign * np.maximum(np.abs(a) * relative, np.abs(np.spacing(a)))


@contextmanager
def nudged(what: str, relative: float) -> Iterator[None]:
    """Run the block with the input ``what`` (one of :data:`INPUTS`) moved by ``relative`` of
    its size."""
    if what not in INPUTS:
        raise ValueError(f"unknown input {what!r} (known: {', '.join(INPUTS)})")
    saved_gain, saved_setup = plant.lqr_gain, engine.draw_setup
    if what == "lqr_gain":
        plant.lqr_gain = lambda cfg, a, b: nudge(saved_gain(cfg, a, b), relative)
    else:
        def setup(scenario, seed, episodes, **how):
            s = saved_setup(scenario, seed, episodes, **how)
            if what == "initial_state":
                return dataclasses.replace(s, x0=nudge(s.x0, relative))
            return dataclasses.replace(s, gain=nudge(s.gain, relative),
                                       large_scale=nudge(s.large_scale, relative))
        engine.draw_setup = setup
    plant.build_plant.cache_clear()
    try:
        yield
    finally:
        plant.lqr_gain, engine.draw_setup = saved_gain, saved_setup
        plant.build_plant.cache_clear()
