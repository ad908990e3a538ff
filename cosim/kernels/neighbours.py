"""The compiled passes of the neighbour lists (cosim/neighbours.py): the large-scale gain of a
link ([`link_gain`][cosim.kernels.neighbours.link_gain], the formula of cosim/channel.py), each
link kept in its receiver's slots or added to its dropped sum
([`keep`][cosim.kernels.neighbours.keep]); every pair in blocks of transmitters
([`select_block`][cosim.kernels.neighbours.select_block]) or only the pairs of nearby cells
([`select_near`][cosim.kernels.neighbours.select_near]) with the far cells' mean gains
([`far_field`][cosim.kernels.neighbours.far_field])."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

LN10_10 = math.log(10.0) / 10.0  # 10^(x / 10) = e^(x ln10 / 10)


@njit(inline="always")
def link_gain(sx, sy, ax, ay, u, random_los, zt, zr, params):
    """G of the link from a sensor at (sx, sy) to an access point at (ax, ay), as
    cosim/channel.py: d = max(|s - a|, d_min); LOS if u < exp(d ln(1 - r) / d_clutter)
    (``random_los``; else if that probability > 0.5; TR 38.901 Table 7.4.2-1); PL_LOS = 31.84 +
    21.5 log10 d + 19 log10 fc, PL_NLOS = max(PL_LOS, 33 + 25.5 log10 d + 20 log10 fc, 18.6 +
    35.7 log10 d + 20 log10 fc) (Table 7.4.1-1); S = sigma (1 - rho) / (sqrt 2 sqrt(1 + rho))
    (Z_tx + Z_rx), rho = e^(-d / d_c) (Adeogun et al.); G = 10^(-(PL + S) / 10)."""
    d_min, los_k, lfc, corr, std_los, std_nlos = (params[0], params[1], params[2], params[3],
                                                  params[4], params[5])
    dx, dy = sx - ax, sy - ay
    d = max(math.sqrt(dx * dx + dy * dy), d_min)
    ld = math.log10(d)
    p_los = math.exp(d * los_k)
    los = u < p_los if random_los else p_los > 0.5
    pl = 31.84 + 21.5 * ld + 19.0 * lfc
    std = std_los
    if not los:
        pl = max(pl, max(33.0 + 25.5 * ld + 20.0 * lfc, 18.6 + 35.7 * ld + 20.0 * lfc))
        std = std_nlos
    rho = math.exp(-d / corr)
    scale = (1.0 - rho) / (math.sqrt(2.0) * math.sqrt(1.0 + rho))
    return 10.0 ** (-(pl + std * scale * (zt + zr)) / 10.0)


@njit(cache=True)
def mean_gain(d, params):
    """E[G | Z_rx = 0] at distance d over LOS and the transmitter's end of the shadowing:
    P_LOS 10^(-PL_LOS / 10) e^(s_LOS^2 / 2) + (1 - P_LOS) 10^(-PL_NLOS / 10) e^(s_NLOS^2 / 2),
    s = sigma a ln10 / 10 with a = (1 - rho) / (sqrt 2 sqrt(1 + rho)), rho = e^(-d / d_c): given
    the receiver's field value, S is normal with standard deviation sigma a, and this is the
    lognormal mean (threshold LOS: the one branch). The receiver's own Z_rx enters as the factor
    e^(-sigma_NLOS Z_rx ln10 / (10 sqrt 2)) of cosim/neighbours.py."""
    d_min, los_k, lfc, corr, std_los, std_nlos, random_los = (
        params[0], params[1], params[2], params[3], params[4], params[5], params[7])
    d = max(d, d_min)
    ld = math.log10(d)
    p_los = math.exp(d * los_k)
    if random_los == 0.0:
        p_los = 1.0 if p_los > 0.5 else 0.0
    pl_los = 31.84 + 21.5 * ld + 19.0 * lfc
    pl_nlos = max(pl_los, max(33.0 + 25.5 * ld + 20.0 * lfc, 18.6 + 35.7 * ld + 20.0 * lfc))
    rho = math.exp(-d / corr)
    spread = (1.0 - rho) / (math.sqrt(2.0) * math.sqrt(1.0 + rho)) * LN10_10
    los = 10.0 ** (-pl_los / 10.0) * math.exp(0.5 * (std_los * spread) ** 2)
    nlos = 10.0 ** (-pl_nlos / 10.0) * math.exp(0.5 * (std_nlos * spread) ** 2)
    return p_los * los + (1.0 - p_los) * nlos


@njit(inline="always")
def _swap(index, large, n, a, b):
    index[n, a], index[n, b] = index[n, b], index[n, a]
    large[n, a], large[n, b] = large[n, b], large[n, a]


@njit(cache=True)
def sift_down(index, large, n, size):
    """Restore the min-heap of receiver n's slots 1..size (slot 1: the weakest kept) from the
    root down."""
    i = 1
    while True:
        left, right, low = 2 * i, 2 * i + 1, i
        if left <= size and large[n, left] < large[n, low]:
            low = left
        if right <= size and large[n, right] < large[n, low]:
            low = right
        if low == i:
            return
        _swap(index, large, n, i, low)
        i = low


@njit(inline="always")
def keep(n, m, gm, cutoff, index, large, dropped, count):
    """Link m -> n with gain ``gm``: its own link into slot 0; an interferer, if at or above the
    cut-off, into a free slot or in place of the weakest kept one if stronger (that one then
    dropped), else added to the dropped sum of n. Slots 1..k are a binary min-heap on the gain
    (slot j's children 2j, 2j + 1), so the weakest is slot 1 and a swap costs O(log k).
    Returns (the transmitter whose link to n was dropped, -1 if none; its gain): the
    transposed lists' dropped sums of the downlink count it at that transmitter
    ([`select_block`][cosim.kernels.neighbours.select_block])."""
    s_n = index.shape[1]
    if m == n:
        index[n, 0] = n
        large[n, 0] = gm
    elif s_n == 1 or gm < cutoff:
        dropped[n] += gm
        return m, gm
    elif count[n] < s_n - 1:  # a free slot: append and sift up
        count[n] += 1
        i = count[n]
        index[n, i], large[n, i] = m, gm
        while i > 1 and large[n, i] < large[n, i // 2]:
            _swap(index, large, n, i, i // 2)
            i //= 2
    elif gm > large[n, 1]:  # stronger than the weakest kept: it takes the root's place
        weakest, gw = index[n, 1], large[n, 1]
        dropped[n] += gw
        index[n, 1], large[n, 1] = m, gm
        sift_down(index, large, n, count[n])
        return weakest, gw
    else:
        dropped[n] += gm
        return m, gm
    return -1, 0.0


@njit(cache=True)
def select_block(points, m0, m1, los, params, lists):
    """Every link of transmitters m0..m1-1 to every receiver
    ([`link_gain`][cosim.kernels.neighbours.link_gain] with the LOS draw ``los_u[m - m0, n]``),
    kept or dropped ([`keep`][cosim.kernels.neighbours.keep]); the slots filled by earlier blocks
    carry on. ``points`` = (sensor [N, 2], ap [N, 2], z_tx [N], z_rx [N]): the positions and
    the unit shadowing field at both ends; ``los`` = (los_u, random_los); ``lists`` = (index,
    large, dropped, out), the neighbour lists filled in (cosim/neighbours.py), ``out[m]`` the
    dropped links' gains summed by transmitter (the transposed lists' dropped sums: the
    downlink's background, docs/model.md#sparse-interference)."""
    sensor, ap, z_tx, z_rx = points
    los_u, random_los = los
    index, large, dropped, out = lists
    n_n, s_n = index.shape
    cutoff = params[6]
    g = np.empty(n_n)
    count = np.zeros(n_n, dtype=np.int64)  # kept interferers of each receiver so far
    for n in range(n_n):
        while count[n] < s_n - 1 and index[n, 1 + count[n]] >= 0:
            count[n] += 1
    for m in range(m0, m1):
        sx, sy = sensor[m, 0], sensor[m, 1]
        u = 0.0
        for n in range(n_n):  # one transmitter to every receiver: a plain loop
            if random_los:
                u = los_u[m - m0, n]
            g[n] = link_gain(sx, sy, ap[n, 0], ap[n, 1], u, random_los, z_tx[m], z_rx[n], params)
        for n in range(n_n):
            w, gw = keep(n, m, g[n], cutoff, index, large, dropped, count)
            if w >= 0:
                out[w] += gw


@njit(cache=True)
def near_reach(cell_counts, reach0, want):
    """For every receiver cell: the fewest cells r >= ``reach0`` on each side whose (2 r + 1)^2
    block (clipped at the walls) holds at least ``want`` transmitters (or the whole hall), so a
    receiver by a wall or in a sparse corner still sees its k strongest."""
    gx, gy = cell_counts.shape
    total = cell_counts.sum()
    out = np.empty((gx, gy), dtype=np.int64)
    for ax in range(gx):
        for ay in range(gy):
            r = reach0
            while True:
                held = 0.0
                for ix in range(max(ax - r, 0), min(ax + r + 1, gx)):
                    for iy in range(max(ay - r, 0), min(ay + r + 1, gy)):
                        held += cell_counts[ix, iy]
                if held >= min(want, total) or (r >= gx and r >= gy):
                    break
                r += 1
            out[ax, ay] = r
    return out


@njit(cache=True)
def near_counts(cell_rx, starts, gy, reach):
    """Transmitters in the (2 reach + 1)^2 cells around each receiver's cell (``reach[cell]``;
    the LOS draws [`select_near`][cosim.kernels.neighbours.select_near] uses)."""
    gx = (starts.shape[0] - 1) // gy
    out = np.zeros(cell_rx.shape[0], dtype=np.int64)
    for n in range(cell_rx.shape[0]):
        cx, cy = cell_rx[n, 0], cell_rx[n, 1]
        r = reach[cx, cy]
        for ix in range(max(cx - r, 0), min(cx + r + 1, gx)):
            for iy in range(max(cy - r, 0), min(cy + r + 1, gy)):
                out[n] += starts[ix * gy + iy + 1] - starts[ix * gy + iy]
    return out


@njit(cache=True)
def select_near(points, cells, los, params, lists):
    """The links to each receiver n from the transmitters of the (2 r + 1)^2 cells around its
    cell (r = ``reach`` of that cell; ``order[starts[c]:starts[c + 1]]``: the transmitters of
    cell c = ix gy + iy), receiver by receiver, the LOS draws ``los_u`` taken in that order;
    kept or dropped as in
    [`select_block`][cosim.kernels.neighbours.select_block] (``points``, ``los``, ``lists`` as
    there). ``cells`` = (order, starts, cell_rx, gy, reach): the transmitters sorted by cell,
    where each cell's start, each receiver's cell, the cells along y and each cell's reach."""
    sensor, ap, z_tx, z_rx = points
    order, starts, cell_rx, gy, reach = cells
    los_u, random_los = los
    index, large, dropped, out = lists
    n_n, s_n = index.shape
    gx = (starts.shape[0] - 1) // gy
    cutoff = params[6]
    count = np.zeros(n_n, dtype=np.int64)
    at = 0
    u = 0.0
    for n in range(n_n):
        cx, cy = cell_rx[n, 0], cell_rx[n, 1]
        ax, ay = ap[n, 0], ap[n, 1]
        r = reach[cx, cy]
        for ix in range(max(cx - r, 0), min(cx + r + 1, gx)):
            for iy in range(max(cy - r, 0), min(cy + r + 1, gy)):
                c = ix * gy + iy
                for t in range(starts[c], starts[c + 1]):
                    m = order[t]
                    if random_los:
                        u = los_u[at]
                    at += 1
                    gm = link_gain(sensor[m, 0], sensor[m, 1], ax, ay, u, random_los, z_tx[m],
                                   z_rx[n], params)
                    w, gw = keep(n, m, gm, cutoff, index, large, dropped, count)
                    if w >= 0:
                        out[w] += gw


@njit(cache=True)
def far_field(cell_m, cell_counts, reach, params):
    """F[a] = sum over the cells c more than ``reach[a]`` cells from cell a (in x or y) of
    (transmitters in c) x E[G] at the distance of the cells' centres
    ([`mean_gain`][cosim.kernels.neighbours.mean_gain]): the mean gain of the links the near
    pass does not visit, for every receiver cell a."""
    gx, gy = cell_counts.shape
    table = np.empty((gx, gy))  # E[G] at offset (dx, dy) cells
    for dx in range(gx):
        for dy in range(gy):
            table[dx, dy] = mean_gain(cell_m * math.sqrt(dx * dx + dy * dy), params)
    out = np.zeros((gx, gy))
    for ax in range(gx):
        for ay in range(gy):
            total = 0.0
            r = reach[ax, ay]
            for cx in range(gx):
                for cy in range(gy):
                    ox, oy = abs(cx - ax), abs(cy - ay)
                    if (ox > r or oy > r) and cell_counts[cx, cy] > 0:
                        total += cell_counts[cx, cy] * table[ox, oy]
            out[ax, ay] = total
    return out


@njit(cache=True)
def far_field_out(cell_m, rx_counts, reach, params):
    """The transpose of [`far_field`][cosim.kernels.neighbours.far_field]: F'[b] = sum over the
    receiver cells a whose reach the transmitter cell b lies beyond (more than ``reach[a]``
    cells from a in x or y) of (receivers in a) x E[G] at the distance of the cells' centres:
    the mean gain of the links from a transmitter in cell b that the near pass does not visit
    (the downlink's background of the actuator at that sensor, cosim/neighbours.py)."""
    gx, gy = rx_counts.shape
    table = np.empty((gx, gy))  # E[G] at offset (dx, dy) cells: mean_gain is symmetric in
    for dx in range(gx):  # the two ends (the same d, LOS law and shadowing spread)
        for dy in range(gy):
            table[dx, dy] = mean_gain(cell_m * math.sqrt(dx * dx + dy * dy), params)
    out = np.zeros((gx, gy))
    for ax in range(gx):
        for ay in range(gy):
            if rx_counts[ax, ay] == 0:
                continue
            r = reach[ax, ay]
            for bx in range(gx):
                for by in range(gy):
                    ox, oy = abs(bx - ax), abs(by - ay)
                    if ox > r or oy > r:
                        out[bx, by] += rx_counts[ax, ay] * table[ox, oy]
    return out
