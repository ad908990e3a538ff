"""Moving subnetworks on the sparse medium: neighbour lists that follow the positions.

[`MovingLists`][cosim.moving_lists.MovingLists] is the [`Motion`][cosim.mobility.Motion] of a
batch on ``radio.interference.medium: sparse`` (docs/model.md#sparse-interference,
docs/mobility.md#sparse):

* every ``update_ms`` the subnetworks move as on the dense medium and the large-scale gains of
  the kept links are recomputed at the new positions, with the dense moving channel's formula
  and the same shadowing map (O(N k) per update,
  [`cosim.kernels.moving_lists.update_kept`][cosim.kernels.moving_lists.update_kept]);
* every [`refresh_updates`][cosim.moving_lists.refresh_updates] updates the lists (who is
  kept) and the dropped sums D_n are chosen again from the current positions by the static
  lists' rule: every pair up to [`EXACT_MAX`][cosim.neighbours.EXACT_MAX] subnetworks, the
  cell list beyond (O(N k)); a link that stays kept keeps its slot, so its fading goes on;
* between refreshes D_n is held.

The refresh interval comes from the scenario's numbers: the subnetworks' speed v, the
distance R at which a receiver's list ends (the radius holding k + 1 transmitters at the
hall's density, or the cut-off's distance if shorter) and the margin Delta =
``radio.interference.refresh_margin_db``: two links whose distances straddle R change their
path losses by at most s log10((R + 2 v T) / (R - 2 v T)) in T (each end moves at most v T,
s = 35.7 dB per decade the steepest slope of TR 38.901 InF path loss), so no dropped
interferer can overtake a kept one by more than Delta of path loss if 2 v T <= R tanh(Delta
ln 10 / (2 s)) (docs/model.md#sparse-interference).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from cosim.deployment import Layout
from cosim.kernels.moving_lists import fields, refresh_all, refresh_near, slot_los, update_kept
from cosim.mobility import Motion
from cosim.neighbours import EXACT_MAX, NEAR_CELLS, NEAR_SHARE, cutoff_gain
from cosim.rng import Stream, counter_keys
from cosim.scenario import Scenario
from cosim.sizing import slots

STEEPEST_DB_PER_DECADE = 35.7
"""The steepest slope of the InF path loss in log10 d: 18.6 + 35.7 log10 d + 20 log10 fc, the
InF-DH NLOS term of TR 38.901 Table 7.4.1-1 (LOS 21.5, InF-SL 25.5)."""


@dataclass(frozen=True)
class Refresh:
    """How often the moving lists are chosen again (module docstring): ``list_radius_m`` R =
    min(``density_radius_m``, ``cutoff_radius_m``), the closing distance ``closing_m`` = 2 v T
    the margin allows, and the interval in updates and in ms."""

    density_radius_m: float
    cutoff_radius_m: float
    list_radius_m: float
    closing_m: float
    updates: int
    interval_ms: int


def nlos_path_loss_db(d: float, carrier_ghz: float) -> float:
    """PL_NLOS(d) = max(PL_LOS, 33 + 25.5 log10 d + 20 log10 fc, 18.6 + 35.7 log10 d + 20 log10
    fc), PL_LOS = 31.84 + 21.5 log10 d + 19 log10 fc (TR 38.901 Table 7.4.1-1, InF)."""
    ld, lfc = math.log10(d), math.log10(carrier_ghz)
    los = 31.84 + 21.5 * ld + 19.0 * lfc
    return max(los, 33.0 + 25.5 * ld + 20.0 * lfc, 18.6 + 35.7 * ld + 20.0 * lfc)


def cutoff_radius(scenario: Scenario, noise_mw: float) -> float:
    """The distance at which the median NLOS link (no shadowing) falls to the cut-off, P_max
    10^(-PL_NLOS(d) / 10) = sigma^2 10^(cutoff_db / 10) (PL_NLOS rises with d: bisection on
    log d); ``inf`` if no distance within 10^6 m reaches it, ``min_distance_m`` if every
    distance is below it."""
    ch = scenario.channel
    target = -10.0 * math.log10(cutoff_gain(scenario, noise_mw))  # the path loss at the cut-off
    lo, hi = math.log(ch.min_distance_m), math.log(1e6)
    if nlos_path_loss_db(ch.min_distance_m, ch.carrier_ghz) >= target:
        return ch.min_distance_m
    if nlos_path_loss_db(1e6, ch.carrier_ghz) < target:
        return math.inf
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if nlos_path_loss_db(math.exp(mid), ch.carrier_ghz) < target:
            lo = mid
        else:
            hi = mid
    return math.exp(0.5 * (lo + hi))


def refresh_updates(scenario: Scenario, noise_mw: float) -> Refresh:
    """The refresh interval of the moving lists from the scenario's numbers (module docstring):
    R_k = sqrt((k + 1) W H / (pi N)), R = min(R_k, the cut-off's distance), 2 v T <= R tanh(Delta
    ln 10 / (2 s)), T rounded down to whole updates of ``update_ms`` (at least one)."""
    dep, mob = scenario.deployment, scenario.deployment.mobility
    k = slots(scenario) - 1
    width, height = dep.area_m
    density = math.sqrt((k + 1) * width * height / (math.pi * dep.subnetworks))
    cut = cutoff_radius(scenario, noise_mw)
    radius = min(density, cut)
    margin = scenario.radio.interference.refresh_margin_db
    closing = radius * math.tanh(margin * math.log(10.0) / (2.0 * STEEPEST_DB_PER_DECADE))
    step = 2.0 * mob.speed_mps * mob.update_ms * 1e-3  # 2 v dt: the most two ends close per update
    updates = max(1, int(closing / step)) if step > 0 else 1
    return Refresh(density, cut, radius, closing, updates, updates * mob.update_ms)


class MovingLists(Motion):
    """The moving subnetworks of a batch on the sparse medium (module docstring): the positions
    of [`Motion`][cosim.mobility.Motion] (the same map, headings and waypoints), and
    ``index[e, n, j]``, ``dropped[e, n]`` (updated in place at each refresh, so a
    [`SparseMedium`][cosim.sparse_medium.SparseMedium] holding them sees the new lists) and
    [`large`][cosim.moving_lists.MovingLists.large] the kept links' large-scale gains [E, N, S].
    ``changed`` counts the slots whose transmitter changed at the refreshes."""

    def __init__(self, scenario: Scenario, seed: int, episodes: Sequence[int],
                 layouts: Sequence[Layout], noise_mw: float, keep_track: bool = False) -> None:
        super().__init__(scenario, seed, episodes, layouts, keep_track, dense_los=False)
        ch, dep = scenario.channel, scenario.deployment
        e, n, s = len(episodes), dep.subnetworks, slots(scenario)
        self.refresh = refresh_updates(scenario, noise_mw)
        self.los_keys = counter_keys(seed, episodes, Stream.MOVING_LOS)
        cutoff = cutoff_gain(scenario, noise_mw)
        los_k = math.log1p(-ch.clutter_density)
        self.prm = np.concatenate([self.params[:8], [ch.clutter_size_m, los_k,
                                                     float(ch.los_mode == "random"), cutoff]])
        self.prm[0] = math.log10(ch.carrier_ghz)  # P_LFC: the kernels take log10 fc
        self.index = np.full((e, n, s), -1, dtype=np.int64)
        self._large = np.zeros((e, n, s))
        self.dropped = np.zeros((e, n))
        self._z = np.empty((2, e, n))
        self._los = np.zeros((e, n, s))  # the kept links' LOS distances
        self._rows = np.empty((3, s))  # update_kept's scratch
        self._pass = (np.full((n, s), -1, dtype=np.int64), np.zeros((n, s)),
                         np.zeros(n, dtype=np.int64), np.full(n, -1, dtype=np.int64))
        self._cells: tuple | None = None
        if n > EXACT_MAX:  # the cell list of the static lists of a large hall
            width, height = dep.area_m
            cell = max(math.sqrt(NEAR_SHARE * (s - 1) * width * height / n)
                       / (2 * NEAR_CELLS + 1), 2 * dep.radius_m)
            static_prm = np.array([ch.min_distance_m, los_k / ch.clutter_size_m,
                                   math.log10(ch.carrier_ghz), ch.shadowing_correlation_m,
                                   ch.shadowing_std_db_los, ch.shadowing_std_db_nlos, cutoff,
                                   float(ch.los_mode == "random")])
            self._cells = (cell, int(width // cell) + 1, int(height // cell) + 1, NEAR_CELLS,
                           NEAR_SHARE * (s - 1), static_prm)
        self.changed = 0
        self.refreshes = 0
        self._choose()

    def _choose(self) -> None:
        """The lists and D_n chosen again at the current positions."""
        fields(self.ap, self.offset, self.field, self.prm, self._z)
        lists = (self.index, self._large, self.dropped)
        if self._cells is None:
            self.changed += refresh_all(self.ap, self.offset, self._z, self.los_keys, self.prm,
                                        lists, self._pass)
        else:
            self.changed += refresh_near(self.ap, self.offset, self._z, self.los_keys, self.prm,
                                         self._cells, lists, self._pass)
        slot_los(self.los_keys, self.prm, self.index, self._los)
        self.refreshes += 1

    def advance(self) -> None:
        """Move by one update; then choose the lists again if a refresh is due, else recompute
        the kept links' gains at the new positions (O(N k))."""
        super().advance()
        if self.updates % self.refresh.updates == 0:
            self._choose()
            return
        fields(self.ap, self.offset, self.field, self.prm, self._z)
        update_kept(self.ap, self.offset, self._z, self._los, self.prm, self.index,
                    self._large, self._rows)

    def large(self) -> np.ndarray:
        """The kept links' large-scale gains at the current positions, [E, N, S] (a copy)."""
        return self._large.copy()
