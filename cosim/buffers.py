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
    """What one transmission delivered: ``count[e, n]`` packets, of which the newest
    carried ``state[:, e, n]`` sampled at ``sampled_at[e, n]`` (valid where count > 0)."""

    count: np.ndarray
    state: np.ndarray
    sampled_at: np.ndarray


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
        newest = (self.head + done - 1) % self.capacity
        state = self.ring[:, self._e, self._n, newest]
        sampled_at = self.ring_time[self._e, self._n, newest]
        self.head = (self.head + done) % self.capacity
        self.count = remaining
        self.head_bits = np.where(remaining > 0, left - (remaining - 1) * d, d)
        self.delivered += done
        return Delivery(count=done, state=state, sampled_at=sampled_at)
