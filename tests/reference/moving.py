"""The reference's moving large-scale channel, written out plainly (loops over links, numpy
only for the map): given where the access points are (the positions the engine traced, as the
MPR powers are taken from it), the gains of TR 38.901 InF path loss, LOS by comparing each
link's episode uniform with P_LOS(d) = exp(d ln(1 - r) / d_clutter), and the shadowing
sigma (1 - e^(-d/dc)) / sqrt(2 (1 + e^(-d/dc))) (z(sensor) + z(AP)) from the episode's map,
read bilinearly and divided by the interpolation's standard deviation.

The map itself is drawn by cosim.shadow_map from the episode's SHADOW_MAP stream (its
statistics are tested on their own, tests/test_mobility.py); the LOS uniforms are the
stream's next N x N uniforms.
"""

from __future__ import annotations

import math

import numpy as np

from cosim.rng import Stream, generator
from cosim.scenario import Scenario
from cosim.shadow_map import shadowing_map


def episode_map(sc: Scenario, seed: int, episode: int) -> tuple[np.ndarray, np.ndarray]:
    """(the shadowing map, the LOS uniforms [m, n]) of an episode."""
    ch, n = sc.channel, sc.deployment.subnetworks
    g = generator(seed, episode, Stream.SHADOW_MAP)
    field = shadowing_map(sc.deployment.area_m, ch.shadowing_grid_m, ch.shadowing_correlation_m,
                          g)
    return field, g.random((n, n))


def map_value(field: np.ndarray, x: float, y: float, grid: float, dc: float) -> float:
    nx, ny = field.shape
    u, v = min(max(x / grid, 0.0), nx - 1.0), min(max(y / grid, 0.0), ny - 1.0)
    i, j = min(int(math.floor(u)), nx - 2), min(int(math.floor(v)), ny - 2)
    fx, fy = u - i, v - j
    w = {(0, 0): (1 - fx) * (1 - fy), (1, 0): fx * (1 - fy), (0, 1): (1 - fx) * fy,
         (1, 1): fx * fy}
    z = sum(wk * field[i + a, j + b] for (a, b), wk in w.items())
    var = 0.0
    for (a1, b1), w1 in w.items():  # w' C w, C the exponential correlation of the nodes
        for (a2, b2), w2 in w.items():
            var += w1 * w2 * math.exp(-grid * math.hypot(a1 - a2, b1 - b2) / dc)
    return z / math.sqrt(var)


def moving_large(sc: Scenario, field: np.ndarray, los_u: np.ndarray, ap: np.ndarray,
                 offset: np.ndarray) -> np.ndarray:
    """Large-scale gains g[m, n] (sensor m = ap[m] + offset[m] to AP n) at these positions."""
    ch, n = sc.channel, len(ap)
    grid, dc, fc = ch.shadowing_grid_m, ch.shadowing_correlation_m, ch.carrier_ghz
    sensor = ap + offset
    z_s = [map_value(field, *sensor[m], grid, dc) for m in range(n)]
    z_a = [map_value(field, *ap[j], grid, dc) for j in range(n)]
    out = np.zeros((n, n))
    for m in range(n):
        for j in range(n):
            d = max(math.hypot(*(sensor[m] - ap[j])), ch.min_distance_m)
            p_los = math.exp(d * math.log(1.0 - ch.clutter_density) / ch.clutter_size_m)
            los = los_u[m, j] < p_los if ch.los_mode == "random" else p_los > 0.5
            pl = 31.84 + 21.5 * math.log10(d) + 19.0 * math.log10(fc)
            if not los:
                pl = max(pl, 33.0 + 25.5 * math.log10(d) + 20.0 * math.log10(fc),
                         18.6 + 35.7 * math.log10(d) + 20.0 * math.log10(fc))
            std = ch.shadowing_std_db_los if los else ch.shadowing_std_db_nlos
            rho = math.exp(-d / dc)
            s = std * (1 - rho) / (math.sqrt(2) * math.sqrt(1 + rho)) * (z_s[m] + z_a[j])
            out[m, j] = 10.0 ** (-(pl + s) / 10.0)
    return out
