"""Sensor transmit buffers: a FIFO of at most L packets per subnetwork, batched.

Each packet is the noisy state sampled when it was made (D bits). A transmission
drains ``bits`` from the buffer, oldest packet first (paper eq. (5)); a packet is
delivered when its last bit is drained. When a packet arrives at a full buffer the
oldest one, with whatever part of it was already sent, is dropped and counted.

The queue of subnetwork n is a ring of L slots; ``count`` packets start at slot
``head``, and ``head_bits`` bits of the head packet remain to be sent. All operations
act on [episode, subnetwork] arrays at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Delivery:
    """What one transmission delivered: ``count[e, n]`` packets per buffer. For the buffers
    that delivered (``where = (e, n)`` index arrays, k of them) the newest packet carried
    ``newest_state[:, k]``, sampled at ``newest_sampled_at[k]``."""

    count: np.ndarray
    where: tuple[np.ndarray, np.ndarray]
    newest_state: np.ndarray
    newest_sampled_at: np.ndarray

    @property
    def state(self) -> np.ndarray:
        """The newest delivered state as a dense [4, E, N] array (zero where none came)."""
        out = np.zeros((self.newest_state.shape[0], *self.count.shape))
        out[:, self.where[0], self.where[1]] = self.newest_state
        return out

    @property
    def sampled_at(self) -> np.ndarray:
        """Sampling time of the newest delivered packet, dense [E, N] (0 where none came)."""
        out = np.zeros(self.count.shape, dtype=np.int64)
        out[self.where] = self.newest_sampled_at
        return out


class PacketBuffers:
    """FIFO buffers of ``capacity`` packets of ``packet_bits`` bits, shape [E, N]."""

    def __init__(self, shape: tuple[int, int], capacity: int, packet_bits: float,
                 state_dim: int = 4) -> None:
        self.capacity = capacity
        self.packet_bits = float(packet_bits)
        self.ring = np.zeros((state_dim, *shape, capacity))  # component-major, like the plant
        self.ring_time = np.zeros((*shape, capacity), dtype=np.int64)
        self.head = np.zeros(shape, dtype=np.int64)
        self.count = np.zeros(shape, dtype=np.int64)
        self.head_bits = np.full(shape, self.packet_bits)
        self.dropped = np.zeros(shape, dtype=np.int64)
        self.generated = np.zeros(shape, dtype=np.int64)
        self.delivered = np.zeros(shape, dtype=np.int64)
        self._e, self._n = np.indices(shape)

    @property
    def backlog_bits(self) -> np.ndarray:
        """Bits waiting in each buffer."""
        return np.where(self.count > 0, self.head_bits + (self.count - 1) * self.packet_bits, 0.0)

    @property
    def nonempty(self) -> np.ndarray:
        return self.count > 0

    def enqueue(self, due: np.ndarray, state: np.ndarray, t: int) -> None:
        """Add one packet carrying ``state[:, e, n]`` where ``due[e, n]``; drop the oldest of a
        full buffer first."""
        full = due & (self.count == self.capacity)
        self.dropped += full
        self.head = np.where(full, (self.head + 1) % self.capacity, self.head)
        self.count -= full
        # the new head after a drop, or the packet entering an empty buffer, is untouched
        fresh_head = full | (due & (self.count == 0))
        self.head_bits = np.where(fresh_head, self.packet_bits, self.head_bits)
        tail = (self.head + self.count) % self.capacity
        e, n = self._e[due], self._n[due]
        self.ring[:, e, n, tail[due]] = state[:, due]
        self.ring_time[e, n, tail[due]] = t
        self.count += due
        self.generated += due

    def transmit(self, bits: np.ndarray) -> Delivery:
        """Drain up to ``bits[e, n]`` bits from each buffer, oldest packet first."""
        d = self.packet_bits
        backlog = self.backlog_bits
        left = backlog - np.minimum(bits, backlog)
        # packets still (partly) queued: ceil(left / D), with a tolerance for rounding
        remaining = np.where(left > 1e-9 * d, np.ceil(left / d - 1e-9), 0).astype(np.int64)
        done = self.count - remaining
        e, n = np.nonzero(done)  # gather only the buffers that delivered
        newest = (self.head[e, n] + done[e, n] - 1) % self.capacity
        delivery = Delivery(count=done, where=(e, n), newest_state=self.ring[:, e, n, newest],
                            newest_sampled_at=self.ring_time[e, n, newest])
        self.head = (self.head + done) % self.capacity
        self.count = remaining
        self.head_bits = np.where(remaining > 0, left - (remaining - 1) * d, d)
        self.delivered += done
        return delivery
