"""Plants from a plugin that are wrong, each in one way (tests/test_plant_plugin.py)."""

from __future__ import annotations

import numpy as np

from cosim.plant_plugin import PlantDynamics


class _Base(PlantDynamics):
    states = ("a", "b")
    A_c = ((0.0, 1.0), (0.0, 0.0))
    B_c = ((0.0,), (1.0,))


class NoStep(_Base):
    """No step function at all."""


class NotCompiled(_Base):
    """Says compiled, but its step is plain Python."""

    compiled = True
    step = staticmethod(lambda x, u, p: x + 0.0)


class WrongShape(_Base):
    """Returns one state too few."""

    step = staticmethod(lambda x, u, p: x[..., :1].copy())


class WrongLinearisation(_Base):
    """B_c of two inputs for a one-input plant."""

    B_c = ((0.0, 1.0), (1.0, 0.0))
    step = staticmethod(lambda x, u, p: x + 0.0)


class Fine(_Base):
    """A double integrator, right (the control case of the bad ones)."""

    step = staticmethod(lambda x, u, p: np.stack(
        [x[..., 0] + 1e-3 * x[..., 1], x[..., 1] + 1e-3 * u[..., 0]], axis=-1))
