"""Who can interfere with whom: the neighbour lists of the sparse medium.

Each access point n keeps the interferers m that can matter by their large-scale gain G_mn
(path loss and shadowing, [`cosim.channel.large_scale_gain`][cosim.channel.large_scale_gain]):
at most k = ``radio.interference.neighbours`` of them, the strongest, and only those with
P_max G_mn >= sigma^2 10^(cutoff_db / 10) (``cutoff_db`` relative to the noise floor). The
rest are dropped, and their large-scale gains summed into D_n = sum_{m dropped} G_mn: the
sparse medium adds D_n times the slot's mean transmit power as a background
(docs/model.md#sparse-interference states and proves the error bound).

Arrays are per episode (stacked over the batch by
[`cosim.episodes.draw_setup`][cosim.episodes.draw_setup]): ``index[n, j]`` the transmitter of
slot j of receiver n (slot 0: n's own sensor; -1: an empty slot), ``large[n, j]`` its large-
scale gain (0 in an empty slot), ``dropped[n]`` = D_n and ``out[m]`` = sum_{n: m dropped from
K_n} G_mn, the dropped links summed by transmitter (the transposed lists' background: the
downlink over the air, docs/model.md#sparse-interference). Memory O(N k). Up to
[`EXACT_MAX`][cosim.neighbours.EXACT_MAX] subnetworks the pairs are visited once, in blocks of
transmitters, and the gains are those of the dense channel, draw for draw (the same LOS draws,
row-major, and the same shadowing field, drawn exactly at the points); beyond, a cell list
visits only the nearby pairs (O(N k) time), the shadowing comes from the FFT map of
[`cosim.shadow_map`][cosim.shadow_map] and the far links enter D_n as their mean gain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cosim.channel import correlated_field, rayleigh_power
from cosim.deployment import Layout
from cosim.scenario import Channel, Scenario
from cosim.sizing import BLOCK_ROWS, CHOLESKY_MAX
from cosim.sizing import SPARSE_SHARE as SPARSE_SHARE  # the medium's rule, kept importable here
from cosim.sizing import medium_choice as medium_choice
from cosim.sizing import slots as slots

EXACT_MAX = 500
"""Up to this many subnetworks every pair is visited (O(N^2) time, the dense channel's gains
and dropped sums); beyond, only the pairs of nearby cells, the far ones by their mean."""

NEAR_CELLS = 2
"""Cells on each side of a receiver's cell whose links are evaluated exactly (large halls)."""

NEAR_SHARE = 3.0
"""The nearby cells hold about this many times k transmitters, so the k strongest are among
them (an interferer beyond NEAR_CELLS cells is farther than all of them but a few)."""


@dataclass(frozen=True)
class Neighbours:
    """The sparse channel of one episode: ``index[n, j]``, ``large[n, j]``, ``dropped[n]`` and
    ``out[m]`` (module docstring; ``None``: not counted); slot 0 of every receiver is its own
    link."""

    index: np.ndarray
    large: np.ndarray
    dropped: np.ndarray
    out: np.ndarray | None = None


def cutoff_gain(scenario: Scenario, noise_mw: float) -> float:
    """The smallest large-scale gain kept: P_max G >= sigma^2 10^(cutoff_db / 10)."""
    p_max = 10.0 ** (scenario.radio.p_max_dbm / 10.0)
    return noise_mw * 10.0 ** (scenario.radio.interference.cutoff_db / 10.0) / p_max


def shadowing_field(layout: Layout, cfg: Channel, area_m: tuple[float, float],
                    rng: np.random.Generator) -> np.ndarray:
    """The unit field Z at the sensors then the access points ([2N]): exactly at the points
    (as the dense channel) up to [`CHOLESKY_MAX`][cosim.sizing.CHOLESKY_MAX], else from the
    FFT map."""
    points = np.concatenate([layout.sensor, layout.ap])
    if len(layout.ap) <= CHOLESKY_MAX:
        return correlated_field(points, cfg.shadowing_correlation_m, rng)
    from cosim.shadow_map import field_at, shadowing_map

    field = shadowing_map(area_m, cfg.shadowing_grid_m, cfg.shadowing_correlation_m, rng)
    inside = np.clip(points, 0.0, np.asarray(area_m, dtype=float))
    return field_at(field, inside, cfg.shadowing_grid_m, cfg.shadowing_correlation_m)


def neighbour_channel(layout: Layout, scenario: Scenario, rng: np.random.Generator,
                      noise_mw: float, cutoff: float | None = None) -> Neighbours:
    """The neighbour lists of one episode from its layout and its ``CHANNEL`` stream. Up to
    [`EXACT_MAX`][cosim.neighbours.EXACT_MAX] subnetworks every pair is visited, in the dense
    channel's draw order (LOS draws, then the field), so the gains and the dropped sums are the
    dense channel's; beyond, only the pairs of nearby cells
    ([`near_lists`][cosim.neighbours.near_lists]). Memory O(N k) either way. ``cutoff``: the
    smallest large-scale gain kept (default [`cutoff_gain`][cosim.neighbours.cutoff_gain], the
    uplink's)."""
    cfg, n, s = scenario.channel, len(layout.ap), slots(scenario)
    random_los = cfg.los_mode == "random"
    params = np.array([cfg.min_distance_m, math.log1p(-cfg.clutter_density) / cfg.clutter_size_m,
                       math.log10(cfg.carrier_ghz), cfg.shadowing_correlation_m,
                       cfg.shadowing_std_db_los, cfg.shadowing_std_db_nlos,
                       cutoff_gain(scenario, noise_mw) if cutoff is None else cutoff,
                       float(random_los)])
    index = np.full((n, s), -1, dtype=np.int64)
    large = np.zeros((n, s))
    dropped, out = np.zeros(n), np.zeros(n)
    if n > EXACT_MAX:
        near_lists(layout, scenario, rng, params, index, large, (dropped, out))
        return Neighbours(index=index, large=large, dropped=dropped, out=out)
    from cosim.kernels.neighbours import select_block

    draws = []  # the dense channel draws its N x N LOS numbers first, row-major
    if random_los:
        draws = [rng.random((min(BLOCK_ROWS, n - m0), n)) for m0 in range(0, n, BLOCK_ROWS)]
    z = shadowing_field(layout, cfg, scenario.deployment.area_m, rng)
    none = np.zeros((0, n))
    for b, m0 in enumerate(range(0, n, BLOCK_ROWS)):
        m1 = min(n, m0 + BLOCK_ROWS)
        select_block((layout.sensor, layout.ap, z[:n], z[n:]), m0, m1,
                     (draws[b] if random_los else none, random_los), params,
                     (index, large, dropped, out))
    return Neighbours(index=index, large=large, dropped=dropped, out=out)


def near_lists(layout: Layout, scenario: Scenario, rng: np.random.Generator, params: np.ndarray,
               index: np.ndarray, large: np.ndarray,
               sums: tuple[np.ndarray, np.ndarray]) -> None:
    """The lists of a large hall in O(N k): the hall is cut into square cells of side c, sized
    so that the (2 [`NEAR_CELLS`][cosim.neighbours.NEAR_CELLS] + 1)^2 cells around a receiver
    hold about [`NEAR_SHARE`][cosim.neighbours.NEAR_SHARE] k transmitters at the scenario's
    density (and c >= 2 r, so a subnetwork's own sensor is near), more cells where the walls
    or the layout leave fewer
    ([`cosim.kernels.neighbours.near_reach`][cosim.kernels.neighbours.near_reach]); those links
    are evaluated
    exactly (the LOS draws receiver by receiver, then the field) and kept or dropped, and the
    links from farther cells, never closer than NEAR_CELLS c, are added to the dropped sums as
    their mean over LOS and the transmitters' shadowing at the cells' centres' distance
    ([`cosim.kernels.neighbours.far_field`][cosim.kernels.neighbours.far_field]), times the
    receiver's own shadowing factor. ``sums`` = (dropped, out): the dropped sums by receiver and
    by transmitter ([`Neighbours`][cosim.neighbours.Neighbours]); a transmitter's far links
    are added to ``out`` the same way, by the receivers' cells whose reach it lies beyond
    ([`cosim.kernels.neighbours.far_field_out`][cosim.kernels.neighbours.far_field_out]), times
    the transmitter's own shadowing factor."""
    from cosim.kernels.neighbours import (
        far_field,
        far_field_out,
        near_counts,
        near_reach,
        select_near,
    )

    dropped, out = sums

    dep, n = scenario.deployment, len(layout.ap)
    width, height = dep.area_m
    k = index.shape[1] - 1
    cell = max(math.sqrt(NEAR_SHARE * k * width * height / n) / (2 * NEAR_CELLS + 1),
               2 * dep.radius_m)
    gx, gy = int(width // cell) + 1, int(height // cell) + 1

    def cell_of(points: np.ndarray) -> np.ndarray:
        ix = np.clip((points[:, 0] // cell).astype(np.int64), 0, gx - 1)
        iy = np.clip((points[:, 1] // cell).astype(np.int64), 0, gy - 1)
        return np.stack([ix, iy], axis=1)

    tx = cell_of(layout.sensor)
    flat = tx[:, 0] * gy + tx[:, 1]
    order = np.argsort(flat, kind="stable")
    starts = np.searchsorted(flat[order], np.arange(gx * gy + 1))
    rx = cell_of(layout.ap)
    counts = np.bincount(flat, minlength=gx * gy).reshape(gx, gy).astype(float)
    reach = near_reach(counts, NEAR_CELLS, NEAR_SHARE * k)
    random_los = bool(params[7])
    total = int(near_counts(rx, starts, gy, reach).sum())
    los_u = rng.random(total) if random_los else np.zeros(0)
    z = shadowing_field(layout, scenario.channel, dep.area_m, rng)
    select_near((layout.sensor, layout.ap, z[:n], z[n:]), (order, starts, rx, gy, reach),
                (los_u, random_los), params, (index, large, dropped, out))
    # the far links are NLOS but for a vanishing share (P_LOS(2c) < 1e-5 at the paper's
    # clutter) and d >> d_c, so S = sigma_NLOS (Z_tx + Z_rx) / sqrt 2 given the receiver's Z_rx
    own = np.exp(-scenario.channel.shadowing_std_db_nlos * z[n:] * math.log(10.0) / 10.0
                 / math.sqrt(2.0))
    dropped += far_field(cell, counts, reach, params)[rx[:, 0], rx[:, 1]] * own
    # the same far links by transmitter (the link's S is symmetric in its two ends): the
    # receivers per cell, the sensor's own factor
    rx_counts = np.bincount(rx[:, 0] * gy + rx[:, 1], minlength=gx * gy).reshape(gx, gy)
    own_tx = np.exp(-scenario.channel.shadowing_std_db_nlos * z[:n] * math.log(10.0) / 10.0
                    / math.sqrt(2.0))
    out += far_field_out(cell, rx_counts.astype(float), reach, params)[tx[:, 0], tx[:, 1]] * own_tx


def static_fading(nb: Neighbours, scenario: Scenario, rng: np.random.Generator) -> np.ndarray:
    """The episode-static gains of the kept links only, [N, S] (or [N, S, K] with K > 1
    sub-bands, fading independent per sub-band): |h|^2 G with h ~ CN(0, 1) (paper Sec.
    IV-A1), or G with ``fading: none``. Empty slots stay 0."""
    k = scenario.radio.subbands
    large = nb.large if k == 1 else np.repeat(nb.large[..., None], k, axis=-1)
    if scenario.channel.fading != "rayleigh":
        return large.copy()
    return rayleigh_power(rng, large.shape) * large


def from_dense(large: np.ndarray, keep: int, cutoff: float) -> Neighbours:
    """The neighbour lists of a dense large-scale gain matrix ``large[m, n]`` (for tests and
    comparisons: the same selection rule as
    [`neighbour_channel`][cosim.neighbours.neighbour_channel])."""
    n = large.shape[0]
    s = 1 + min(keep, n - 1)
    index = np.full((n, s), -1, dtype=np.int64)
    out = np.zeros((n, s))
    dropped, by_tx = np.zeros(n), np.zeros(n)
    for rx in range(n):
        col = large[:, rx].copy()
        col[rx] = -1.0
        order = np.argsort(-col, kind="stable")[: n - 1]
        kept = [m for m in order[: s - 1] if col[m] >= cutoff]
        index[rx, 0], out[rx, 0] = rx, large[rx, rx]
        index[rx, 1:1 + len(kept)] = kept
        out[rx, 1:1 + len(kept)] = large[kept, rx]
        mask = np.ones(n, dtype=bool)
        mask[kept] = False
        mask[rx] = False
        dropped[rx] = large[mask, rx].sum()
        by_tx[mask] += large[mask, rx]
    return Neighbours(index=index, large=out, dropped=dropped, out=by_tx)


def lists_of_rows(large: np.ndarray, gain: np.ndarray, keep: int, cutoff: float
                  ) -> tuple[Neighbours, np.ndarray]:
    """The neighbour lists of receivers that are the rows of ``large[n, m]`` (the gain into
    receiver n from transmitter m; the own link on the diagonal): the selection rule of
    [`neighbour_channel`][cosim.neighbours.neighbour_channel] (the k strongest m != n at or
    above ``cutoff``, the rest summed into ``dropped[n]``) over whole rows at once, the kept
    slots in increasing m (the dense kernels' order of summation), and their faded gains
    ``gain[n, m(, k)]`` laid out as [N, slot(, K)]."""
    n = large.shape[0]
    s = 1 + min(keep, n - 1)
    off = large.copy()
    np.fill_diagonal(off, -1.0)  # the own link is no interferer
    order = np.argsort(-off, axis=1, kind="stable")[:, : s - 1]
    strong = np.take_along_axis(off, order, axis=1) >= cutoff
    kept = np.zeros((n, n), dtype=bool)
    kept[np.repeat(np.arange(n), s - 1)[strong.ravel()], order[strong]] = True
    index = np.full((n, s), -1, dtype=np.int64)
    index[:, 0] = np.arange(n)
    cols = np.where(kept, np.arange(n)[None, :], n)  # kept m in increasing order, then n
    first = np.sort(cols, axis=1)[:, : s - 1]
    index[:, 1:] = np.where(first < n, first, -1)
    safe = np.maximum(index, 0)
    rows = np.arange(n)[:, None]
    mask = index >= 0
    out = np.where(mask, large[rows, safe], 0.0)
    faded = gain[rows, safe]
    faded = np.where(mask[..., None] if gain.ndim == 3 else mask, faded, 0.0)
    dropped = np.where(kept | np.eye(n, dtype=bool), 0.0, large).sum(axis=1)
    return Neighbours(index=index, large=out, dropped=dropped), faded


def actuator_lists(ap: np.ndarray, actuator: np.ndarray, scenario: Scenario,
                   rng: np.random.Generator, noise_mw: float) -> tuple[Neighbours, np.ndarray]:
    """Placed actuators (docs/model.md#actuators) on the sparse medium: each actuator n keeps
    its own access point's link and the k strongest other access points at or above the
    cut-off, P_dl G >= sigma^2 10^(cutoff_db / 10) with P_dl = ``radio.downlink_power_dbm``
    (the uplink's rule, [`cutoff_gain`][cosim.neighbours.cutoff_gain], at the downlink's
    power), the others in ``dropped[n]``; returns the lists (receiver: the actuator) and their
    gains [N, slot(, K)] with the static fading. Up to
    [`EXACT_MAX`][cosim.neighbours.EXACT_MAX] subnetworks the links are the dense medium's,
    draw for draw (``rng``: the episode's ACTUATOR_CHANNEL stream, the actuators in the place
    of the sensors, cosim/episodes.py) and then selected
    ([`lists_of_rows`][cosim.neighbours.lists_of_rows]); beyond, the cell list of
    [`neighbour_channel`][cosim.neighbours.neighbour_channel] with the access points as the
    transmitters and the actuators as the receivers."""
    from cosim.channel import large_scale_gain, with_static_fading

    radio = scenario.radio
    cutoff = cutoff_gain(scenario, noise_mw) * 10.0 ** (
        (radio.p_max_dbm - radio.downlink_power_dbm) / 10.0)  # at P_dl instead of P_max
    keep = radio.interference.neighbours
    if len(ap) <= EXACT_MAX:  # large[m, n]: actuator m to access point n, the dense orientation
        large = large_scale_gain(Layout(ap=ap, sensor=actuator), scenario.channel, rng)
        gain = with_static_fading(large, scenario.channel, rng, radio.subbands)
        return lists_of_rows(large, gain, keep, cutoff)  # row n: actuator n hears every m
    nb = neighbour_channel(Layout(ap=actuator, sensor=ap), scenario, rng, noise_mw, cutoff)
    return nb, static_fading(nb, scenario, rng)
