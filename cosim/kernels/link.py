"""The finite-blocklength link (``radio.link_model: finite_blocklength``): the drain of one
transmitter in one (sub-)slot when a packet is received only with probability 1 - epsilon.

The error probability. A packet of b bits coded over n channel uses of SINR s is lost with
the normal approximation of Polyanskiy, Poor and Verdu ("Channel coding rate in the finite
blocklength regime", IEEE Trans. Inf. Theory 56(5), 2010, Sec. IV, the AWGN channel; here in
its complex-baseband form, C and V per complex channel use, twice the real-channel values):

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

The draws. Counter-based ([`cosim.kernels.counter_rng`][cosim.kernels.counter_rng]), the episode's
LINK_ERROR words ([`cosim.rng.counter_keys`][cosim.rng.counter_keys]): the k-th packet completed by
plant n in tick tau = t I + j (TTI t, sub-slot j of I) has u = unit(bits(key, gamma, c)) with

    c = ((tau N + n) L + k),  k < L (the buffer length: at most L packets complete in a slot),

so an episode's draws depend on neither its batch nor the other draws.

The helpers are inlined into [`cosim.kernels.medium.subslot`][cosim.kernels.medium.subslot] and
[`cosim.kernels.subband_medium.subslot_subbands`][cosim.kernels.subband_medium.subslot_subbands];
numba keys its on-disk cache on the caller's file, so after an edit of this file alone clear the
kernels' ``__pycache__``.
"""

from __future__ import annotations

import math

from numba import njit, uint64

from cosim.kernels.counter_rng import bits as counter_bits
from cosim.kernels.counter_rng import unit

LOG2E_SQ = (1.0 / math.log(2.0)) ** 2  # log2(e)^2 of the dispersion V (PPV 2010)
SURE = 8.5
"""Beyond this argument of Q, epsilon = Q(x) < Q(8.5) = 9.5e-18 is below the smallest uniform
[`unit`][cosim.kernels.counter_rng.unit] can return (2^-54 = 5.6e-17): the packet is received
whatever the draw, so neither erfc nor the draw is computed (the same decision, cheaper)."""


@njit(inline="always")
def dispersion(sinr):
    """V = (1 - (1 + s)^-2) log2(e)^2, bit^2 per channel use (PPV 2010)."""
    return (1.0 - 1.0 / ((1.0 + sinr) * (1.0 + sinr))) * LOG2E_SQ


@njit(inline="always")
def q_argument(uses, info, disp, b):
    """x = (n C - b + log2(n) / 2) / sqrt(n V), the argument of Q in the normal approximation
    (PPV 2010, AWGN, complex baseband), from the totals n = ``uses``, n C = ``info`` and
    n V = ``disp``; -inf if V = 0 (SINR 0: nothing can be coded)."""
    if disp <= 0.0:
        return -math.inf
    return (info - b + 0.5 * math.log2(uses)) / math.sqrt(disp)


@njit(inline="always")
def error_probability(uses, info, disp, b):
    """epsilon = Q(x) = erfc(x / sqrt 2) / 2 with x of [`q_argument`][cosim.kernels.link.q_argument]
    (PPV 2010, AWGN, complex baseband)."""
    return 0.5 * math.erfc(q_argument(uses, info, disp, b) / math.sqrt(2.0))


@njit(inline="always")
def fbl_slot(count, head_left, acc_n, acc_i, acc_w, info, uses, disp, pbits, key, gamma, c0):
    """One transmitter's slot under the finite-blocklength rule of the module docstring, on
    scalars only (no array arguments: no reference counting per call): a buffer of ``count``
    packets of ``pbits`` bits whose head has ``head_left`` bits left and the totals
    (``acc_n``, ``acc_i``, ``acc_w``) from its earlier slots; the slot's n C = ``info`` bits
    (what the Shannon drain would move), n = ``uses`` channel uses, n V = ``disp``; the draws
    at counters c0 + k. Returns (packets delivered, the head's bits left afterwards, its
    totals, whether a packet was lost); the caller moves the buffer and the inbox."""
    backlog = head_left + (count - 1) * pbits
    drained = min(info, backlog)
    if not drained > 0.0:
        return 0, head_left, acc_n, acc_i, acc_w, False
    if not head_left < pbits:  # a fresh head (also one after a drop) has no totals yet
        acc_n, acc_i, acc_w = 0.0, 0.0, 0.0
    rest = drained
    done = 0
    lost = False
    new_left = pbits
    for k in range(count):
        seg = head_left if k == 0 else pbits
        if rest >= seg - 1e-9 * pbits:  # its last segment is in this slot (rounding margin)
            f = seg / drained
            x = q_argument(acc_n + f * uses, acc_i + f * info, acc_w + f * disp, pbits)
            rest -= seg
            acc_n, acc_i, acc_w = 0.0, 0.0, 0.0
            if x < SURE:  # else epsilon < every possible u: received (SURE)
                eps = 0.5 * math.erfc(x / math.sqrt(2.0))
                if unit(counter_bits(key, gamma, c0 + uint64(k))) < eps:
                    lost = True
                    break  # lost: it stays at the head with all its bits, the slot ends
            done += 1
        else:  # partly sent: the rest of the slot is its, its totals carry over
            f = rest / drained
            new_left = seg - rest
            acc_n += f * uses
            acc_i += f * info
            acc_w += f * disp
            break
    return done, new_left, acc_n, acc_i, acc_w, lost
