"""Who can interfere with whom: the neighbour lists of the sparse medium.

Each access point n keeps the interferers m that can matter by their large-scale gain G_mn
(path loss and shadowing, [`cosim.channel.large_scale_gain`][cosim.channel.large_scale_gain]):
at most k = ``radio.interference.neighbours`` of them, the strongest, and only those with
P_max G_mn >= sigma^2 10^(cutoff_db / 10) (``cutoff_db`` relative to the noise floor). The
rest are dropped, and their large-scale gains summed into D_n = sum_{m dropped} G_mn: the
sparse medium adds D_n times the slot's mean transmit power as a background
(docs/model.md#sparse-interference states and proves the error bound).

Arrays are per episode (stacked over the batch by
[`cosim.episodes.draw_setup`][cosim.episodes.draw_setup]): ``index[n, j]`` the transmitter
of slot j of receiver n (slot 0: n's own sensor; -1: an empty slot), ``large[n, j]`` its
large-scale gain (0 in an empty slot) and ``dropped[n]`` =
D_n. Memory O(N k); the pairs are visited once, in blocks of transmitters, so nothing of
size N^2 is held. The gains are those of the dense channel, draw for draw: the same LOS
draws (row-major, in blocks) and the same shadowing field (drawn exactly at the points up to
[`CHOLESKY_MAX`][cosim.neighbours.CHOLESKY_MAX] subnetworks, beyond from the FFT map of
[`cosim.shadow_map`][cosim.shadow_map]).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cosim.channel import correlated_field, rayleigh_power
from cosim.deployment import Layout
from cosim.scenario import Channel, Scenario

CHOLESKY_MAX = 2_000
"""Up to this many subnetworks the shadowing field is drawn exactly at the 2N points (a
Cholesky factorisation, as the dense channel does); beyond, from the FFT map on the
``channel.shadowing_grid_m`` grid (O(hall area) instead of O(N^3))."""

BLOCK_ROWS = 256
"""Transmitters whose links are evaluated at once (their LOS draws: BLOCK_ROWS x N numbers)."""

SPARSE_SHARE = 0.25
"""``medium: auto`` picks the sparse medium when a receiver keeps at most this share of all
transmitters (k + 1 <= SPARSE_SHARE N): below it the neighbour sum does less than a quarter of
the dense sum's work per slot, above it the dense medium's plain loops are as fast."""


@dataclass(frozen=True)
class Neighbours:
    """The sparse channel of one episode: ``index[n, j]``, ``large[n, j]`` and ``dropped[n]``
    (module docstring); slot 0 of every receiver is its own link."""

    index: np.ndarray
    large: np.ndarray
    dropped: np.ndarray


def slots(scenario: Scenario) -> int:
    """Slots per receiver: its own link and k = min(neighbours, N - 1) interferers."""
    n = scenario.deployment.subnetworks
    return 1 + min(scenario.radio.interference.neighbours, n - 1)


def medium_choice(scenario: Scenario) -> tuple[str, str]:
    """(``dense`` or ``sparse``, why): the medium a scenario will use. ``auto`` is sparse when
    each receiver keeps at most [`SPARSE_SHARE`][cosim.neighbours.SPARSE_SHARE] of the
    transmitters and the subnetworks stand still, else dense."""
    cfg = scenario.radio.interference
    n, s = scenario.deployment.subnetworks, slots(scenario)
    if cfg.medium != "auto":
        return cfg.medium, f"radio.interference.medium is {cfg.medium}"
    if scenario.deployment.mobility.moving:
        return "dense", "auto: moving subnetworks use the dense medium"
    if s <= SPARSE_SHARE * n:
        return "sparse", (f"auto: N = {n}, each receiver keeps {s} of {n} links "
                          f"(<= {SPARSE_SHARE:g} N)")
    return "dense", f"auto: N = {n} is small (keeping {s} links is more than {SPARSE_SHARE:g} N)"


def cutoff_gain(scenario: Scenario, noise_mw: float) -> float:
    """The smallest large-scale gain kept: P_max G >= sigma^2 10^(cutoff_db / 10)."""
    p_max = 10.0 ** (scenario.radio.p_max_dbm / 10.0)
    return noise_mw * 10.0 ** (scenario.radio.interference.cutoff_db / 10.0) / p_max


def shadowing_field(layout: Layout, cfg: Channel, area_m: tuple[float, float],
                    rng: np.random.Generator) -> np.ndarray:
    """The unit field Z at the sensors then the access points ([2N]): exactly at the points
    (as the dense channel) up to [`CHOLESKY_MAX`][cosim.neighbours.CHOLESKY_MAX], else from the
    FFT map."""
    points = np.concatenate([layout.sensor, layout.ap])
    if len(layout.ap) <= CHOLESKY_MAX:
        return correlated_field(points, cfg.shadowing_correlation_m, rng)
    from cosim.shadow_map import field_at, shadowing_map

    field = shadowing_map(area_m, cfg.shadowing_grid_m, cfg.shadowing_correlation_m, rng)
    inside = np.clip(points, 0.0, np.asarray(area_m, dtype=float))
    return field_at(field, inside, cfg.shadowing_grid_m, cfg.shadowing_correlation_m)


def neighbour_channel(layout: Layout, scenario: Scenario, rng: np.random.Generator,
                      noise_mw: float) -> Neighbours:
    """The neighbour lists of one episode from its layout and its ``CHANNEL`` stream, drawn in
    the dense channel's order (LOS draws, then the field): O(N^2) time in compiled blocks,
    O(N k) memory."""
    cfg, n, s = scenario.channel, len(layout.ap), slots(scenario)
    random_los = cfg.los_mode == "random"
    draws = []  # the dense channel draws its N x N LOS numbers first, row-major
    if random_los:
        draws = [rng.random((min(BLOCK_ROWS, n - m0), n)) for m0 in range(0, n, BLOCK_ROWS)]
    z = shadowing_field(layout, cfg, scenario.deployment.area_m, rng)
    params = np.array([cfg.min_distance_m, math.log1p(-cfg.clutter_density) / cfg.clutter_size_m,
                       math.log10(cfg.carrier_ghz), cfg.shadowing_correlation_m,
                       cfg.shadowing_std_db_los, cfg.shadowing_std_db_nlos,
                       cutoff_gain(scenario, noise_mw)])
    index = np.full((n, s), -1, dtype=np.int64)
    large = np.zeros((n, s))
    dropped = np.zeros(n)
    from cosim.kernels.neighbours import select_block

    none = np.zeros((0, n))
    for b, m0 in enumerate(range(0, n, BLOCK_ROWS)):
        m1 = min(n, m0 + BLOCK_ROWS)
        select_block(layout.sensor, layout.ap, z[:n], z[n:], m0, m1,
                     draws[b] if random_los else none, random_los, params, index, large, dropped)
    return Neighbours(index=index, large=large, dropped=dropped)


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
    dropped = np.zeros(n)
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
    return Neighbours(index=index, large=out, dropped=dropped)
