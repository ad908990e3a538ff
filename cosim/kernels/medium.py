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
from numba import njit

from cosim.kernels.buffers import drain
from cosim.kernels.layout import R_BW, R_DUR, R_NOISE, SINR, SINR_DB_SUM, TX, TX_COUNT
from cosim.kernels.link import dispersion


@njit(cache=True)
def subslot(buffers, link, meters, gain, power, active, isolated, owner, tick):
    """One (sub-)slot of the shared band: who transmits (``active`` with data; only column
    ``owner`` if >= 0: round robin, one transmitter, so nobody interferes), their SINR
    p g_nn / (sum_{m != n} p_m g_mn + sigma^2) (eq. (5); noise only if ``isolated``), the
    Shannon rate B log2(1 + SINR) over the slot duration, the buffer drain of that many bits
    ([`cosim.kernels.buffers.drain`][cosim.kernels.buffers.drain]: whole packets leave, the newest
    completed one's state goes into the controller's inbox), and the SINR (dB) metric. plant_i[TX]
    and plant_f[SINR] say who transmitted and at what SINR (observers).

    ``buffers`` and ``link`` are the groups of cosim/kernels/buffers.py, ``meters`` =
    (meter_f, meter_i); ``gain[e, m, n]``, ``power[e, n]``, ``active[e, n]`` this slot's
    channel and decisions; ``tick`` = t I + j (the finite-blocklength link's draws)."""
    plant_f, plant_i, nonempty = buffers[0], buffers[1], buffers[2]
    radio, fbl = link[0], link[1]
    meter_f, meter_i = meters
    e_n, n_n = plant_f.shape[1], plant_f.shape[2]
    noise_mw, bw, dur = radio[R_NOISE], radio[R_BW], radio[R_DUR]
    n_lo, n_hi = (owner, owner + 1) if owner >= 0 else (0, n_n)
    interfere = not isolated and owner < 0
    rec = np.empty(n_n)
    senders = np.empty((e_n, n_n), dtype=np.int64)  # who transmits, per episode
    counts = np.empty(e_n, dtype=np.int64)
    bits = np.empty((e_n, n_n))
    per_link = (e_n, n_n) if fbl else (1, 1)  # the finite-blocklength link's n and n V
    uses = np.full(per_link, bw * dur)  # n = B T channel uses of the slot
    disp = np.empty(per_link)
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
        idx = senders[e]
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
            bits[e, k] = bw * math.log2(1.0 + sinr) * dur
        if fbl:  # the finite-blocklength link: n V of the slot
            for k in range(cnt):
                disp[e, k] = uses[e, k] * dispersion(plant_f[SINR, e, idx[k]])
        counts[e] = cnt
        meter_f[e, SINR_DB_SUM] += sdb
        meter_i[e, TX_COUNT] += cnt
    drain(buffers, link, senders, counts, bits, uses, disp, tick)  # rate x duration bits
