"""The finite-blocklength link (``radio.link_model: finite_blocklength``): the drain of one
transmitter in one (sub-)slot when a packet is received only with probability 1 - epsilon.

The error probability. A packet of b bits coded over n channel uses of SINR s is lost with
the normal approximation of Polyanskiy, Poor and Verdu ("Channel coding rate in the finite
blocklength regime", IEEE Trans. Inf. Theory 56(5), 2010, eq. (296) for the AWGN channel):

    epsilon = Q((n C - b + log2(n) / 2) / sqrt(n V)),
    C = log2(1 + s)  (bit per channel use),  V = (1 - (1 + s)^-2) log2(e)^2,

with n = B T channel uses of a band B over a (sub-)slot T. Over several blocks of different
SINR (sub-bands, or the slots a packet spans) n C and n V are the sums over the blocks,
sum_j n_j C_j and sum_j n_j V_j (the normal approximation of parallel / block-fading
channels: Polyanskiy, Poor and Verdu, "Dispersion of Gaussian channels", ISIT 2009, and
Erseghe, "Coding in the finite-blocklength regime: bounds based on Laplace integrals and
their asymptotic approximations", IEEE Trans. Inf. Theory 62(12), 2016, Sec. V).

The rule (docs/short-packets.md). The transmitter schedules exactly what the Shannon drain
schedules (rate adaptation to the slot's SINR, eq. (6)): D = min(n C, backlog) bits, oldest
packet first, the head packet's remaining bits first. The slot's blocks are shared by the
segments it carries in proportion to their bits: a segment of s bits gets the fraction
f = s / D of the slot's channel uses, of its n C and of its n V (with spare capacity,
D < n C, the spare channel uses are spread over the packets too: a lower code rate). A
packet is one codeword over all the segments it was sent in: when its last segment is sent,
its totals over its slots (n, n C, n V) and b = the packet's bits give epsilon, and one
uniform u decides it: received if u >= epsilon (probability 1 - epsilon). A lost packet stays
at the head of the buffer with all its b bits (the codeword is lost, no soft combining), and
the transmission of the slot ends there: delivery is in order, so the packets behind it in
the same slot stay in the buffer untouched. A packet the drain leaves partly sent keeps its
totals so far in ``plant_f[ACC_N / ACC_I / ACC_W]`` (read only while its bits left are below
b: a fresh head, also one after a drop, has none).

The draws. Counter-based (:mod:`cosim.kernels.counter_rng`), the episode's LINK_ERROR words
(:func:`cosim.rng.counter_keys`): the k-th packet completed by plant n in tick
tau = t I + j (TTI t, sub-slot j of I) has u = unit(bits(key, gamma, c)) with

    c = ((tau N + n) L + k),  k < L (the buffer length: at most L packets complete in a slot),

so an episode's draws depend on neither its batch nor the other draws.
"""

from __future__ import annotations

import math

from numba import njit, uint64

from cosim.kernels.counter_rng import bits as counter_bits
from cosim.kernels.counter_rng import unit
from cosim.kernels.layout import (
    ACC_I,
    ACC_N,
    ACC_W,
    COUNT,
    DELIVERED,
    GOT,
    GOT_TIME,
    GOT_X0,
    HEAD,
    HEAD_BITS,
)

LOG2E_SQ = (1.0 / math.log(2.0)) ** 2  # log2(e)^2 of the dispersion V (PPV 2010, eq. (293))


@njit(inline="always")
def dispersion(sinr):
    """V = (1 - (1 + s)^-2) log2(e)^2, bit^2 per channel use (PPV 2010, eq. (293))."""
    return (1.0 - 1.0 / ((1.0 + sinr) * (1.0 + sinr))) * LOG2E_SQ


@njit(inline="always")
def error_probability(uses, info, disp, b):
    """epsilon = Q((n C - b + log2(n) / 2) / sqrt(n V)) (PPV 2010, eq. (296)) from the
    totals n = ``uses``, n C = ``info`` and n V = ``disp``; Q(x) = erfc(x / sqrt 2) / 2."""
    if disp <= 0.0:  # V = 0 only if the SINR is 0: nothing can be coded
        return 1.0
    x = (info - b + 0.5 * math.log2(uses)) / math.sqrt(disp)
    return 0.5 * math.erfc(x / math.sqrt(2.0))


@njit(inline="always")
def fbl_drain(plant_f, plant_i, nonempty, ring_x, ring_t, e, n, info, uses, disp, pbits, key,
              gamma, c0):
    """One transmitter's slot under the finite-blocklength rule of the module docstring:
    ``info`` = n C bits the Shannon drain would move, ``uses`` = n channel uses and ``disp``
    = n V of the slot (summed over its sub-bands), packets of ``pbits`` bits, the draws at
    counters c0 + k. Updates the buffer, the delivered count and the inbox."""
    cap = ring_x.shape[2]
    count = plant_i[COUNT, e, n]
    head_left = plant_f[HEAD_BITS, e, n]
    backlog = head_left + (count - 1) * pbits
    drained = min(info, backlog)
    if not drained > 0.0:
        return
    if head_left < pbits:  # the partly sent head's totals from its earlier slots
        acc_n, acc_i, acc_w = plant_f[ACC_N, e, n], plant_f[ACC_I, e, n], plant_f[ACC_W, e, n]
    else:
        acc_n, acc_i, acc_w = 0.0, 0.0, 0.0
    rest = drained
    done = 0
    new_left = pbits  # the head's bits left afterwards
    for k in range(count):
        seg = head_left if k == 0 else pbits
        if rest >= seg - 1e-9 * pbits:  # its last segment is in this slot (rounding margin)
            f = seg / drained
            eps = error_probability(acc_n + f * uses, acc_i + f * info, acc_w + f * disp,
                                    pbits)
            rest -= seg
            acc_n, acc_i, acc_w = 0.0, 0.0, 0.0
            if unit(counter_bits(key, gamma, c0 + uint64(k))) < eps:
                break  # lost: it stays at the head with all its bits, the slot ends
            done += 1
        else:  # partly sent: the rest of the slot is its, its totals carry over
            f = rest / drained
            new_left = seg - rest
            acc_n += f * uses
            acc_i += f * info
            acc_w += f * disp
            break
    plant_f[ACC_N, e, n] = acc_n
    plant_f[ACC_I, e, n] = acc_i
    plant_f[ACC_W, e, n] = acc_w
    remaining = count - done
    if done != 0:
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
    plant_i[COUNT, e, n] = remaining
    plant_f[HEAD_BITS, e, n] = new_left
    nonempty[e, n] = remaining > 0
