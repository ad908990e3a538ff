"""The sensors' event: the due plants' noisy states into their FIFO buffers of L packets
(paper Sec. II), dropping the oldest packet of a full buffer.
"""

from __future__ import annotations

from numba import njit

from cosim.kernels.layout import COUNT, DROPPED, GENERATED, HEAD, HEAD_BITS, PHASE, X0


@njit(cache=True)
def enqueue(pf, pi, nonempty, ring, ring_t, t, period, noise, row, has_noise, lower, width,
            packet_bits):
    """Sensors whose phase is t mod period add x(t) (+ measurement noise lower + width u,
    u = noise[row, e, i, n] the generator's raw U[0, 1) draw) to their buffer;
    a full buffer first drops its oldest packet (:meth:`cosim.buffers.PacketBuffers.enqueue`)."""
    e_n, n_n = pf.shape[1], pf.shape[2]
    cap = ring.shape[2]
    off = t % period
    for e in range(e_n):
        for n in range(n_n):
            if pi[PHASE, e, n] != off:
                continue
            count = pi[COUNT, e, n]
            if count == cap:
                pi[DROPPED, e, n] += 1
                head = pi[HEAD, e, n] + 1
                pi[HEAD, e, n] = 0 if head == cap else head
                count -= 1
                pf[HEAD_BITS, e, n] = packet_bits
            elif count == 0:
                pf[HEAD_BITS, e, n] = packet_bits
            tail = pi[HEAD, e, n] + count
            if tail >= cap:
                tail -= cap
            for i in range(4):
                v = pf[X0 + i, e, n]
                if has_noise:
                    v = v + (lower + width * noise[row, e, i, n])
                ring[e, n, tail, i] = v
            ring_t[e, n, tail] = t
            pi[COUNT, e, n] = count + 1
            pi[GENERATED, e, n] += 1
            nonempty[e, n] = True
