"""The controller at each access point: it keeps the newest state the uplink delivered and
turns it into the force u = -K x~ at the next millisecond, or holds u (paper eq. (2))."""

from __future__ import annotations

import numpy as np

from cosim.buffers import Delivery
from cosim.plant import PlantModel, control_force


class Controllers:
    """The controllers of a batch, shape [E, N]: force ``u``, the newest received state
    ``x_view`` (component-major, zero before the first packet) and the TTI's inbox."""

    def __init__(self, model: PlantModel, shape: tuple[int, int]) -> None:
        self.model = model
        self.u = np.zeros(shape)  # u(0) = 0
        self.x_view = np.zeros((4, *shape))
        self.got = np.zeros(shape, dtype=bool)
        self.got_state = np.zeros((4, *shape))
        self.got_time = np.zeros(shape, dtype=np.int64)

    def new_tti(self) -> None:
        """Empty the inbox: what the previous TTI delivered has been used."""
        self.got[:] = False

    def receive(self, delivery: Delivery) -> None:
        """Keep the newest packet of each buffer delivered in this TTI (a later sub-slot
        carries a newer packet, FIFO)."""
        e, n = delivery.where
        self.got[e, n] = True
        self.got_state[:, e, n] = delivery.newest_state
        self.got_time[e, n] = delivery.newest_sampled_at

    def update(self, t: int) -> tuple[np.ndarray, np.ndarray]:
        """At t: u(t) = -K x~ where the last TTI delivered a state, else u(t) = u(t-1).
        Returns which controllers updated and the age (ms) of the state they used."""
        self.u = np.where(self.got, control_force(self.model, self.got_state), self.u)
        self.x_view = np.where(self.got, self.got_state, self.x_view)
        return self.got, t - self.got_time
