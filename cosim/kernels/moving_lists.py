"""The compiled passes of the moving neighbour lists (cosim/moving_lists.py), over [episode,
subnetwork, slot]: the large-scale gain of one moving link
([`moving_gain`][cosim.kernels.moving_lists.moving_gain], the formula of
[`cosim.kernels.mobility.large_scale_moving`][cosim.kernels.mobility.large_scale_moving]), the
kept links' gains at the current positions
([`update_kept`][cosim.kernels.moving_lists.update_kept], O(E N k)), and the lists chosen again
from the current positions, every pair
([`refresh_all`][cosim.kernels.moving_lists.refresh_all]) or the pairs of nearby cells with the
far cells' mean ([`refresh_near`][cosim.kernels.moving_lists.refresh_near], O(E N k)); a link
that stays kept keeps its slot ([`merge_row`][cosim.kernels.moving_lists.merge_row]).

The LOS state of link m -> n compares P_LOS(d(t)) with one uniform per link and episode, as the
dense moving channel does (docs/mobility.md#los), here the uniform of counter m N + n of the
episode's ``MOVING_LOS`` keys (nothing of O(N^2) is held).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cosim.kernels.counter_rng import bits, unit
from cosim.kernels.mobility import INV_LN10, LN10_10, _field, link_exponent
from cosim.kernels.neighbours import far_field, keep, near_reach

# prm, the channel's numbers (cosim/moving_lists.py:MovingLists.prm)
P_LFC, P_SLOS, P_SNLOS, P_DC, P_DMIN, P_GRID, P_R1, P_R2 = 0, 1, 2, 3, 4, 5, 6, 7
P_CSIZE, P_LOG1MR, P_RANDOM, P_CUTOFF = 8, 9, 10, 11


@njit(inline="always")
def los_distance(keys, e, m, n, n_n, prm):
    """The distance below which link m -> n of episode e is LOS: P_LOS(d) = exp(d ln(1 - r) /
    d_clutter) > u iff d < ln(u) d_clutter / ln(1 - r) (TR 38.901 Table 7.4.2-1;
    cosim/mobility.py:los_until), u the uniform of counter m N + n (``threshold`` mode: 1/2);
    r = 0: always LOS."""
    if prm[P_LOG1MR] == 0.0:
        return math.inf
    u = 0.5
    if prm[P_RANDOM] != 0.0:
        u = unit(bits(keys[e, 0], keys[e, 1], m * n_n + n))
    return math.log(u) * prm[P_CSIZE] / prm[P_LOG1MR]


@njit(inline="always")
def moving_gain(sx, sy, ax, ay, zt, zr, los_until, prm):
    """10^(-(PL + S) / 10) of the link from a sensor at (sx, sy) to an access point at (ax, ay),
    the operations of cosim/kernels/mobility.py:large_scale_moving: d = max(|s - a|, d_min),
    LOS iff d < ``los_until``; PL_LOS = 31.84 + 21.5 log10 d + 19 log10 fc, PL_NLOS =
    max(PL_LOS, 33 + 25.5 log10 d + 20 log10 fc, 18.6 + 35.7 log10 d + 20 log10 fc) (TR 38.901
    Table 7.4.1-1); S = sigma (1 - rho) / sqrt(2 (1 + rho)) (z_tx + z_rx), rho = e^(-d / d_c)
    (Adeogun et al.)."""
    lfc = prm[P_LFC]
    dx, dy = sx - ax, sy - ay
    d = max(math.sqrt(dx * dx + dy * dy), prm[P_DMIN])
    ld = math.log(d) * INV_LN10
    pl = 31.84 + 21.5 * ld + 19.0 * lfc
    los = d < los_until
    if not los:
        pl = max(pl, max(33.0 + 25.5 * ld + 20.0 * lfc, 18.6 + 35.7 * ld + 20.0 * lfc))
    sigma = prm[P_SLOS] if los else prm[P_SNLOS]
    rho = math.exp(-d / prm[P_DC])
    s = sigma * (1.0 - rho) / math.sqrt(2.0 * (1.0 + rho)) * (zt + zr)
    return math.exp(-(pl + s) * LN10_10)


@njit(cache=True)
def fields(ap, offset, field, prm, z):
    """The unit map values at every sensor (``z[0, e, n]``) and access point (``z[1, e, n]``),
    read bilinearly from each episode's map (cosim/kernels/mobility.py:_field)."""
    e_n, n_n = ap.shape[0], ap.shape[1]
    grid, r1, r2 = prm[P_GRID], prm[P_R1], prm[P_R2]
    for e in range(e_n):
        for n in range(n_n):
            z[1, e, n] = _field(field, e, ap[e, n, 0], ap[e, n, 1], grid, r1, r2)
            z[0, e, n] = _field(field, e, ap[e, n, 0] + offset[e, n, 0],
                                ap[e, n, 1] + offset[e, n, 1], grid, r1, r2)


@njit(cache=True)
def slot_los(keys, prm, index, los):
    """The LOS distance of every kept link
    ([`los_distance`][cosim.kernels.moving_lists.los_distance]) into ``los[e, n, j]`` (after a
    refresh; an empty slot: 0)."""
    e_n, n_n, s_n = index.shape
    for e in range(e_n):
        for n in range(n_n):
            for j in range(s_n):
                m = index[e, n, j]
                los[e, n, j] = los_distance(keys, e, m, n, n_n, prm) if m >= 0 else 0.0


@njit(cache=True)
def update_kept(ap, offset, z, los, prm, index, large, scratch):
    """The large-scale gain of every kept link at the current positions, in place in
    ``large[e, n, j]`` (slot 0: n's own link; an empty slot stays 0): the operations of
    [`moving_gain`][cosim.kernels.moving_lists.moving_gain] with the links' LOS distances
    ``los[e, n, j]`` ([`slot_los`][cosim.kernels.moving_lists.slot_los]), O(E N k). Per
    receiver the loops with a library call (logarithm, exponential) are kept apart from the
    arithmetic ones, which the compiler vectorises, as in
    cosim/kernels/mobility.py:large_scale_moving; ``scratch`` [3, S]."""
    e_n, n_n, s_n = index.shape
    lfc, s_los, s_nlos, dc, dmin = prm[P_LFC], prm[P_SLOS], prm[P_SNLOS], prm[P_DC], prm[P_DMIN]
    dist, logd, corr = scratch[0], scratch[1], scratch[2]
    for e in range(e_n):
        for n in range(n_n):
            ax, ay = ap[e, n, 0], ap[e, n, 1]
            out = large[e, n]
            row = index[e, n]
            for j in range(s_n):  # the gather: each kept transmitter's sensor
                m = max(row[j], 0)
                dx = ap[e, m, 0] + offset[e, m, 0] - ax
                dy = ap[e, m, 1] + offset[e, m, 1] - ay
                dist[j] = max(math.sqrt(dx * dx + dy * dy), dmin)
            for j in range(s_n):  # the library calls
                logd[j] = math.log(dist[j])
                corr[j] = math.exp(-dist[j] / dc)
            zr = z[1, e, n]
            for j in range(s_n):  # path loss, LOS choice, shadowing
                zt = z[0, e, max(row[j], 0)]
                out[j] = link_exponent(logd[j] * INV_LN10, dist[j] < los[e, n, j], corr[j],
                                       zt + zr, lfc, s_los, s_nlos)
            for j in range(s_n):  # 10^(-(PL + S) / 10); an empty slot: 0
                out[j] = math.exp(out[j]) if row[j] >= 0 else 0.0


@njit(cache=True)
def merge_row(e, n, fresh, fresh_large, index, large, where):
    """Receiver n's new kept set (``fresh[n, 1:]``, gains ``fresh_large``) into its slots of
    episode e: a link kept before and now keeps its slot (so its fading goes on), the new ones
    take the freed slots in turn, the rest are emptied (-1, gain 0). ``where`` [N] is scratch,
    all -1 on entry and on return. The number of slots whose transmitter changed."""
    s_n = index.shape[2]
    for j in range(1, s_n):
        if fresh[n, j] >= 0:
            where[fresh[n, j]] = j
    index[e, n, 0], large[e, n, 0] = n, fresh_large[n, 0]
    free = np.empty(s_n, dtype=np.int64)
    nfree = 0
    for j in range(1, s_n):
        m = index[e, n, j]
        if m >= 0 and where[m] > 0:  # still kept: the same slot, its new gain
            large[e, n, j] = fresh_large[n, where[m]]
            where[m] = 0
        else:
            free[nfree] = j
            nfree += 1
    changed, at = 0, 0
    for j in range(1, s_n):
        m = fresh[n, j]
        if m >= 0 and where[m] > 0:  # newly kept: the next free slot
            slot = free[at]
            at += 1
            if index[e, n, slot] != m:
                changed += 1
            index[e, n, slot], large[e, n, slot] = m, fresh_large[n, j]
        if m >= 0:
            where[m] = -1
    for k in range(at, nfree):  # slots left over: empty
        if index[e, n, free[k]] >= 0:
            changed += 1
        index[e, n, free[k]], large[e, n, free[k]] = -1, 0.0
    return changed


@njit(cache=True)
def candidate_gains(e, n, cand, c_n, ap, offset, z, keys, prm, buf):
    """The gains of the links from the transmitters ``cand[:c_n]`` to receiver n of episode e
    into ``buf[0, :c_n]``: the operations of
    [`moving_gain`][cosim.kernels.moving_lists.moving_gain] with
    [`los_distance`][cosim.kernels.moving_lists.los_distance], the loops with a library call
    (logarithm, exponential) kept apart from the arithmetic ones so that the compiler
    vectorises them. ``buf`` [5, N] is scratch."""
    n_n = ap.shape[1]
    lfc, s_los, s_nlos, dc, dmin = prm[P_LFC], prm[P_SLOS], prm[P_SNLOS], prm[P_DC], prm[P_DMIN]
    never = prm[P_LOG1MR] == 0.0  # r = 0: every link LOS
    csize, random = prm[P_CSIZE], prm[P_RANDOM] != 0.0
    log1mr = -1.0 if never else prm[P_LOG1MR]
    key, gamma = keys[e, 0], keys[e, 1]
    gain, dist, logd, corr, lu = buf[0], buf[1], buf[2], buf[3], buf[4]
    ax, ay = ap[e, n, 0], ap[e, n, 1]
    for t in range(c_n):  # the gather: distances and the LOS uniforms (counter m N + n)
        m = cand[t]
        dx = ap[e, m, 0] + offset[e, m, 0] - ax
        dy = ap[e, m, 1] + offset[e, m, 1] - ay
        dist[t] = max(math.sqrt(dx * dx + dy * dy), dmin)
        lu[t] = unit(bits(key, gamma, m * n_n + n)) if random else 0.5
    for t in range(c_n):  # the library calls
        logd[t] = math.log(dist[t])
        corr[t] = math.exp(-dist[t] / dc)
        lu[t] = math.log(lu[t])
    zr = z[1, e, n]
    for t in range(c_n):  # path loss, LOS choice, shadowing
        d, ld = dist[t], logd[t] * INV_LN10
        pl = 31.84 + 21.5 * ld + 19.0 * lfc
        is_los = never or d < lu[t] * csize / log1mr
        nlos_pl = max(pl, max(33.0 + 25.5 * ld + 20.0 * lfc, 18.6 + 35.7 * ld + 20.0 * lfc))
        sigma = s_los if is_los else s_nlos
        pl = pl if is_los else nlos_pl
        rho = corr[t]
        sh = sigma * (1.0 - rho) / math.sqrt(2.0 * (1.0 + rho)) * (z[0, e, cand[t]] + zr)
        gain[t] = -(pl + sh) * LN10_10
    for t in range(c_n):  # 10^(-(PL + S) / 10)
        gain[t] = math.exp(gain[t])


@njit(cache=True)
def refresh_all(ap, offset, z, keys, prm, lists, scratch):
    """The lists of every episode chosen again from the current positions, every pair visited
    (O(E N^2), up to cosim.neighbours.EXACT_MAX subnetworks): each link's gain
    ([`candidate_gains`][cosim.kernels.moving_lists.candidate_gains]) kept or dropped by the static
    lists' rule ([`cosim.kernels.neighbours.keep`][cosim.kernels.neighbours.keep]: the k
    strongest at or above the cut-off), the dropped gains summed into ``dropped[e, n]``, the
    kept ones merged into the slots ([`merge_row`][cosim.kernels.moving_lists.merge_row]).
    ``lists`` = (index, large, dropped) [E, N, S], [E, N, S], [E, N]; ``scratch`` = (fresh
    [N, S] int, fresh_large [N, S], count [N] int, where [N] int = -1). The slots that changed."""
    index, large, dropped = lists
    fresh, fresh_large, count, where = scratch
    e_n, n_n, s_n = index.shape
    cutoff = prm[P_CUTOFF]
    changed = 0
    every = np.arange(n_n)  # every transmitter is a candidate
    buf = np.empty((5, n_n))
    row = np.zeros(n_n)  # this episode's dropped sums
    for e in range(e_n):
        fresh[:, :] = -1
        fresh_large[:, :] = 0.0
        count[:] = 0
        row[:] = 0.0
        for n in range(n_n):
            candidate_gains(e, n, every, n_n, ap, offset, z, keys, prm, buf)
            for m in range(n_n):
                keep(n, m, buf[0, m], cutoff, fresh, fresh_large, row, count)
        for n in range(n_n):
            dropped[e, n] = row[n]
            changed += merge_row(e, n, fresh, fresh_large, index, large, where)
    return changed


@njit(cache=True)
def refresh_near(ap, offset, z, keys, prm, cells, lists, scratch):
    """The lists of every episode chosen again in O(E N k), as the static lists of a large
    hall are (cosim/neighbours.py:near_lists): the transmitters sorted into square cells of
    side ``cell_m`` ([gx, gy] cells), each receiver's links from the cells within the reach of
    its cell ([`cosim.kernels.neighbours.near_reach`][cosim.kernels.neighbours.near_reach]:
    ``reach0`` cells or more until they hold ``want`` transmitters) evaluated
    ([`moving_gain`][cosim.kernels.moving_lists.moving_gain]) and kept or dropped, the farther
    cells' links added to the dropped sum as their mean gain at the cells' centres' distance
    ([`cosim.kernels.neighbours.far_field`][cosim.kernels.neighbours.far_field], with
    ``static_prm`` the static lists' numbers) times the receiver's own shadowing factor
    e^(-sigma_NLOS z_rx ln10 / (10 sqrt 2)). ``cells`` = (cell_m, gx, gy, reach0, want,
    static_prm); ``lists``, ``scratch`` as in
    [`refresh_all`][cosim.kernels.moving_lists.refresh_all]. The slots that changed."""
    cell_m, gx, gy, reach0, want, static_prm = cells
    index, large, dropped = lists
    fresh, fresh_large, count, where = scratch
    e_n, n_n, s_n = index.shape
    cutoff = prm[P_CUTOFF]
    own_k = prm[P_SNLOS] * LN10_10 / math.sqrt(2.0)
    changed = 0
    row = np.zeros(n_n)
    flat = np.empty(n_n, dtype=np.int64)
    rx = np.empty((n_n, 2), dtype=np.int64)
    counts = np.zeros((gx, gy))
    starts = np.empty(gx * gy + 1, dtype=np.int64)
    order = np.empty(n_n, dtype=np.int64)
    cand = np.empty(n_n, dtype=np.int64)  # one receiver's nearby transmitters
    buf = np.empty((5, n_n))
    for e in range(e_n):
        counts[:, :] = 0.0
        for m in range(n_n):  # the cells of the sensors (transmitters) and access points
            sx = min(max(int((ap[e, m, 0] + offset[e, m, 0]) // cell_m), 0), gx - 1)
            sy = min(max(int((ap[e, m, 1] + offset[e, m, 1]) // cell_m), 0), gy - 1)
            flat[m] = sx * gy + sy
            counts[sx, sy] += 1.0
            rx[m, 0] = min(max(int(ap[e, m, 0] // cell_m), 0), gx - 1)
            rx[m, 1] = min(max(int(ap[e, m, 1] // cell_m), 0), gy - 1)
        starts[0] = 0  # a counting sort of the transmitters by cell
        for c in range(gx * gy):
            starts[c + 1] = starts[c] + int(counts[c // gy, c % gy])
        fill = starts[:-1].copy()
        for m in range(n_n):
            order[fill[flat[m]]] = m
            fill[flat[m]] += 1
        reach = near_reach(counts, reach0, want)
        far = far_field(cell_m, counts, reach, static_prm)
        fresh[:, :] = -1
        fresh_large[:, :] = 0.0
        count[:] = 0
        row[:] = 0.0
        for n in range(n_n):
            cx, cy = rx[n, 0], rx[n, 1]
            r = reach[cx, cy]
            c_n = 0
            for ix in range(max(cx - r, 0), min(cx + r + 1, gx)):
                for iy in range(max(cy - r, 0), min(cy + r + 1, gy)):
                    c = ix * gy + iy
                    for t in range(starts[c], starts[c + 1]):
                        cand[c_n] = order[t]
                        c_n += 1
            candidate_gains(e, n, cand, c_n, ap, offset, z, keys, prm, buf)
            for t in range(c_n):
                keep(n, cand[t], buf[0, t], cutoff, fresh, fresh_large, row, count)
            row[n] += far[cx, cy] * math.exp(-own_k * z[1, e, n])
        for n in range(n_n):
            dropped[e, n] = row[n]
            changed += merge_row(e, n, fresh, fresh_large, index, large, where)
    return changed


@njit(cache=True)
def los_distances(keys, prm, out):
    """Every link's LOS distance ([`los_distance`][cosim.kernels.moving_lists.los_distance])
    into ``out[e, m, n]``: the moving lists' LOS as the N x N array of the dense moving channel
    (cosim/mobility.py:Motion.los_until), for comparisons at small N."""
    e_n, n_n = out.shape[0], out.shape[1]
    for e in range(e_n):
        for m in range(n_n):
            for n in range(n_n):
                out[e, m, n] = los_distance(keys, e, m, n, n_n, prm)
