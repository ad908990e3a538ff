"""The downlink's event (``radio.downlink: over_the_air``, docs/model.md#downlink): after the
uplink of TTI t, every access point that holds a new command (its plant's inbox received a
sample in TTI t) sends it to its actuator in the downlink part of the TTI; a command that is
not received leaves the actuator holding its last force.

The SINR. By default the actuator sits with its sensor, so the power gain from access point m
to actuator n is the one between sensor n and access point m: ``gain[e, n, m, k]`` of the
uplink's matrix (reciprocity: path loss, shadowing and, within the TTI, the fading are the
same both ways; docs/model.md#downlink); placed actuators (docs/model.md#actuators) have a
matrix of their own in the same orientation. Access point n sends on the sub-bands S_n of its
uplink (its mask of the TTI's last sub-slot), its downlink power P_n split evenly over them
(as the uplink: github abodedaniel/CADIC, ``static_infactory_env_wCartPole.py``,
``dl_traffic_aware_joint_power_channel_sinr_calc``), and on each k in S_n

    SINR_{n,k} = p_{n,k} g_{n,n,k} / (sum_{m != n sending, k in S_m} p_{m,k} g_{n,m,k} + sigma_k^2).

The reception. n = |S_n| (B / K) T_dl channel uses (T_dl = ``radio.downlink_share`` of the
TTI), n C = sum_k (B / K) T_dl log2(1 + SINR_{n,k}) and n V the sum of the dispersions.
Shannon: received if n C >= b (a margin of 1e-9 b for rounding); finite blocklength: lost
with probability epsilon = Q((n C - b + log2(n) / 2) / sqrt(n V)) (Polyanskiy, Poor and Verdu
2010; cosim/kernels/link.py), decided by the uniform of counter t N + n of the episode's
DOWNLINK_ERROR words ([`cosim.rng.counter_keys`][cosim.rng.counter_keys]).

On the sparse medium ([`downlink_sparse`][cosim.kernels.downlink.downlink_sparse],
docs/model.md#sparse-interference) the sum over m runs over actuator n's kept access points
only, and the dropped ones enter as pbar_k D_n, pbar_k = (1 / N) sum_{m sending, k in S_m}
p_{m,k} (the uplink's background, cosim/kernels/sparse_medium.py, at the downlink's powers).
With the actuators at their sensors the kept ones are the transposed uplink lists: AP m is
heard at actuator n iff sensor n is in receiver m's list, through that slot's gain (the
reciprocal g[n, m]); they are read by scattering each sender's list, O(N k) per TTI.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, uint64

from cosim.kernels import layout
from cosim.kernels.counter_rng import bits as counter_bits
from cosim.kernels.counter_rng import unit
from cosim.kernels.link import SURE, dispersion, q_argument
from cosim.kernels.subband_medium import band_count


@njit(inline="always")
def _senders(plant_i, dl_sinr, power, mask, e, k_n, send, share, senders):
    """Who sends in episode e (a new command, power and a band; else the inbox flag is
    cleared: no command goes out), their per-band powers ``share`` and, in index order,
    ``senders``; returns their count."""
    count = 0
    for n in range(send.shape[0]):
        dl_sinr[0, e, n] = 0.0
        send[n] = plant_i[layout.GOT, e, n] != 0 and power[e, n] > 0.0 and mask[e, n] != 0
        if plant_i[layout.GOT, e, n] != 0 and not send[n]:
            plant_i[layout.GOT, e, n] = 0  # no power or no band: no command goes out
        if send[n]:
            share[n] = power[e, n] / band_count(mask[e, n], k_n)
            senders[count] = n
            count += 1
    return count


@njit(inline="always")
def _receive(plant_i, dl_sinr, meter_f, e, send, share, own, rec, mask, isolated, link, t):
    """The reception of every command of episode e (the module docstring's SINR, rate and
    decision) from ``own[n, k]`` = g_{n,n,k} and ``rec[n, k]`` = the power heard at actuator n
    on k with its own term included (the interference is rec - own term)."""
    radio, fbl, keys = link
    noise_mw, bw = radio[layout.R_NOISE], radio[layout.R_BW]
    dur, b = radio[layout.R_DUR], radio[layout.R_BITS]
    n_n, k_n = own.shape[0], own.shape[1]
    per_band = bw * dur  # channel uses of one sub-band in the downlink part
    sdb = 0.0
    for n in range(n_n):
        if not send[n]:
            continue
        info, uses, disp, total, c = 0.0, 0.0, 0.0, 0.0, 0
        for k in range(k_n):
            if (mask[e, n] >> k) & 1:
                signal = share[n] * own[n, k]
                interference = 0.0 if isolated else max(rec[n, k] - signal, 0.0)
                sinr = signal / (interference + noise_mw)
                info += per_band * math.log2(1.0 + sinr)
                uses += per_band
                if fbl:
                    disp += per_band * dispersion(sinr)
                total += sinr
                c += 1
        mean = total / c
        dl_sinr[0, e, n] = mean
        dl_sinr[1, e, n] = mean
        sdb += 10.0 * math.log10(mean)
        plant_i[layout.DL_SENT, e, n] += 1
        if fbl:
            x = q_argument(uses, info, disp, b)
            ok = True
            if x < SURE:  # else received whatever the draw (cosim/kernels/link.py)
                eps = 0.5 * math.erfc(x / math.sqrt(2.0))
                c0 = uint64(t) * uint64(n_n) + uint64(n)
                ok = not unit(counter_bits(keys[e, 0], keys[e, 1], c0)) < eps
        else:
            ok = info >= b - 1e-9 * b  # every bit in the downlink part (a rounding margin)
        if not ok:  # lost: the actuator holds its force
            plant_i[layout.GOT, e, n] = 0
            plant_i[layout.DL_ERRORS, e, n] += 1
    meter_f[e, layout.DL_SINR_DB_SUM] += sdb


@njit(cache=True)
def downlink(plant_i, dl_sinr, meter_f, gain, power, mask, isolated, link, t):
    """The downlink part of TTI ``t`` over the batch (the module docstring's equations):
    the senders are the plants whose inbox flag ``plant_i[GOT]`` is set; a lost command clears
    it (the decision then keeps the force: the actuator holds) and counts in ``DL_ERRORS``.
    ``gain[e, m, n, k]`` is the uplink's matrix (K = 1: [E, N, N, 1]), ``power[e, n]`` the
    access points' downlink powers (0: nothing sent), ``mask[e, n]`` their sub-bands,
    ``isolated`` drops interference; ``link`` = (radio vector of the downlink: noise per
    sub-band, sub-band width, the downlink part's duration, command bits; finite
    blocklength or not; the episodes' DOWNLINK_ERROR words). ``dl_sinr[0, e, n]`` receives the
    mean linear SINR over S_n of this TTI's senders (0 elsewhere), ``dl_sinr[1, e, n]`` keeps
    each sender's last one; ``meter_f[e,
    DL_SINR_DB_SUM]`` sums it in dB."""
    e_n, n_n, k_n = gain.shape[0], gain.shape[1], gain.shape[3]
    share = np.empty(n_n)
    send = np.empty(n_n, dtype=np.bool_)
    senders = np.empty(n_n, dtype=np.int64)  # who sends, in index order
    rec = np.empty((n_n, k_n))
    own = np.empty((n_n, k_n))
    for e in range(e_n):
        count = _senders(plant_i, dl_sinr, power, mask, e, k_n, send, share, senders)
        for n in range(n_n):
            for k in range(k_n):
                own[n, k] = gain[e, n, n, k]
        if not isolated:  # rec[n, k] = sum_m p_{m,k} g_{n,m,k}: AP m heard at actuator n,
            for i in range(count):  # only at the actuators that receive a command
                for k in range(k_n):
                    rec[senders[i], k] = 0.0
            for j in range(count):
                m = senders[j]
                p = share[m]
                for k in range(k_n):
                    if (mask[e, m] >> k) & 1:
                        for i in range(count):
                            n = senders[i]
                            rec[n, k] += p * gain[e, n, m, k]
        _receive(plant_i, dl_sinr, meter_f, e, send, share, own, rec, mask, isolated, link, t)


@njit(cache=True)
def downlink_sparse(plant_i, dl_sinr, meter_f, lists, power, mask, isolated, link, t):
    """The downlink part of TTI ``t`` on the sparse medium: as
    [`downlink`][cosim.kernels.downlink.downlink] with ``lists`` = (gain[e, r, j, k],
    index[e, r, j], dropped[e, n], transposed) in place of the matrix. ``transposed`` (the
    actuators at their sensors): the uplink's lists, receiver r = access point r, slot j from
    sensor index[e, r, j], read the other way: AP r is heard at actuator index[e, r, j] through
    gain[e, r, j, k] (reciprocity: that link is g[index, r], the module docstring), so each
    sender scatters its list. Else (placed actuators) actuator r's own lists: AP
    index[e, r, j] heard through gain[e, r, j, k]. Slot 0 is the own link either way, and
    ``dropped[e, n]`` (actuator n's dropped access points' large-scale gains) enters at the
    senders' mean power pbar_k. The sums run over m in increasing order with the own term in
    its place (slots kept in increasing m: cosim/neighbours.py), the dense kernel's order, so
    with nothing dropped the numbers are the dense kernel's."""
    gain, index, dropped, transposed = lists
    e_n, n_n, s_n, k_n = gain.shape[0], gain.shape[1], gain.shape[2], gain.shape[3]
    share = np.empty(n_n)
    send = np.empty(n_n, dtype=np.bool_)
    senders = np.empty(n_n, dtype=np.int64)
    rec = np.empty((n_n, k_n))
    own = np.empty((n_n, k_n))
    mean = np.empty(k_n)
    for e in range(e_n):
        count = _senders(plant_i, dl_sinr, power, mask, e, k_n, send, share, senders)
        for n in range(n_n):
            for k in range(k_n):
                own[n, k] = gain[e, n, 0, k]
        if isolated:
            _receive(plant_i, dl_sinr, meter_f, e, send, share, own, rec, mask, isolated, link,
                     t)
            continue
        mean[:] = 0.0  # pbar_k: the powers on sub-band k over all N, in the senders' order
        for i in range(count):
            m = senders[i]
            for k in range(k_n):
                rec[m, k] = 0.0
                if (mask[e, m] >> k) & 1:
                    mean[k] += share[m]
        for k in range(k_n):
            mean[k] /= n_n
        if transposed:  # each sender m: to itself (slot 0) and to the sensors of its list
            for i in range(count):
                m = senders[i]
                p = share[m]
                for j in range(s_n):
                    n = index[e, m, j]
                    if n >= 0 and send[n]:
                        for k in range(k_n):
                            if (mask[e, m] >> k) & 1:
                                rec[n, k] += p * gain[e, m, j, k]
        else:  # each actuator n: its access points, the own one in its place
            for i in range(count):
                n = senders[i]
                for k in range(k_n):
                    mine = False
                    for j in range(1, s_n):
                        m = index[e, n, j]
                        if m < 0:
                            break
                        if not mine and m > n:
                            rec[n, k] += share[n] * own[n, k]
                            mine = True
                        if send[m] and (mask[e, m] >> k) & 1:
                            rec[n, k] += share[m] * gain[e, n, j, k]
                    if not mine:
                        rec[n, k] += share[n] * own[n, k]
        for i in range(count):
            n = senders[i]
            for k in range(k_n):
                rec[n, k] += mean[k] * dropped[e, n]
        _receive(plant_i, dl_sinr, meter_f, e, send, share, own, rec, mask, isolated, link, t)
