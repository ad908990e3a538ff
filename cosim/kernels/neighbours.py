"""The compiled pass of the neighbour lists (cosim/neighbours.py): the large-scale gains of a
block of transmitters to every receiver, each link kept in its receiver's slots or added to its
dropped sum."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def weakest(large, n, s_n, lowj):
    """lowj[n] = the slot j >= 1 of receiver n with the smallest kept gain."""
    low = 1
    for j in range(2, s_n):
        if large[n, j] < large[n, low]:
            low = j
    lowj[n] = low


@njit(cache=True)
def select_block(sensor, ap, z_tx, z_rx, m0, m1, los_u, random_los, params, index, large,
                  dropped):
    """Large-scale gains of transmitters m0..m1-1 to every receiver, each either kept in the
    receiver's slots (the strongest, at or above the cut-off) or added to its dropped sum.
    The gain is that of cosim/channel.py: d = max(|s_m - a_n|, d_min); LOS with probability
    exp(d ln(1 - r) / d_clutter) (TR 38.901 Table 7.4.2-1); PL_LOS = 31.84 + 21.5 log10 d + 19
    log10 fc, PL_NLOS = max(PL_LOS, 33 + 25.5 log10 d + 20 log10 fc, 18.6 + 35.7 log10 d + 20
    log10 fc) (Table 7.4.1-1); S = sigma (1 - rho) / (sqrt 2 sqrt(1 + rho)) (Z_m + Z_n), rho =
    e^(-d / d_c) (Adeogun et al.); G = 10^(-(PL + S) / 10)."""
    n_n, s_n = index.shape
    d_min, los_k, lfc, corr, std_los, std_nlos, cutoff = (
        params[0], params[1], params[2], params[3], params[4], params[5], params[6])
    g = np.empty(n_n)
    count = np.zeros(n_n, dtype=np.int64)  # kept interferers of each receiver so far
    lowj = np.zeros(n_n, dtype=np.int64)  # its weakest kept slot once all k are full
    for n in range(n_n):
        while count[n] < s_n - 1 and index[n, 1 + count[n]] >= 0:
            count[n] += 1
        weakest(large, n, s_n, lowj)
    for m in range(m0, m1):
        sx, sy = sensor[m, 0], sensor[m, 1]
        for n in range(n_n):  # one transmitter to every receiver: a plain loop
            dx, dy = sx - ap[n, 0], sy - ap[n, 1]
            d = max(math.sqrt(dx * dx + dy * dy), d_min)
            ld = math.log10(d)
            p_los = math.exp(d * los_k)
            los = los_u[m - m0, n] < p_los if random_los else p_los > 0.5
            pl = 31.84 + 21.5 * ld + 19.0 * lfc
            std = std_los
            if not los:
                pl = max(pl, max(33.0 + 25.5 * ld + 20.0 * lfc, 18.6 + 35.7 * ld + 20.0 * lfc))
                std = std_nlos
            rho = math.exp(-d / corr)
            scale = (1.0 - rho) / (math.sqrt(2.0) * math.sqrt(1.0 + rho))
            g[n] = 10.0 ** (-(pl + std * scale * (z_tx[m] + z_rx[n])) / 10.0)
        for n in range(n_n):
            gm = g[n]
            if m == n:
                index[n, 0] = n
                large[n, 0] = gm
            elif s_n == 1 or gm < cutoff:
                dropped[n] += gm
            elif count[n] < s_n - 1:  # a free slot
                count[n] += 1
                index[n, count[n]], large[n, count[n]] = m, gm
                if count[n] == s_n - 1:
                    weakest(large, n, s_n, lowj)
            elif gm > large[n, lowj[n]]:  # stronger than the weakest kept: swap them
                dropped[n] += large[n, lowj[n]]
                index[n, lowj[n]], large[n, lowj[n]] = m, gm
                weakest(large, n, s_n, lowj)
            else:
                dropped[n] += gm
