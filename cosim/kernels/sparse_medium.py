"""The radio's event on the sparse medium (``radio.interference.medium: sparse``): the SINR of
every transmitting link from its receiver's neighbour list (cosim/neighbours.py) plus the
background of the dropped interferers, then the rates, the drain and the metrics of the dense
kernels ([`cosim.kernels.medium.subslot`][cosim.kernels.medium.subslot],
[`cosim.kernels.subband_medium.subslot_subbands`][cosim.kernels.subband_medium.subslot_subbands]).

Receiver n keeps the slots j = 1..k (``index[e, n, j]`` = m >= 0, ``gain[e, n, j]`` = g_mn;
slot 0 is its own link) and the dropped large-scale sum D_n = ``dropped[e, n]``:

    SINR_n = p_n g_nn / (sum_{kept m, transmitting} p_m g_mn + pbar D_n + sigma^2),
    pbar = (1 / N) sum_{m transmitting} p_m,

paper eq. (5) with the dropped interferers at the slot's mean power and their mean fading
(E|h|^2 = 1): docs/model.md#sparse-interference bounds the error. With K > 1 sub-bands the
same per sub-band k, pbar_k the mean of the powers p_{m,k} on k (zero for those off k).
Work per slot: O(N k) (K: O(N k K)).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from cosim.kernels.buffers import drain
from cosim.kernels.layout import R_BW, R_DUR, R_NOISE, TX
from cosim.kernels.medium import count_senders, record_sender, sender_arrays, shannon_senders
from cosim.kernels.subband_medium import close_band_senders, mark_band_senders


@njit(cache=True)
def subslot_sparse(buffers, link, meters, lists, decision, tick):
    """One (sub-)slot of the shared band on the sparse medium (module docstring); arguments as
    [`cosim.kernels.medium.subslot`][cosim.kernels.medium.subslot] with ``lists`` = (the gains of
    the kept links ``gain[e, n, j]``, their transmitters ``index[e, n, j]``, the dropped sums
    ``dropped[e, n]``) in place of the dense gains."""
    plant_f, plant_i, nonempty = buffers[0], buffers[1], buffers[2]
    radio, fbl = link[0], link[1]
    gain, index, dropped = lists
    power, active, isolated, owner = decision
    e_n, n_n, s_n = gain.shape[0], gain.shape[1], gain.shape[2]
    noise_mw, bw, dur = radio[R_NOISE], radio[R_BW], radio[R_DUR]
    n_lo, n_hi = (owner, owner + 1) if owner >= 0 else (0, n_n)
    interfere = not isolated and owner < 0
    out, counts = sender_arrays(e_n, n_n, (e_n, n_n) if fbl else (1, 1))
    out[2][:, :] = bw * dur  # n = B T channel uses of the slot
    idx_all = out[0]
    plant_i[TX, :, :] = 0
    for e in range(e_n):
        total = 0.0
        for n in range(n_lo, n_hi):
            if active[e, n] and nonempty[e, n]:
                plant_i[TX, e, n] = 1
                total += power[e, n]
        mean = total / n_n  # pbar: the dropped interferers at the slot's mean power
        cnt = 0
        idx = idx_all[e]
        for n in range(n_lo, n_hi):
            if not plant_i[TX, e, n]:
                continue
            heard = 0.0
            if interfere:
                heard = mean * dropped[e, n]
                for j in range(1, s_n):
                    m = index[e, n, j]
                    if m >= 0 and plant_i[TX, e, m]:
                        heard += power[e, m] * gain[e, n, j]
            cnt = record_sender(plant_f, idx, e, n, cnt,
                                power[e, n] * gain[e, n, 0] / (heard + noise_mw))
        count_senders(meters, counts, e, cnt, shannon_senders(plant_f, out, e, cnt, bw, dur, fbl))
    drain(buffers, link, out[0], counts, out[1], out[2], out[3], tick)


@njit(cache=True)
def subslot_sparse_subbands(buffers, link, meters, lists, decision, used, tick):
    """One (sub-)slot on K sub-bands on the sparse medium: the even power split, the per
    sub-band SINR and the summed bits of
    [`cosim.kernels.subband_medium.subslot_subbands`][cosim.kernels.subband_medium.subslot_subbands]
    (its ``decision`` = (power, mask, active, isolated) and ``used``), the interference from the
    neighbour lists ``lists`` = (gain[e, n, j, k], index, dropped) plus pbar_k D_n."""
    plant_i = buffers[1]
    gain, index, dropped = lists
    isolated = decision[3]
    e_n, n_n, s_n, k_n = gain.shape[0], gain.shape[1], gain.shape[2], gain.shape[3]
    share = np.empty(n_n)
    mean = np.empty(k_n)
    rec = np.empty((n_n, k_n))
    out, counts = sender_arrays(e_n, n_n, (e_n, n_n))
    plant_i[TX, :, :] = 0
    for e in range(e_n):
        mark_band_senders(buffers, decision, used, share, e, k_n)
        mean[:] = 0.0  # pbar_k: the powers on sub-band k over all N, in the senders' order
        for n in range(n_n):
            if plant_i[TX, e, n]:
                for k in range(k_n):
                    if (used[e, n] >> k) & 1:
                        mean[k] += share[n]
        for k in range(k_n):
            mean[k] /= n_n
        for n in range(n_n):  # heard[n, k]: the kept links on k plus pbar_k D_n
            if plant_i[TX, e, n] and not isolated:
                for k in range(k_n):
                    if (used[e, n] >> k) & 1:
                        heard = mean[k] * dropped[e, n]
                        for j in range(1, s_n):
                            m = index[e, n, j]
                            if m >= 0 and (used[e, m] >> k) & 1:
                                heard += share[m] * gain[e, n, j, k]
                        rec[n, k] = heard
        close_band_senders(buffers, link, meters, out, counts, e, (used, share, gain, isolated),
                           rec, True)
    drain(buffers, link, out[0], counts, out[1], out[2], out[3], tick)
