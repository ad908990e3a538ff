"""The controller at each access point: it keeps the newest state the uplink delivered in a
TTI and turns it into the force u = -K x~ (paper eq. (2)), applied ``d`` ms later (d =
``plant.control_delay_ms``; d = 0 is the paper's loop, MODEL-NOTES 5); without a new state
the force is held."""

from __future__ import annotations

import numpy as np

from cosim.buffers import Delivery
from cosim.plant import PlantModel, control_force


class Controllers:
    """The controllers of a batch, shape [E, N]: force ``u``, the newest state acted on
    ``x_view`` (component-major, zero before the first packet), the TTI's inbox and, for
    a delay d >= 1, the d decisions waiting to act (a ring indexed by t mod d)."""

    def __init__(self, model: PlantModel, shape: tuple[int, int], delay_ms: int = 0) -> None:
        self.model = model
        self.delay = delay_ms
        self.u = np.zeros(shape)  # u(0) = 0 (held until the first decision acts)
        self.x_view = np.zeros((4, *shape))
        self.got = np.zeros(shape, dtype=bool)
        self.got_state = np.zeros((4, *shape))
        self.got_time = np.zeros(shape, dtype=np.int64)
        slots = max(delay_ms, 1)
        self._q_got = np.zeros((slots, *shape), dtype=bool)
        self._q_state = np.zeros((slots, 4, *shape))
        self._q_time = np.zeros((slots, *shape), dtype=np.int64)

    def new_tti(self) -> None:
        """Empty the inbox: what the previous TTI delivered has been taken."""
        self.got[:] = False

    def receive(self, delivery: Delivery) -> None:
        """Keep the newest packet of each buffer delivered in this TTI (a later sub-slot
        carries a newer packet, FIFO)."""
        e, n = delivery.where
        self.got[e, n] = True
        self.got_state[:, e, n] = delivery.newest_state
        self.got_time[e, n] = delivery.newest_sampled_at

    def decide(self, t: int) -> None:
        """After TTI t: the decision from its deliveries waits d ms in slot t mod d (d >= 1);
        with d = 0 :meth:`actuate` uses the inbox directly."""
        if self.delay >= 1:
            k = t % self.delay
            self._q_got[k] = self.got
            self._q_state[k] = self.got_state
            self._q_time[k] = self.got_time

    def actuate(self, t: int) -> tuple[np.ndarray, np.ndarray]:
        """At t: u(t) = -K x~ for the controllers whose TTI t - d delivered a state, else
        u(t) = u(t-1). Returns which controllers updated and the age t - (sampling time) in
        ms of the state behind each new force."""
        if self.delay >= 1:
            k = t % self.delay  # written by decide(t - d), before decide(t) reuses it
            got, state, when = self._q_got[k], self._q_state[k], self._q_time[k]
        else:
            got, state, when = self.got, self.got_state, self.got_time
        self.u = np.where(got, control_force(self.model, state), self.u)
        self.x_view = np.where(got, state, self.x_view)
        return got.copy(), t - when
