"""The moving factory's compiled events (cosim/mobility.py), over [episode, subnetwork]:
moving the access points by one update, and the large-scale gains of every link at the new
positions (path loss, LOS, shadowing from the episode's map).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, uint64

from cosim.kernels.counter_rng import bits, unit

LN10_10 = math.log(10.0) / 10.0  # 10^(-x / 10) = exp(-x ln(10) / 10)
INV_LN10 = 1.0 / math.log(10.0)


@njit(cache=True)
def too_close(ap, min_d, hall, close):
    """``close[n]``: some other access point is within ``min_d`` of n (|a_n - a_m|^2 <=
    min_d^2), for ``ap`` [N, 2]. With min_d > 0 through a cell list of side min_d over the hall
    (points outside it in the border cells), so only the 3 x 3 cells around each point are
    visited: O(N) at the hall's density, and the same comparisons, hence the same answer, as
    every pair; min_d = 0 compares every pair."""
    n_n = ap.shape[0]
    d2 = min_d * min_d
    if min_d <= 0.0:
        for n in range(n_n):
            close[n] = False
            for m in range(n_n):
                if m != n:
                    dx, dy = ap[n, 0] - ap[m, 0], ap[n, 1] - ap[m, 1]
                    if dx * dx + dy * dy <= d2:
                        close[n] = True
                        break
        return
    lo_x, lo_y, hi_x, hi_y = hall
    gx = int((hi_x - lo_x) // min_d) + 1
    gy = int((hi_y - lo_y) // min_d) + 1
    cell = np.empty(n_n, dtype=np.int64)
    starts = np.zeros(gx * gy + 1, dtype=np.int64)
    for n in range(n_n):
        ix = min(max(int((ap[n, 0] - lo_x) // min_d), 0), gx - 1)
        iy = min(max(int((ap[n, 1] - lo_y) // min_d), 0), gy - 1)
        cell[n] = ix * gy + iy
        starts[cell[n] + 1] += 1
    for c in range(gx * gy):
        starts[c + 1] += starts[c]
    order = np.empty(n_n, dtype=np.int64)
    fill = starts[:-1].copy()
    for n in range(n_n):
        order[fill[cell[n]]] = n
        fill[cell[n]] += 1
    for n in range(n_n):
        close[n] = False
        cx, cy = cell[n] // gy, cell[n] % gy
        for ix in range(max(cx - 1, 0), min(cx + 2, gx)):
            for iy in range(max(cy - 1, 0), min(cy + 2, gy)):
                c = ix * gy + iy
                for t in range(starts[c], starts[c + 1]):
                    m = order[t]
                    if m != n:
                        dx, dy = ap[n, 0] - ap[m, 0], ap[n, 1] - ap[m, 1]
                        if dx * dx + dy * dy <= d2:
                            close[n] = True
        # (every neighbour is looked at: the answer does not depend on the visiting order)


@njit(cache=True)
def move_random_direction(ap, heading, keys, update, step_m, min_d, hall, close):
    """Random direction, the authors' rule (CADIC, System_Environments/
    static_infactory_env_wCartPole.py, ``generate_mobility``), in their order:

    1. every access point moves ``step_m`` = v dt along its heading;
    2. one that is now within ``min_d`` of another reverses its heading (+ pi) and moves
       ``step_m`` again (the minimum AP distance is kept this way;
       [`too_close`][cosim.kernels.mobility.too_close]: a cell list, O(N));
    3. positions are clamped into the inner hall ``hall`` = (lo_x, lo_y, hi_x, hi_y), and one
       that was clamped takes a new heading, uniform in [0, 2 pi): the uniform of counter
       update N + n of the episode's MOBILITY keys.

    ``ap`` [E, N, 2] and ``heading`` [E, N] are updated in place; ``close`` [N] is scratch."""
    lo_x, lo_y, hi_x, hi_y = hall
    e_n, n_n = heading.shape
    for e in range(e_n):
        key, gamma = keys[e, 0], keys[e, 1]
        for n in range(n_n):
            ap[e, n, 0] += step_m * math.cos(heading[e, n])
            ap[e, n, 1] += step_m * math.sin(heading[e, n])
        too_close(ap[e], min_d, hall, close)
        for n in range(n_n):
            if close[n]:
                heading[e, n] += math.pi
                ap[e, n, 0] += step_m * math.cos(heading[e, n])
                ap[e, n, 1] += step_m * math.sin(heading[e, n])
            x, y = ap[e, n, 0], ap[e, n, 1]
            if x < lo_x or x > hi_x or y < lo_y or y > hi_y:
                ap[e, n, 0] = min(max(x, lo_x), hi_x)
                ap[e, n, 1] = min(max(y, lo_y), hi_y)
                c = uint64(update) * uint64(n_n) + uint64(n)
                heading[e, n] = 2.0 * math.pi * unit(bits(key, gamma, c))


@njit(cache=True)
def move_waypoints(ap, target, keys, update, step_m, points, ptr, nbr):
    """Waypoints: every access point walks ``step_m`` towards its target waypoint; on reaching
    it, the next target is uniform among the reached point's neighbours in the graph
    (``ptr``/``nbr``: its adjacency in compressed rows), and the rest of the step goes on
    towards it. The h-th choice of update u of AP n is the uniform of counter
    (u N + n) 16 + h (at most 16 waypoints are passed per update: a longer step stops at the
    16th). ``ap`` [E, N, 2] and ``target`` [E, N] are updated in place."""
    e_n, n_n = target.shape
    for e in range(e_n):
        key, gamma = keys[e, 0], keys[e, 1]
        for n in range(n_n):
            left = step_m
            x, y = ap[e, n, 0], ap[e, n, 1]
            tgt = target[e, n]
            for h in range(16):
                dx, dy = points[tgt, 0] - x, points[tgt, 1] - y
                d = math.sqrt(dx * dx + dy * dy)
                if left < d:
                    x += left * dx / d
                    y += left * dy / d
                    break
                x, y = points[tgt, 0], points[tgt, 1]
                left -= d
                c = (uint64(update) * uint64(n_n) + uint64(n)) * uint64(16) + uint64(h)
                deg = ptr[tgt + 1] - ptr[tgt]
                pick = min(int(unit(bits(key, gamma, c)) * deg), deg - 1)
                tgt = nbr[ptr[tgt] + pick]
            ap[e, n, 0] = x
            ap[e, n, 1] = y
            target[e, n] = tgt


@njit(inline="always")
def _field(field, e, x, y, grid, r1, r2):
    """The map value at (x, y): bilinear between the 4 grid nodes, divided by the
    interpolation's standard deviation (cosim/shadow_map.py:field_at, the numpy twin)."""
    nx, ny = field.shape[1], field.shape[2]
    u = min(max(x / grid, 0.0), nx - 1.0)
    v = min(max(y / grid, 0.0), ny - 1.0)
    i = min(int(math.floor(u)), nx - 2)
    j = min(int(math.floor(v)), ny - 2)
    fx, fy = u - i, v - j
    w00, w10, w01, w11 = (1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy
    var = (w00 * w00 + w10 * w10 + w01 * w01 + w11 * w11
           + 2 * r1 * (w00 * w10 + w01 * w11 + w00 * w01 + w10 * w11)
           + 2 * r2 * (w00 * w11 + w10 * w01))
    z = (w00 * field[e, i, j] + w10 * field[e, i + 1, j] + w01 * field[e, i, j + 1]
         + w11 * field[e, i + 1, j + 1])
    return z / math.sqrt(var)


@njit(inline="always")
def link_exponent(log10_d, los, rho, z_sum, lfc, s_los, s_nlos):
    """-(PL + S) ln(10) / 10 of one link, the exponent of its gain 10^(-(PL + S) / 10): PL the
    LOS or NLOS path loss of TR 38.901 Table 7.4.1-1 (InF-DL) at log10 d, S = sigma (1 - rho) /
    (sqrt 2 sqrt(1 + rho)) (z_tx + z_rx) (Adeogun et al.; rho = e^(-d / d_c), ``z_sum`` = z_tx
    + z_rx), sigma the LOS or NLOS standard deviation (Table I). Written branch-free (both path
    losses, then the choice), so the loops that call it vectorise; inlined into the dense moving
    channel and the moving neighbour lists."""
    pl = 31.84 + 21.5 * log10_d + 19.0 * lfc
    nlos_pl = max(pl, max(33.0 + 25.5 * log10_d + 20.0 * lfc, 18.6 + 35.7 * log10_d + 20.0 * lfc))
    sigma = s_los if los else s_nlos
    pl = pl if los else nlos_pl
    s = sigma * (1.0 - rho) / math.sqrt(2.0 * (1.0 + rho)) * z_sum
    return -(pl + s) * LN10_10


@njit(cache=True)
def large_scale_moving(ap, offset, channel, large, scratch):
    """Large-scale gain 10^(-(PL + S) / 10) of every link m -> n (sensor m = ap m + offset m
    to access point n) at the current positions, [E, M, N]:

    * d = max(|sensor_m - ap_n|, d_min); LOS iff d < ``los_until[e, m, n]``, the distance
      at which the link's P_LOS(d) = exp(-d / k_subsce) (TR 38.901 Table 7.4.2-1) falls
      below its episode's uniform (a spatially consistent LOS state: docs/mobility.md#los);
    * PL_LOS = 31.84 + 21.5 log10 d + 19 log10 fc, PL_NLOS = max(PL_LOS, 33 + 25.5 log10 d +
      20 log10 fc, 18.6 + 35.7 log10 d + 20 log10 fc) (TR 38.901 Table 7.4.1-1, InF-DL);
    * S = sigma (1 - e^(-d/dc)) / (sqrt 2 sqrt(1 + e^(-d/dc))) (z(sensor_m) + z(ap_n))
      (Adeogun et al.; cosim/shadow_map.py), sigma the LOS or NLOS std of Table I.

    ``channel`` = (field, los_until, prm) groups the episodes' maps [E, X, Y], the LOS
    distances [E, M, N] and ``prm`` = (fc GHz, sigma LOS, sigma NLOS, d_c, d_min, grid,
    exp(-g/d_c), exp(-g sqrt 2 / d_c)); ``scratch`` [5, N] holds the map values at the
    sensors and the access points and one sensor's links (distance, its logarithm, the
    shadowing correlation). Per sensor, the loops with a logarithm or an
    exponential (library calls) are kept apart from the arithmetic ones, which the compiler
    vectorises; every link gets the same operations in the same order either way."""
    field, los_until, prm = channel
    e_n, n_n = ap.shape[0], ap.shape[1]
    lfc = math.log10(prm[0])
    s_los, s_nlos, dc, dmin = prm[1], prm[2], prm[3], prm[4]
    grid, r1, r2 = prm[5], prm[6], prm[7]
    z_tx, z_rx, dist, logd, corr = scratch[0], scratch[1], scratch[2], scratch[3], scratch[4]
    for e in range(e_n):
        for n in range(n_n):
            z_rx[n] = _field(field, e, ap[e, n, 0], ap[e, n, 1], grid, r1, r2)
            z_tx[n] = _field(field, e, ap[e, n, 0] + offset[e, n, 0],
                             ap[e, n, 1] + offset[e, n, 1], grid, r1, r2)
        for m in range(n_n):
            sx, sy = ap[e, m, 0] + offset[e, m, 0], ap[e, m, 1] + offset[e, m, 1]
            for n in range(n_n):  # vectorised: square roots and arithmetic
                dx, dy = sx - ap[e, n, 0], sy - ap[e, n, 1]
                dist[n] = max(math.sqrt(dx * dx + dy * dy), dmin)
            for n in range(n_n):  # the library calls
                logd[n] = math.log(dist[n])
                corr[n] = math.exp(-dist[n] / dc)
            out = large[e, m]
            for n in range(n_n):  # vectorised: path loss, LOS choice, shadowing
                out[n] = link_exponent(logd[n] * INV_LN10, dist[n] < los_until[e, m, n], corr[n],
                                       z_tx[m] + z_rx[n], lfc, s_los, s_nlos)
            for n in range(n_n):  # the library call: 10^(-(PL + S) / 10)
                out[n] = math.exp(out[n])
