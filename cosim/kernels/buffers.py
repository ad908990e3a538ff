"""The sensors' FIFO buffers of L packets (paper Sec. II): the due plants' noisy states go in
([`enqueue`][cosim.kernels.buffers.enqueue], dropping the oldest packet of a full buffer), a
transmitter's bits of a (sub-)slot take packets out ([`drain`][cosim.kernels.buffers.drain], the one
drain of the single-band and the sub-band kernels, cosim/kernels/medium.py and subband_medium.py),
and the received packets reach the access point's inbox
([`deliver`][cosim.kernels.buffers.deliver]).

The kernels take the buffers as one group, the tuple ``buffers`` = (plant_f, plant_i,
nonempty, ring_x, ring_t) ([`cosim.engine.BatchState.buffers`][cosim.engine.BatchState.buffers]),
and the radio link's constants as another, ``link`` = (radio, fbl, link_keys, packet_bits): the
packed radio vector (noise, bandwidth, slot duration, packet bits: the ``R_*`` rows of
cosim/kernels/layout.py), whether the finite-blocklength link decodes the packets, its
per-episode draw words and each plant's packet size in bits ``packet_bits[e, n]`` (its class's,
``deployment.classes``; without classes every plant's is the traffic's). Plain
tuples, not named tuples or structrefs: numba types a tuple of arrays as fast as the arrays
themselves, a named tuple or a structref costs microseconds more per call.
"""

from __future__ import annotations

import math

from numba import njit, uint64

from cosim.kernels.layout import (
    ACC_I,
    ACC_N,
    ACC_W,
    COUNT,
    DELIVERED,
    DROPPED,
    GENERATED,
    GOT,
    GOT_TIME,
    HEAD,
    HEAD_BITS,
    LOST,
    PHASE,
    UL_ERRORS,
    X0,
)
from cosim.kernels.link import fbl_slot


@njit(cache=True)
def enqueue(buffers, t, period, noise, row, has_noise, lower, width, packet_bits):
    """Sensors whose phase is t mod period add x(t) (+ measurement noise lower + width u,
    u = noise[row, e, i, n] the generator's raw U[0, 1) draw; lower, width per state) to
    their buffer, a FIFO ring of L packets (head index, count); a full buffer first drops
    its oldest packet (the head moves on, ``DROPPED`` counts it). A packet that arrives in
    an empty buffer, or becomes the head after a drop, has all its bits left to send."""
    plant_f, plant_i = buffers[0], buffers[1]
    e_n, n_n = plant_f.shape[1], plant_f.shape[2]
    off = t % period
    for e in range(e_n):
        for n in range(n_n):
            if plant_i[PHASE, e, n] != off:
                continue
            enqueue_plant(buffers, e, n, t, noise, row, has_noise, lower, width, packet_bits)


@njit(inline="always")
def enqueue_plant(buffers, e, n, t, noise, row, has_noise, lower, width, packet_bits):
    """Sensor (e, n) adds x(t) to its buffer ([`enqueue`][cosim.kernels.buffers.enqueue])."""
    plant_f, plant_i, nonempty, ring_x, ring_t = buffers
    cap, nx = ring_x.shape[2], ring_x.shape[3]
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
    for i in range(nx):
        v = plant_f[X0 + i, e, n]
        if has_noise:
            v = v + (lower[i] + width[i] * noise[row, e, i, n])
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
    cap, nx = ring_x.shape[2], ring_x.shape[3]
    got0 = X0 + 2 * nx  # the inbox rows (cosim.kernels.layout.plant_rows)
    head = plant_i[HEAD, e, n]
    newest = head + done - 1  # < 2 cap: a wrap is one subtraction
    if newest >= cap:
        newest -= cap
    plant_i[GOT, e, n] = 1
    for i in range(nx):
        plant_f[got0 + i, e, n] = ring_x[e, n, newest, i]
    plant_i[GOT_TIME, e, n] = ring_t[e, n, newest]
    head += done
    plant_i[HEAD, e, n] = head - cap if head >= cap else head
    plant_i[DELIVERED, e, n] += done


@njit(inline="always")
def drain(buffers, link, senders, counts, bits, uses, disp, tick):
    """The transmitters of a (sub-)slot send their bits, oldest packet first: in episode e
    the ``counts[e]`` buffers ``senders[e, :counts[e]]``, ``bits[e, j]`` bits each. Whole
    packets leave, the head keeps the bits it has left, and the newest packet that left goes
    to the inbox ([`deliver`][cosim.kernels.buffers.deliver]).

    The Shannon link (``fbl`` false): every packet whose bits are all sent is received; less
    than 1e-9 of a packet left counts as sent, a margin for rounding. The finite-blocklength
    link ([`cosim.kernels.link.fbl_slot`][cosim.kernels.link.fbl_slot]): the slot is ``uses[e, j]``
    channel uses of n C = ``bits[e, j]`` and n V = ``disp[e, j]``, a packet completed in it is
    decoded with the draw of counter ((``tick`` N + n) L + k) of the episode's ``link_keys``, a lost
    one stays at the head (``LOST`` is set: the scheme's feedback) and the head's partial totals
    carry over.

    One pass over the batch after the SINRs, one loop per link model: the groups are
    unpacked once per slot, not per episode or transmitter (each unpacking costs reference
    counts), and the Shannon loop carries no finite-blocklength code."""
    plant_f, plant_i, nonempty, ring_x, ring_t = buffers
    _, fbl, link_keys, packet_bits = link
    n_n, cap = plant_f.shape[2], ring_x.shape[2]
    if not fbl:  # the Shannon link
        for e in range(counts.shape[0]):
            for j in range(counts[e]):
                n = senders[e, j]
                pbits = packet_bits[e, n]  # its packets' size (its class's, or everyone's)
                queued = plant_i[COUNT, e, n]
                backlog = plant_f[HEAD_BITS, e, n] + (queued - 1) * pbits
                left = backlog - min(bits[e, j], backlog)
                remaining = 0
                if left > 1e-9 * pbits:  # packets still (partly) queued, a rounding margin
                    remaining = int(math.ceil(left / pbits - 1e-9))
                done = queued - remaining
                if done != 0:
                    deliver(plant_f, plant_i, ring_x, ring_t, e, n, done)
                plant_i[COUNT, e, n] = remaining
                plant_f[HEAD_BITS, e, n] = (left - (remaining - 1) * pbits if remaining > 0
                                            else pbits)
                nonempty[e, n] = remaining > 0
        return
    for e in range(counts.shape[0]):  # the finite-blocklength link
        key, gamma = link_keys[e, 0], link_keys[e, 1]
        for j in range(counts[e]):
            n = senders[e, j]
            pbits = packet_bits[e, n]
            queued = plant_i[COUNT, e, n]
            c0 = (uint64(tick) * uint64(n_n) + uint64(n)) * uint64(cap)
            done, left, a_n, a_i, a_w, lost = fbl_slot(
                queued, plant_f[HEAD_BITS, e, n], plant_f[ACC_N, e, n],
                plant_f[ACC_I, e, n], plant_f[ACC_W, e, n], bits[e, j], uses[e, j],
                disp[e, j], pbits, key, gamma, c0)
            if lost:  # a packet not decoded (cleared per TTI), and the plant's count of them
                plant_i[LOST, e, n] = 1
                plant_i[UL_ERRORS, e, n] += 1
            plant_f[ACC_N, e, n] = a_n
            plant_f[ACC_I, e, n] = a_i
            plant_f[ACC_W, e, n] = a_w
            if done != 0:
                deliver(plant_f, plant_i, ring_x, ring_t, e, n, done)
            plant_i[COUNT, e, n] = queued - done
            plant_f[HEAD_BITS, e, n] = left
            nonempty[e, n] = queued > done
