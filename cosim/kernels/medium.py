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


@njit(inline="always")
def sender_arrays(e_n, n_n, per_link):
    """The drain's entries of one slot, filled per episode: (senders, bits, uses, disp) and the
    senders' ``counts``; ``uses`` and ``disp`` (n and n V) are [E, N] with the
    finite-blocklength link or a sub-band split, else [1, 1] (``per_link``), left for the
    kernel to fill. Inlined into every slot kernel."""
    senders = np.empty((e_n, n_n), dtype=np.int64)  # who transmits, per episode
    counts = np.empty(e_n, dtype=np.int64)
    bits = np.empty((e_n, n_n))  # bits (and, per link, channel uses and n V) of each sender
    uses = np.empty(per_link)
    disp = np.empty(per_link)
    return (senders, bits, uses, disp), counts


@njit(inline="always")
def record_sender(plant_f, idx, e, n, cnt, sinr):
    """Sender n of episode e as entry ``cnt`` of the slot (``idx``: the episode's senders), its
    SINR into ``plant_f[SINR]``; returns the next entry. Inlined into the single-band kernels."""
    plant_f[SINR, e, n] = sinr
    idx[cnt] = n
    return cnt + 1


@njit(inline="always")
def shannon_senders(plant_f, out, e, cnt, bw, dur, fbl):
    """The ``cnt`` senders of episode e (``out[0][e]``, their SINRs in ``plant_f[SINR]``) on one
    band: B log2(1 + SINR) x duration bits each (eq. (6)) and, with the finite-blocklength link,
    n V (cosim/kernels/link.py); returns the sum of their SINRs in dB (the transcendental calls
    in one tight loop). Inlined into the dense and the sparse single-band kernels."""
    senders, bits, uses, disp = out
    idx = senders[e]
    sdb = 0.0
    for k in range(cnt):
        sinr = plant_f[SINR, e, idx[k]]
        sdb += 10.0 * math.log10(sinr)
        bits[e, k] = bw * math.log2(1.0 + sinr) * dur
    if fbl:  # the finite-blocklength link: n V of the slot
        for k in range(cnt):
            disp[e, k] = uses[e, k] * dispersion(plant_f[SINR, e, idx[k]])
    return sdb


@njit(inline="always")
def count_senders(meters, counts, e, cnt, sdb):
    """Episode e's ``cnt`` senders of the slot into the drain's ``counts`` and the SINR metric
    (their dB sum, their number). Inlined into every slot kernel."""
    meter_f, meter_i = meters
    counts[e] = cnt
    meter_f[e, SINR_DB_SUM] += sdb
    meter_i[e, TX_COUNT] += cnt


@njit(cache=True)
def subslot(buffers, link, meters, gain, decision, tick):
    """One (sub-)slot of the shared band: who transmits (``active`` with data; only column
    ``owner`` if >= 0: round robin, one transmitter, so nobody interferes), their SINR
    p g_nn / (sum_{m != n} p_m g_mn + sigma^2) (eq. (5); noise only if ``isolated``), the
    Shannon rate B log2(1 + SINR) over the slot duration, the buffer drain of that many bits
    ([`cosim.kernels.buffers.drain`][cosim.kernels.buffers.drain]: whole packets leave, the newest
    completed one's state goes into the controller's inbox), and the SINR (dB) metric. plant_i[TX]
    and plant_f[SINR] say who transmitted and at what SINR (observers).

    ``buffers`` and ``link`` are the groups of cosim/kernels/buffers.py, ``meters`` =
    (meter_f, meter_i); ``gain[e, m, n]`` this slot's channel and ``decision`` = (power[e, n],
    active[e, n], isolated, owner) the scheme's; ``tick`` = t I + j (the finite-blocklength
    link's draws)."""
    plant_f, plant_i, nonempty = buffers[0], buffers[1], buffers[2]
    radio, fbl = link[0], link[1]
    power, active, isolated, owner = decision
    e_n, n_n = plant_f.shape[1], plant_f.shape[2]
    noise_mw, bw, dur = radio[R_NOISE], radio[R_BW], radio[R_DUR]
    n_lo, n_hi = (owner, owner + 1) if owner >= 0 else (0, n_n)
    interfere = not isolated and owner < 0
    rec = np.empty(n_n)
    # n = B T channel uses of the slot, per link with the finite-blocklength link
    out, counts = sender_arrays(e_n, n_n, (e_n, n_n) if fbl else (1, 1))
    out[2][:, :] = bw * dur
    idx_all = out[0]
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
        cnt = 0
        idx = idx_all[e]
        for n in range(n_lo, n_hi):
            if not plant_i[TX, e, n]:
                continue
            signal = power[e, n] * gain[e, n, n]
            heard = max(rec[n] - signal, 0.0) if interfere else 0.0
            cnt = record_sender(plant_f, idx, e, n, cnt, signal / (heard + noise_mw))
        count_senders(meters, counts, e, cnt, shannon_senders(plant_f, out, e, cnt, bw, dur, fbl))
    drain(buffers, link, out[0], counts, out[1], out[2], out[3], tick)  # rate x duration bits
