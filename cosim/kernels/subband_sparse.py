"""The sub-band allocators and the sensing on the sparse medium's neighbour graph.

The sparse medium ([`cosim.sparse_medium.SparseMedium`][cosim.sparse_medium.SparseMedium]) keeps
for each receiver n the slots j = 1..k of its strongest interferers (``index[e, n, j]`` = m,
``gain[e, n, j, k]`` = g_mn on sub-band k; slot 0 its own link) and the dropped large-scale
sum D_n = ``dropped[e, n]``. The allocators here read only those: O(N k) numbers an episode
and O(N (k + K)) work per sweep, where the dense ones of [`cosim.allocators`][cosim.allocators]
read the N^2 K gains.

- The in-list of n (who n hears) is its slots, walked in increasing transmitter index
  ([`in_order`][cosim.kernels.subband_sparse.in_order]); the out-list of n (who hears n: the
  receivers m whose slots hold n) is built once per call
  ([`out_lists`][cosim.kernels.subband_sparse.out_lists]), also in increasing index. Walking
  both in the dense loops' order makes every sum the dense one, term for term, when nothing is
  dropped (k + 1 >= N, no cut-off): the allocations are then the dense ones exactly.
- The dropped links enter as the medium's background does (docs/model.md#sparse-interference):
  each dropped interferer of n at the mean of n's dropped gains, D_n / d_n (d_n = N - 1 - the
  kept count, mean fading E|h|^2 = 1). A dropped term is counted by how many of the dropped
  subnetworks sit on each sub-band, which the counts of the assignment give in O(K).
"""

from __future__ import annotations

import numpy as np
from numba import njit

BIG = np.iinfo(np.int64).max


@njit(cache=True)
def in_order(index):
    """``order[e, n, :]``: the slots 1..S-1 of receiver n sorted by transmitter index (empty
    slots, index -1, last) and ``kept[e, n]`` how many are not empty."""
    e_n, n_n, s_n = index.shape
    order = np.empty((e_n, n_n, max(s_n - 1, 0)), dtype=np.int64)
    kept = np.zeros((e_n, n_n), dtype=np.int64)
    key = np.empty(max(s_n - 1, 0), dtype=np.int64)
    for e in range(e_n):
        for n in range(n_n):
            for j in range(1, s_n):
                m = index[e, n, j]
                key[j - 1] = m if m >= 0 else BIG
                kept[e, n] += m >= 0
            order[e, n, :] = np.argsort(key, kind="mergesort") + 1
    return order, kept


@njit(cache=True)
def out_lists(index):
    """The transposed neighbour graph of each episode: the receivers that keep transmitter n
    are ``rx[e, start[e, n]:start[e, n + 1]]`` (increasing), each in its slot ``slot[e, :]``."""
    e_n, n_n, s_n = index.shape
    start = np.zeros((e_n, n_n + 1), dtype=np.int64)
    rx = np.empty((e_n, n_n * max(s_n - 1, 1)), dtype=np.int64)
    slot = np.empty((e_n, n_n * max(s_n - 1, 1)), dtype=np.int64)
    fill = np.empty(n_n, dtype=np.int64)
    for e in range(e_n):
        for m in range(n_n):
            for j in range(1, s_n):
                if index[e, m, j] >= 0:
                    start[e, index[e, m, j] + 1] += 1
        for n in range(n_n):
            start[e, n + 1] += start[e, n]
            fill[n] = start[e, n]
        for m in range(n_n):  # receivers in increasing order: each out-list sorted
            for j in range(1, s_n):
                n = index[e, m, j]
                if n >= 0:
                    rx[e, fill[n]] = m
                    slot[e, fill[n]] = j
                    fill[n] += 1
    return start, rx, slot


@njit(cache=True)
def _argmin(cost):
    best = 0
    for k in range(1, cost.shape[0]):
        if cost[k] < cost[best]:  # ties: the lowest sub-band
            best = k
    return best


@njit(cache=True)
def sisa_sparse_batch(gain, index, dropped, a, sweeps):
    """SISA ([`cosim.allocators.sisa`][cosim.allocators.sisa], github abodedaniel/CADIC,
    ``Experiments_Scripts/Control_aware_joint_power_and_channel.py``) on the neighbour graph, in
    place on ``a[e, n]``: each move of n to argmin_k of

        sum_{m kept either way, a_m = k} (w[n, m, k] + w[m, n, k])
          + (2 c_k - kin_k - kout_k) D_n / (d_n g[n, n, k]),

    w[n, m, k] = g[m, n, k] / g[n, n, k] (a missing direction: 0), c_k the other subnetworks on
    k, kin_k / kout_k those of them in n's in- / out-list. The dropped weights in both
    directions are taken at n's mean dropped in-weight D_n / (d_n g_nn) (the out-direction's
    dropped sum is not known in O(N k); by the reciprocity of the path loss it has the same
    mean). Nothing dropped: the dense SISA's sums, in its order (module docstring)."""
    e_n, n_n, k_n = gain.shape[0], gain.shape[1], gain.shape[3]
    order, kept = in_order(index)
    start, rx, slot = out_lists(index)
    cost = np.empty(k_n)
    kin = np.empty(k_n, dtype=np.int64)
    kout = np.empty(k_n, dtype=np.int64)
    count = np.empty(k_n, dtype=np.int64)
    for e in range(e_n):
        ae = a[e]
        count[:] = 0
        for n in range(n_n):
            count[ae[n]] += 1
        for _ in range(sweeps):
            for n in range(n_n):
                cost[:] = 0.0
                kin[:] = 0
                kout[:] = 0
                i, i_end = 0, kept[e, n]
                o, o_end = start[e, n], start[e, n + 1]
                while i < i_end or o < o_end:  # the union of both lists, by index
                    mi = index[e, n, order[e, n, i]] if i < i_end else BIG
                    mo = rx[e, o] if o < o_end else BIG
                    m = min(mi, mo)
                    k = ae[m]
                    w_in, w_out = 0.0, 0.0
                    if mi == m:
                        w_in = gain[e, n, order[e, n, i], k] / gain[e, n, 0, k]
                        kin[k] += 1
                        i += 1
                    if mo == m:
                        w_out = gain[e, m, slot[e, o], k] / gain[e, m, 0, k]
                        kout[k] += 1
                        o += 1
                    cost[k] += w_in + w_out
                d = n_n - 1 - kept[e, n]
                if d > 0:
                    for k in range(k_n):
                        others = count[k] - (ae[n] == k)
                        cost[k] += ((2 * others - kin[k] - kout[k]) * dropped[e, n]
                                    / (d * gain[e, n, 0, k]))
                best = _argmin(cost)
                count[ae[n]] -= 1
                ae[n] = best
                count[best] += 1


@njit(cache=True)
def greedy_sparse_batch(gain, index, dropped, k_n, a):
    """The sequential greedy allocation
    ([`cosim.allocators.sequential_greedy`][cosim.allocators.sequential_greedy], CADIC, same
    file) on the neighbour graph: subnetworks 0..K-1 take sub-bands 0..K-1; each next
    i the sub-band of least sum_{kept j < i, a_j = k} g[j, i, k] + (c_k - kc_k) D_i / d_i,
    c_k the subnetworks j < i on k and kc_k those of them kept by i (the dropped ones at i's mean
    dropped gain). Nothing dropped: the dense sums, in its order."""
    e_n, n_n = gain.shape[0], gain.shape[1]
    order, kept = in_order(index)
    load = np.empty(k_n)
    placed = np.empty(k_n, dtype=np.int64)
    near = np.empty(k_n, dtype=np.int64)
    for e in range(e_n):
        placed[:] = 0
        for i in range(n_n):
            if i < k_n:
                a[e, i] = i
                placed[i] += 1
                continue
            load[:] = 0.0
            near[:] = 0
            for t in range(kept[e, i]):
                j = order[e, i, t]
                m = index[e, i, j]
                if m >= i:  # sorted: the rest are not placed yet
                    break
                load[a[e, m]] += gain[e, i, j, a[e, m]]
                near[a[e, m]] += 1
            d = n_n - 1 - kept[e, i]
            if d > 0:
                for k in range(k_n):
                    load[k] += (placed[k] - near[k]) * dropped[e, i] / d
            best = _argmin(load)
            a[e, i] = best
            placed[best] += 1


@njit(cache=True)
def strongest_sparse(gain, index, picks):
    """The colouring's picks on the neighbour graph: ``pick[e, i, r]`` the r-th strongest kept
    interferer of i by mean gain over the sub-bands (ties: the lower index; -1 past the kept
    ones), r < ``picks`` = min(K - 1, N - 1), as
    [`cosim.allocators.interference_graph`][cosim.allocators.interference_graph] picks among all.
    The same picks whenever i's ``picks`` strongest faded interferers are among its kept ones
    (always when nothing is dropped)."""
    e_n, n_n, s_n, kk = gain.shape[0], gain.shape[1], gain.shape[2], gain.shape[3]
    order, kept = in_order(index)
    pick = np.full((e_n, n_n, max(picks, 1)), -1, dtype=np.int64)
    g = np.empty(s_n)
    seen = np.empty(s_n, dtype=np.bool_)
    for e in range(e_n):
        for i in range(n_n):
            for t in range(kept[e, i]):
                j = order[e, i, t]
                acc = 0.0
                for k in range(kk):
                    acc += gain[e, i, j, k]
                g[t] = acc / kk  # the mean over the sub-bands
                seen[t] = False
            for r in range(min(picks, kept[e, i])):
                best = -1
                for t in range(kept[e, i]):  # increasing index: strict > keeps the lower
                    if not seen[t] and (best < 0 or g[t] > g[best]):
                        best = t
                seen[best] = True
                pick[e, i, r] = index[e, i, order[e, i, best]]
    return pick


@njit(cache=True)
def heard_sparse(gain, index, dropped, p_k, noise_mw, out):
    """``out[e, n, k]``: what access point n hears on sub-band k, sum_{kept m} p_{m,k} g_{m,n,k}
    + pbar_k D_n + sigma^2 (the sparse medium's interference, pbar_k the mean over the N
    sensors of ``p_k[e, m, k]``, the powers on k; docs/model.md#sparse-interference)."""
    e_n, n_n, s_n, k_n = gain.shape[0], gain.shape[1], gain.shape[2], gain.shape[3]
    mean = np.empty(k_n)
    for e in range(e_n):
        mean[:] = 0.0
        for m in range(n_n):
            for k in range(k_n):
                mean[k] += p_k[e, m, k]
        for n in range(n_n):
            for k in range(k_n):
                h = mean[k] / n_n * dropped[e, n]
                for j in range(1, s_n):
                    m = index[e, n, j]
                    if m >= 0:
                        h += p_k[e, m, k] * gain[e, n, j, k]
                out[e, n, k] = h + noise_mw
