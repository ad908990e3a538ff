"""The radio's event, one (sub-)slot: **the SINR** of every transmitting link (paper eq. (4):
p_n g_nn / (sum_{m != n} p_m g_mn + sigma^2), summed transmitter by transmitter), the Shannon
rate B log2(1 + SINR), the buffer drain (eq. (5)), the newest delivered packet into the
controller's inbox and the SINR metric; in a round-robin sub-slot only the owner's column.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cosim.kernels.layout import (
    COUNT,
    DELIVERED,
    GOT,
    GOT_TIME,
    GOT_X0,
    HEAD,
    HEAD_BITS,
    R_BITS,
    R_BW,
    R_DUR,
    R_NOISE,
    SINR,
    SINR_DB_SUM,
    TX,
    TX_COUNT,
)


@njit(cache=True)
def subslot(pf, pi, nonempty, ring, ring_t, gain, power, active, isolated, owner, radio,
            ef, ei):
    """One (sub-)slot of the shared band: who transmits (``active`` with data; only column
    ``owner`` if >= 0: round robin, one transmitter, so nobody interferes), their SINR
    p g_nn / (sum_{m != n} p_m g_mn + sigma^2) (eq. (4); noise only if ``isolated``), the
    Shannon rate over the slot duration, the buffer drain (oldest packet first; the newest
    completed packet's state into the controller's inbox:
    :meth:`cosim.buffers.PacketBuffers.transmit` for the transmitting buffers), and the SINR
    (dB) metric. pi[TX] / pf[SINR] say who transmitted and at what SINR (observers)."""
    e_n, n_n = pf.shape[1], pf.shape[2]
    noise_mw, bw, dur, pbits = radio[R_NOISE], radio[R_BW], radio[R_DUR], radio[R_BITS]
    cap = ring.shape[2]
    n_lo, n_hi = (owner, owner + 1) if owner >= 0 else (0, n_n)
    interfere = not isolated and owner < 0
    rec = np.empty(n_n)
    idx = np.empty(n_n, dtype=np.int64)
    bits_a = np.empty(n_n)
    pi[TX, :, :] = 0
    for e in range(e_n):
        for n in range(n_lo, n_hi):
            if active[e, n] and nonempty[e, n]:
                pi[TX, e, n] = 1
        if interfere:
            rec[:] = 0.0
            for m in range(n_n):  # received[n] = sum_m p_m g_mn, transmitters in order
                if pi[TX, e, m]:
                    p = power[e, m]
                    for n in range(n_n):
                        rec[n] += p * gain[e, m, n]
        sdb, cnt = 0.0, 0
        for n in range(n_lo, n_hi):
            if not pi[TX, e, n]:
                continue
            signal = power[e, n] * gain[e, n, n]
            if interfere:
                sinr = signal / (max(rec[n] - signal, 0.0) + noise_mw)
            else:
                sinr = signal / noise_mw
            pf[SINR, e, n] = sinr
            idx[cnt] = n
            cnt += 1
        for k in range(cnt):  # the transcendental calls in one tight loop
            sinr = pf[SINR, e, idx[k]]
            sdb += 10.0 * math.log10(sinr)
            bits_a[k] = bw * math.log2(1.0 + sinr) * dur
        for k in range(cnt):  # drain rate x duration bits, oldest packet first
            n = idx[k]
            bits = bits_a[k]
            count = pi[COUNT, e, n]
            backlog = pf[HEAD_BITS, e, n] + (count - 1) * pbits
            left = backlog - min(bits, backlog)
            remaining = 0
            if left > 1e-9 * pbits:  # packets still (partly) queued, with a rounding margin
                remaining = int(math.ceil(left / pbits - 1e-9))
            done = count - remaining
            if done != 0:
                head = pi[HEAD, e, n]
                newest = head + done - 1  # < 2 cap: a wrap is one subtraction
                if newest >= cap:
                    newest -= cap
                pi[GOT, e, n] = 1
                for i in range(4):
                    pf[GOT_X0 + i, e, n] = ring[e, n, newest, i]
                pi[GOT_TIME, e, n] = ring_t[e, n, newest]
                head += done
                pi[HEAD, e, n] = head - cap if head >= cap else head
                pi[DELIVERED, e, n] += done
            pi[COUNT, e, n] = remaining
            pf[HEAD_BITS, e, n] = left - (remaining - 1) * pbits if remaining > 0 else pbits
            nonempty[e, n] = remaining > 0
        ef[e, SINR_DB_SUM] += sdb
        ei[e, TX_COUNT] += cnt
