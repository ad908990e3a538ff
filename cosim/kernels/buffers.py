"""The sensors' FIFO buffers of L packets (paper Sec. II): the due plants' noisy states go in
(:func:`enqueue`, dropping the oldest packet of a full buffer), received packets come out
(:func:`deliver`, called by the drains of cosim/kernels/medium.py and subband_medium.py).
"""

from __future__ import annotations

from numba import njit

from cosim.kernels.layout import (
    COUNT,
    DELIVERED,
    DROPPED,
    GENERATED,
    GOT,
    GOT_TIME,
    GOT_X0,
    HEAD,
    HEAD_BITS,
    PHASE,
    X0,
)


@njit(cache=True)
def enqueue(plant_f, plant_i, nonempty, ring_x, ring_t, t, period, noise, row, has_noise,
            lower, width, packet_bits):
    """Sensors whose phase is t mod period add x(t) (+ measurement noise lower + width u,
    u = noise[row, e, i, n] the generator's raw U[0, 1) draw) to their buffer, a FIFO ring of
    L packets (head index, count); a full buffer first drops its oldest packet (the head
    moves on, ``DROPPED`` counts it). A packet that arrives in an empty buffer, or becomes
    the head after a drop, has all its bits left to send."""
    e_n, n_n = plant_f.shape[1], plant_f.shape[2]
    cap = ring_x.shape[2]
    off = t % period
    for e in range(e_n):
        for n in range(n_n):
            if plant_i[PHASE, e, n] != off:
                continue
            count = plant_i[COUNT, e, n]
            if count == cap:
                plant_i[DROPPED, e, n] += 1
                head = plant_i[HEAD, e, n] + 1
                plant_i[HEAD, e, n] = 0 if head == cap else head
                count -= 1
                plant_f[HEAD_BITS, e, n] = packet_bits
            elif count == 0:
                plant_f[HEAD_BITS, e, n] = packet_bits
            tail = plant_i[HEAD, e, n] + count
            if tail >= cap:
                tail -= cap
            for i in range(4):
                v = plant_f[X0 + i, e, n]
                if has_noise:
                    v = v + (lower + width * noise[row, e, i, n])
                ring_x[e, n, tail, i] = v
            ring_t[e, n, tail] = t
            plant_i[COUNT, e, n] = count + 1
            plant_i[GENERATED, e, n] += 1
            nonempty[e, n] = True


@njit(inline="always")
def deliver(plant_f, plant_i, ring_x, ring_t, e, n, done):
    """The ``done`` oldest packets of buffer (e, n) have been received (``done`` > 0): the
    newest of them, its state and sampling time, goes to the access point's inbox (``GOT``:
    the controller uses the freshest state it has, paper Sec. II), the ring's head moves past
    them and ``DELIVERED`` counts them. The count and the head's bits are the caller's."""
    cap = ring_x.shape[2]
    head = plant_i[HEAD, e, n]
    newest = head + done - 1  # < 2 cap: a wrap is one subtraction
    if newest >= cap:
        newest -= cap
    plant_i[GOT, e, n] = 1
    for i in range(4):
        plant_f[GOT_X0 + i, e, n] = ring_x[e, n, newest, i]
    plant_i[GOT_TIME, e, n] = ring_t[e, n, newest]
    head += done
    plant_i[HEAD, e, n] = head - cap if head >= cap else head
    plant_i[DELIVERED, e, n] += done
