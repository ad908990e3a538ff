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
arithmetic mean of the linear SINRs. The drain is the single-band kernel's
([`cosim.kernels.buffers.drain`][cosim.kernels.buffers.drain], inlined: no call per plant). With the
finite-blocklength link a packet is one codeword over the used sub-bands: n = |S_n| (B / K)
x duration channel uses, n C and n V summed over them (cosim/kernels/link.py).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cosim.kernels.buffers import drain
from cosim.kernels.layout import R_BW, R_DUR, R_NOISE, SINR, TX
from cosim.kernels.link import dispersion
from cosim.kernels.medium import count_senders, sender_arrays


@njit(inline="always")
def band_count(mask, k_n):
    """|S|: how many of the first ``k_n`` sub-bands the bit mask ``mask`` sets (bit k =
    sub-band k). Inlined into the uplink and downlink kernels of K sub-bands."""
    c = 0
    for k in range(k_n):
        if (mask >> k) & 1:
            c += 1
    return c


@njit(inline="always")
def add_band(sums, sinr, bw, dur, fbl):
    """One used sub-band's SINR into its sender's sums ``(bits, sum of SINRs, bands, n V)``:
    (B / K) log2(1 + SINR) x duration bits (eq. (6) per sub-band), the SINR, one band and, with
    the finite-blocklength link, n_k V_k of the sub-band (PPV 2010; cosim/kernels/link.py).
    Inlined into the dense and the sparse kernels of K sub-bands (same terms, same order)."""
    b, total, c, v = sums
    b += bw * math.log2(1.0 + sinr) * dur
    total += sinr
    c += 1
    if fbl:
        v += bw * dur * dispersion(sinr)
    return b, total, c, v


@njit(inline="always")
def close_sender(plant_f, out, e, n, cnt, sums, band_uses):
    """Sender n of episode e as the drain's entry ``cnt``: its SINR the mean of its used
    sub-bands' (into ``plant_f[SINR]``), its bits, n = |S_n| ``band_uses`` channel uses and n V
    into ``out`` = (senders, bits, uses, disp); returns the mean's dB for the SINR metric."""
    senders, bits, uses, disp = out
    b, total, c, v = sums
    sinr_mean = total / c
    plant_f[SINR, e, n] = sinr_mean
    senders[e, cnt] = n
    bits[e, cnt] = b
    disp[e, cnt] = v
    uses[e, cnt] = c * band_uses
    return 10.0 * math.log10(sinr_mean)


@njit(inline="always")
def close_band_senders(buffers, link, meters, out, counts, e, band, rec, on_lists):
    """Episode e's senders of a slot on K sub-bands into the drain's entries ``out`` and the
    SINR metric: on each used sub-band k the SINR share_n g_own / (I_nk + sigma^2) (``band`` =
    (used, share, gain, isolated)), I_nk = ``rec[n, k]`` minus the own signal (the dense medium:
    everything received) or ``rec[n, k]`` itself (``on_lists``: the interference heard from the
    neighbour lists; the own gain in slot 0); then the sender's sums
    ([`add_band`][cosim.kernels.subband_medium.add_band],
    [`close_sender`][cosim.kernels.subband_medium.close_sender]). Inlined into both kernels."""
    plant_f, plant_i = buffers[0], buffers[1]
    radio, fbl = link[0], link[1]
    used, share, gain, isolated = band
    noise_mw, bw, dur = radio[R_NOISE], radio[R_BW], radio[R_DUR]
    sdb, cnt = 0.0, 0
    for n in range(used.shape[1]):
        if not plant_i[TX, e, n]:
            continue
        sums = (0.0, 0.0, 0, 0.0)  # bits, sum of SINRs, bands, n V
        for k in range(gain.shape[3]):
            if (used[e, n] >> k) & 1:
                signal = share[n] * gain[e, n, 0 if on_lists else n, k]
                if isolated:
                    interference = 0.0
                elif on_lists:
                    interference = rec[n, k]
                else:
                    interference = max(rec[n, k] - signal, 0.0)
                sums = add_band(sums, signal / (interference + noise_mw), bw, dur, fbl)
        sdb += close_sender(plant_f, out, e, n, cnt, sums, bw * dur)
        cnt += 1
    count_senders(meters, counts, e, cnt, sdb)


@njit(inline="always")
def mark_band_senders(buffers, decision, used, share, e, k_n):
    """Episode e's senders of a slot on K sub-bands: those ``active`` with data and a nonzero
    ``mask`` get ``plant_i[TX]`` = 1, ``used`` = their mask (0 for the others) and ``share`` =
    their power over their sub-bands (the even split). Inlined into the dense and the sparse
    kernels of K sub-bands."""
    plant_i, nonempty = buffers[1], buffers[2]
    power, mask, active = decision[0], decision[1], decision[2]
    for n in range(used.shape[1]):
        used[e, n] = 0
        if active[e, n] and nonempty[e, n] and mask[e, n] != 0:
            plant_i[TX, e, n] = 1
            used[e, n] = mask[e, n]
            share[n] = power[e, n] / band_count(mask[e, n], k_n)


@njit(cache=True)
def subslot_subbands(buffers, link, meters, gain, decision, used, tick):
    """One (sub-)slot on K sub-bands (the module docstring's equations): ``gain[e, m, n, k]``,
    total powers ``power[e, n]``, sub-band masks ``mask[e, n]``, the ``link`` group's radio
    with the noise and the bandwidth of one sub-band (``isolated``: no interference at all);
    ``decision`` = (power, mask, active, isolated); ``used[e, n]`` receives the mask each
    transmitter used (0: silent). ``buffers``, ``link``
    and ``meters`` as in [`cosim.kernels.medium.subslot`][cosim.kernels.medium.subslot]; the drain
    and the inbox are the single-band kernel's, with the finite-blocklength link one codeword over
    the used sub-bands: n = |S_n| (B / K) x duration channel uses, n C and n V the sums over the
    sub-bands."""
    plant_i = buffers[1]
    isolated = decision[3]
    e_n, n_n, k_n = gain.shape[0], gain.shape[1], gain.shape[3]
    rec = np.empty((n_n, k_n))
    share = np.empty(n_n)
    # bits, channel uses and n V of each sender, summed over its sub-bands
    out, counts = sender_arrays(e_n, n_n, (e_n, n_n))
    plant_i[TX, :, :] = 0
    for e in range(e_n):
        mark_band_senders(buffers, decision, used, share, e, k_n)
        rec[:, :] = 0.0
        for m in range(n_n):  # received[n, k] = sum_m p_{m,k} g_{m,n,k}, transmitters in order
            if plant_i[TX, e, m] and not isolated:
                p = share[m]
                for k in range(k_n):
                    if (used[e, m] >> k) & 1:
                        for n in range(n_n):
                            rec[n, k] += p * gain[e, m, n, k]
        close_band_senders(buffers, link, meters, out, counts, e, (used, share, gain, isolated),
                           rec, False)
    drain(buffers, link, out[0], counts, out[1], out[2], out[3], tick)  # the summed bits
