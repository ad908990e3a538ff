"""The radio's event with K > 1 sub-bands: one (sub-)slot of K co-channel sets.

A subnetwork n transmits on the set S_n of sub-bands of its bit mask (``mask[e, n]``, bit k
= sub-band k), its power P_n split evenly over them (the authors' rule, github
abodedaniel/CADIC, ``System_Environments/static_infactory_env_wCartPole.py``):
p_{n,k} = P_n / |S_n| for k in S_n. On each used sub-band k the SINR has co-channel
interference only, from the transmitters on that sub-band (paper eq. (5) per sub-band):

    SINR_{n,k} = p_{n,k} g_{n,n,k} / (sum_{m != n, k in S_m} p_{m,k} g_{m,n,k} + sigma_k^2),
    sigma_k^2 = k T (B / K) F,

and the bits drained in the slot are the sum over the used sub-bands (eq. (6) per TTI):

    bits_n = sum_{k in S_n} (B / K) log2(1 + SINR_{n,k}) x duration.

The plant's SINR (the metric and the trace) is the power-weighted mean over its used
sub-bands, sum_k p_{n,k} SINR_{n,k} / sum_k p_{n,k}, which with the even split is the
arithmetic mean of the linear SINRs. The drain itself is the single-band kernel's
(:func:`cosim.kernels.medium.subslot`), written out again here on purpose: a compiled call
per plant with array arguments would cost more than the arithmetic. With the
finite-blocklength link a packet is one codeword over the used sub-bands: n = |S_n| (B / K)
x duration channel uses, n C and n V summed over them (cosim/kernels/link.py).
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
def subslot_subbands(plant_f, plant_i, nonempty, ring_x, ring_t, gain, power, mask, active,
                     isolated, radio, meter_f, meter_i, used, fbl, link_keys, tick):
    """One (sub-)slot on K sub-bands (the module docstring's equations): ``gain[e, m, n, k]``,
    total powers ``power[e, n]``, sub-band masks ``mask[e, n]``, ``radio`` with the noise and
    the bandwidth of one sub-band (``isolated``: no interference at all); ``used[e, n]``
    receives the mask each transmitter used (0: silent). The drain and the inbox as in the
    single-band kernel; ``fbl``: the finite-blocklength link
    (:func:`cosim.kernels.link.fbl_slot`) with one codeword over the used sub-bands:
    n = |S_n| (B / K) x duration channel uses, n C and n V the sums over the sub-bands, one
    draw per completed packet as in :func:`cosim.kernels.medium.subslot`."""
    e_n, n_n, k_n = gain.shape[0], gain.shape[1], gain.shape[3]
    noise_mw, bw, dur, pbits = radio[R_NOISE], radio[R_BW], radio[R_DUR], radio[R_BITS]
    cap = ring_x.shape[2]
    rec = np.empty((n_n, k_n))
    share = np.empty(n_n)
    idx = np.empty(n_n, dtype=np.int64)
    bits_a = np.empty(n_n)
    disp_a = np.empty(n_n)
    uses_a = np.empty(n_n)
    plant_i[TX, :, :] = 0
    for e in range(e_n):
        for n in range(n_n):
            used[e, n] = 0
            if active[e, n] and nonempty[e, n] and mask[e, n] != 0:
                plant_i[TX, e, n] = 1
                used[e, n] = mask[e, n]
                c = 0
                for k in range(k_n):
                    if (mask[e, n] >> k) & 1:
                        c += 1
                share[n] = power[e, n] / c
        rec[:, :] = 0.0
        for m in range(n_n):  # received[n, k] = sum_m p_{m,k} g_{m,n,k}, transmitters in order
            if plant_i[TX, e, m] and not isolated:
                p = share[m]
                for k in range(k_n):
                    if (used[e, m] >> k) & 1:
                        for n in range(n_n):
                            rec[n, k] += p * gain[e, m, n, k]
        sdb, cnt = 0.0, 0
        for n in range(n_n):
            if not plant_i[TX, e, n]:
                continue
            bits, total, c, disp = 0.0, 0.0, 0, 0.0
            for k in range(k_n):
                if (used[e, n] >> k) & 1:
                    signal = share[n] * gain[e, n, n, k]
                    interference = 0.0 if isolated else max(rec[n, k] - signal, 0.0)
                    sinr = signal / (interference + noise_mw)
                    bits += bw * math.log2(1.0 + sinr) * dur
                    total += sinr
                    c += 1
                    if fbl:  # n_k V_k of this sub-band (PPV 2010), summed
                        disp += bw * dur * dispersion(sinr)
            sinr_mean = total / c
            plant_f[SINR, e, n] = sinr_mean
            sdb += 10.0 * math.log10(sinr_mean)
            idx[cnt] = n
            bits_a[cnt] = bits
            disp_a[cnt] = disp
            uses_a[cnt] = c * (bw * dur)
            cnt += 1
        if fbl:  # the finite-blocklength link: one codeword over the used sub-bands
            key, gamma = link_keys[e, 0], link_keys[e, 1]
            for j in range(cnt):
                n = idx[j]
                c0 = (uint64(tick) * uint64(n_n) + uint64(n)) * uint64(cap)
                count = plant_i[COUNT, e, n]
                done, left, a_n, a_i, a_w, lost = fbl_slot(
                    count, plant_f[HEAD_BITS, e, n], plant_f[ACC_N, e, n], plant_f[ACC_I, e, n],
                    plant_f[ACC_W, e, n], bits_a[j], uses_a[j], disp_a[j], pbits, key, gamma, c0)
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
        for j in range(cnt):  # drain bits, oldest packet first (the single-band kernel's)
            n = idx[j]
            bits = bits_a[j]
            count = plant_i[COUNT, e, n]
            backlog = plant_f[HEAD_BITS, e, n] + (count - 1) * pbits
            left = backlog - min(bits, backlog)
            remaining = 0
            if left > 1e-9 * pbits:
                remaining = int(math.ceil(left / pbits - 1e-9))
            done = count - remaining
            if done != 0:
                deliver(plant_f, plant_i, ring_x, ring_t, e, n, done)
            plant_i[COUNT, e, n] = remaining
            plant_f[HEAD_BITS, e, n] = left - (remaining - 1) * pbits if remaining > 0 else pbits
            nonempty[e, n] = remaining > 0
        meter_f[e, SINR_DB_SUM] += sdb
        meter_i[e, TX_COUNT] += cnt
