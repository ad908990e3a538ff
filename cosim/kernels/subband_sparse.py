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
def sisa_graph(index):
    """The union of each receiver n's in- and out-list, by increasing index, for SISA:
    entries ``ptr[e, n]:ptr[e, n + 1]`` of ``mm[e, :]`` (the other subnetwork m),
    ``slot_in`` (m's slot in n's list, -1: n drops m) and ``slot_out`` (n's slot in m's list,
    -1: m drops n); ``kept[e, n]`` the kept count. O(N k log k), once per set of lists."""
    e_n, n_n, s_n = index.shape
    order, kept = in_order(index)
    start, rx, slot = out_lists(index)
    width = max(2 * n_n * (s_n - 1), 1)
    ptr = np.zeros((e_n, n_n + 1), dtype=np.int64)
    mm = np.empty((e_n, width), dtype=np.int64)
    slot_in = np.empty((e_n, width), dtype=np.int64)
    slot_out = np.empty((e_n, width), dtype=np.int64)
    for e in range(e_n):
        t = 0
        for n in range(n_n):
            ptr[e, n] = t
            i, i_end = 0, kept[e, n]
            o, o_end = start[e, n], start[e, n + 1]
            while i < i_end or o < o_end:
                mi = index[e, n, order[e, n, i]] if i < i_end else BIG
                mo = rx[e, o] if o < o_end else BIG
                m = min(mi, mo)
                mm[e, t], slot_in[e, t], slot_out[e, t] = m, -1, -1
                if mi == m:
                    slot_in[e, t] = order[e, n, i]
                    i += 1
                if mo == m:
                    slot_out[e, t] = slot[e, o]
                    o += 1
                t += 1
        ptr[e, n_n] = t
    return ptr, mm, slot_in, slot_out, kept


@njit(cache=True)
def sisa_sparse_run(gain, graph, dropped, a, sweeps):
    """[`sisa_sparse_batch`][cosim.kernels.subband_sparse.sisa_sparse_batch] on the graph of
    [`sisa_graph`][cosim.kernels.subband_sparse.sisa_graph] (made once for the lists): the
    pair weights w[n, m, k] + w[m, n, k] of every entry and sub-band first (O(N k K)), then
    the sweeps (O(N (k + K)) each)."""
    ptr, mm, slot_in, slot_out, kept = graph
    e_n, n_n, k_n = gain.shape[0], gain.shape[1], gain.shape[3]
    cost = np.empty(k_n)
    near = np.empty(k_n, dtype=np.int64)
    count = np.empty(k_n, dtype=np.int64)
    pair = np.empty((mm.shape[1], k_n))
    both = np.empty(mm.shape[1], dtype=np.int64)
    for e in range(e_n):
        for n in range(n_n):
            for t in range(ptr[e, n], ptr[e, n + 1]):
                m, j_in, j_out = mm[e, t], slot_in[e, t], slot_out[e, t]
                both[t] = (j_in >= 0) + (j_out >= 0)
                for k in range(k_n):
                    w_in = gain[e, n, j_in, k] / gain[e, n, 0, k] if j_in >= 0 else 0.0
                    w_out = gain[e, m, j_out, k] / gain[e, m, 0, k] if j_out >= 0 else 0.0
                    pair[t, k] = w_in + w_out
        ae = a[e]
        count[:] = 0
        for n in range(n_n):
            count[ae[n]] += 1
        for _ in range(sweeps):
            for n in range(n_n):
                cost[:] = 0.0
                near[:] = 0
                for t in range(ptr[e, n], ptr[e, n + 1]):  # the dense loop's order
                    k = ae[mm[e, t]]
                    cost[k] += pair[t, k]
                    near[k] += both[t]
                d = n_n - 1 - kept[e, n]
                if d > 0:
                    for k in range(k_n):
                        others = count[k] - (ae[n] == k)
                        cost[k] += ((2 * others - near[k]) * dropped[e, n]
                                    / (d * gain[e, n, 0, k]))
                best = _argmin(cost)
                count[ae[n]] -= 1
                ae[n] = best
                count[best] += 1


def sisa_sparse_batch(gain: np.ndarray, index: np.ndarray, dropped: np.ndarray, a: np.ndarray,
                      sweeps: int) -> None:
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
    sisa_sparse_run(gain, sisa_graph(index), dropped, a, sweeps)


@njit(cache=True)
def greedy_sparse_run(gain, index, dropped, k_n, a, lists):
    """[`greedy_sparse_batch`][cosim.kernels.subband_sparse.greedy_sparse_batch] with
    ``lists`` = [`in_order`][cosim.kernels.subband_sparse.in_order]``(index)`` made once."""
    order, kept = lists
    e_n, n_n = gain.shape[0], gain.shape[1]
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


def greedy_sparse_batch(gain: np.ndarray, index: np.ndarray, dropped: np.ndarray, k_n: int,
                        a: np.ndarray) -> None:
    """The sequential greedy allocation
    ([`cosim.allocators.sequential_greedy`][cosim.allocators.sequential_greedy], CADIC, same
    file) on the neighbour graph: subnetworks 0..K-1 take sub-bands 0..K-1; each next
    i the sub-band of least sum_{kept j < i, a_j = k} g[j, i, k] + (c_k - kc_k) D_i / d_i,
    c_k the subnetworks j < i on k and kc_k those of them kept by i (the dropped ones at i's mean
    dropped gain). Nothing dropped: the dense sums, in its order."""
    greedy_sparse_run(gain, index, dropped, k_n, a, in_order(index))


@njit(cache=True)
def strongest_sparse(gain, index, picks, lists):
    """The colouring's picks on the neighbour graph: ``pick[e, i, r]`` the r-th strongest kept
    interferer of i by mean gain over the sub-bands (ties: the lower index; -1 past the kept
    ones), r < ``picks`` = min(K - 1, N - 1), as
    [`cosim.allocators.interference_graph`][cosim.allocators.interference_graph] picks among all.
    The same picks whenever i's ``picks`` strongest faded interferers are among its kept ones
    (always when nothing is dropped). ``lists``:
    [`in_order`][cosim.kernels.subband_sparse.in_order] of ``index``."""
    e_n, n_n, s_n, kk = gain.shape[0], gain.shape[1], gain.shape[2], gain.shape[3]
    order, kept = lists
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
