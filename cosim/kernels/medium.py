"""The radio's event, one (sub-)slot: **the SINR** of every transmitting link (paper eq. (5):
p_n g_nn / (sum_{m != n} p_m g_mn + sigma^2), summed transmitter by transmitter), the Shannon
rate B log2(1 + SINR), the buffer drain (eq. (6)), the newest delivered packet into the
controller's inbox and the SINR metric; in a round-robin sub-slot only the owner's column.
With ``radio.link_model: finite_blocklength`` the drained packets are decoded with the normal
approximation (cosim/kernels/link.py) and a lost one stays in the buffer.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, uint64

from cosim.kernels.buffers import deliver
from cosim.kernels.layout import (
    ACC_I,
    ACC_N,
    ACC_W,
    COUNT,
    HEAD_BITS,
    LOST,
    R_BITS,
    R_BW,
    R_DUR,
    R_NOISE,
    SINR,
    SINR_DB_SUM,
    TX,
    TX_COUNT,
)
from cosim.kernels.link import dispersion, fbl_slot


@njit(cache=True)
def subslot(plant_f, plant_i, nonempty, ring_x, ring_t, gain, power, active, isolated, owner,
            radio, meter_f, meter_i, fbl, link_keys, tick):
    """One (sub-)slot of the shared band: who transmits (``active`` with data; only column
    ``owner`` if >= 0: round robin, one transmitter, so nobody interferes), their SINR
    p g_nn / (sum_{m != n} p_m g_mn + sigma^2) (eq. (5); noise only if ``isolated``), the
    Shannon rate B log2(1 + SINR) over the slot duration, the buffer drain of that many bits
    (oldest packet first: whole packets leave, the head keeps the bits it has left; less than
    1e-9 of a packet left counts as sent, a margin for rounding), the newest completed
    packet's state into the controller's inbox, and the SINR (dB) metric. plant_i[TX] and
    plant_f[SINR] say who transmitted and at what SINR (observers). ``fbl``: the
    finite-blocklength link instead of the drain
    ([`cosim.kernels.link.fbl_slot`][cosim.kernels.link.fbl_slot]), with n = B x duration channel
    uses, the episode's LINK_ERROR words ``link_keys[e]`` and the draws of tick ``tick`` = t I + j
    at counters ((tick N + n) L + k)."""
    e_n, n_n = plant_f.shape[1], plant_f.shape[2]
    noise_mw, bw, dur, pbits = radio[R_NOISE], radio[R_BW], radio[R_DUR], radio[R_BITS]
    cap = ring_x.shape[2]
    n_lo, n_hi = (owner, owner + 1) if owner >= 0 else (0, n_n)
    interfere = not isolated and owner < 0
    rec = np.empty(n_n)
    idx = np.empty(n_n, dtype=np.int64)
    bits_a = np.empty(n_n)
    disp_a = np.empty(n_n)
    uses = bw * dur  # n = B T channel uses of the slot (finite blocklength)
    plant_i[TX, :, :] = 0
    for e in range(e_n):
        for n in range(n_lo, n_hi):
            if active[e, n] and nonempty[e, n]:
                plant_i[TX, e, n] = 1
        if interfere:
            rec[:] = 0.0
            for m in range(n_n):  # received[n] = sum_m p_m g_mn, transmitters in order
                if plant_i[TX, e, m]:
                    p = power[e, m]
                    for n in range(n_n):
                        rec[n] += p * gain[e, m, n]
        sdb, cnt = 0.0, 0
        for n in range(n_lo, n_hi):
            if not plant_i[TX, e, n]:
                continue
            signal = power[e, n] * gain[e, n, n]
            if interfere:
                sinr = signal / (max(rec[n] - signal, 0.0) + noise_mw)
            else:
                sinr = signal / noise_mw
            plant_f[SINR, e, n] = sinr
            idx[cnt] = n
            cnt += 1
        for k in range(cnt):  # the transcendental calls in one tight loop
            sinr = plant_f[SINR, e, idx[k]]
            sdb += 10.0 * math.log10(sinr)
            bits_a[k] = bw * math.log2(1.0 + sinr) * dur
        if fbl:  # the finite-blocklength link: n V of the slot, then its drain
            key, gamma = link_keys[e, 0], link_keys[e, 1]
            for k in range(cnt):
                disp_a[k] = uses * dispersion(plant_f[SINR, e, idx[k]])
            for k in range(cnt):
                n = idx[k]
                c0 = (uint64(tick) * uint64(n_n) + uint64(n)) * uint64(cap)
                count = plant_i[COUNT, e, n]
                done, left, a_n, a_i, a_w, lost = fbl_slot(
                    count, plant_f[HEAD_BITS, e, n], plant_f[ACC_N, e, n], plant_f[ACC_I, e, n],
                    plant_f[ACC_W, e, n], bits_a[k], uses, disp_a[k], pbits, key, gamma, c0)
                if done != 0:  # the inbox and the buffer as in the Shannon drain
                    deliver(plant_f, plant_i, ring_x, ring_t, e, n, done)
                if lost:  # a packet not decoded (the scheme's feedback; cleared per TTI)
                    plant_i[LOST, e, n] = 1
                plant_i[COUNT, e, n] = count - done
                plant_f[HEAD_BITS, e, n] = left
                plant_f[ACC_N, e, n] = a_n
                plant_f[ACC_I, e, n] = a_i
                plant_f[ACC_W, e, n] = a_w
                nonempty[e, n] = count > done
            meter_f[e, SINR_DB_SUM] += sdb
            meter_i[e, TX_COUNT] += cnt
            continue
        for k in range(cnt):  # drain rate x duration bits, oldest packet first
            n = idx[k]
            bits = bits_a[k]
            count = plant_i[COUNT, e, n]
            backlog = plant_f[HEAD_BITS, e, n] + (count - 1) * pbits
            left = backlog - min(bits, backlog)
            remaining = 0
            if left > 1e-9 * pbits:  # packets still (partly) queued, with a rounding margin
                remaining = int(math.ceil(left / pbits - 1e-9))
            done = count - remaining
            if done != 0:
                deliver(plant_f, plant_i, ring_x, ring_t, e, n, done)
            plant_i[COUNT, e, n] = remaining
            plant_f[HEAD_BITS, e, n] = left - (remaining - 1) * pbits if remaining > 0 else pbits
            nonempty[e, n] = remaining > 0
        meter_f[e, SINR_DB_SUM] += sdb
        meter_i[e, TX_COUNT] += cnt
