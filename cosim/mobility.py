"""Subnetworks that move (``deployment.mobility``): the positions of a batch over time and the
large-scale gains they give, recomputed every ``update_ms``.

What is simulated (docs/mobility.md):

* every access point starts where the deployment placed it (the static factory of the same
  seed) and moves at ``speed_mps``: ``random_direction`` heads first towards the centre of the
  hall, then in straight lines, and at a wall is clamped to it and takes a new uniform
  heading (the authors' CADIC code); ``waypoints`` first walks to the nearest waypoint, then
  along the graph's edges, the next waypoint uniform among the neighbours;
* each sensor keeps its offset from its access point (it rides on the same robot);
* ``random_direction`` keeps ``min_ap_distance_m`` as the authors do: an access point that
  comes within it of another turns round (heading + pi) and steps back; on ``waypoints`` two
  robots may pass each other closer than that (an aisle is shared); path-loss distances are
  floored at ``channel.min_distance_m`` as in the static channel;
* every ``update_ms`` (default 10 ms: 3 cm at 3 m/s) the distances, LOS states, path losses and
  shadowing of all links are recomputed; in between the large-scale gain is held (at 3 m/s and
  10 ms the path loss moves by at most 35.7 log10((d + 0.03) / d) dB: 0.45 dB at 1 m, 0.09 dB at
  5 m);
* the shadowing comes from one Gaussian map per episode ([`cosim.shadow_map`][cosim.shadow_map]), so
  it is spatially consistent and reciprocal; the LOS state of a link compares one uniform per link
  and episode with P_LOS(d(t)), so it changes only when the distance crosses that link's
  threshold (docs/mobility.md#los).

The random numbers: the map and the LOS uniforms from the episode's ``SHADOW_MAP`` stream
(numpy, at set-up), the headings and waypoint choices from counter-based draws of its
``MOBILITY`` keys inside the kernels, so an episode does not depend on its batch.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cosim.deployment import Layout
from cosim.kernels.mobility import large_scale_moving, move_random_direction, move_waypoints
from cosim.rng import Stream, counter_keys, generator
from cosim.scenario import Scenario
from cosim.shadow_map import shadowing_map


def adjacency(n_points: int, edges: Sequence[tuple[int, int]]) -> tuple[np.ndarray, np.ndarray]:
    """The undirected waypoint graph in compressed rows: neighbours of point i are
    ``nbr[ptr[i]:ptr[i + 1]]``, in increasing order."""
    nbrs: list[set[int]] = [set() for _ in range(n_points)]
    for a, b in edges:
        nbrs[a].add(b)
        nbrs[b].add(a)
    ptr = np.zeros(n_points + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([len(s) for s in nbrs])
    nbr = np.array([j for s in nbrs for j in sorted(s)], dtype=np.int64)
    return ptr, nbr


def los_until(u: np.ndarray, clutter_density: float, clutter_size_m: float,
              mode: str) -> np.ndarray:
    """The distance below which a link is LOS: P_LOS(d) = exp(d ln(1 - r) / d_clutter)
    (TR 38.901 Table 7.4.2-1) is > u iff d < ln(u) d_clutter / ln(1 - r); ``threshold`` mode
    uses u = 1/2 for every link (the authors' rule P_LOS > 0.5). r = 0: always LOS."""
    if clutter_density == 0.0:
        return np.full(u.shape, np.inf)
    level = np.full(u.shape, 0.5) if mode == "threshold" else u
    return np.log(level) * clutter_size_m / np.log1p(-clutter_density)


class Motion:
    """The moving positions of a batch: ``ap[e, n]`` now, ``offset[e, n]`` = sensor - AP,
    and [`large`][cosim.mobility.Motion.large] the large-scale gains [E, M, N] at the current
    positions. [`advance`][cosim.mobility.Motion.advance] moves everything by one update; ``track``
    (when kept) holds the AP positions after every update [E, U + 1, N, 2]. ``dense_los=False``
    leaves out the N x N LOS uniforms (the sparse medium's
    [`MovingLists`][cosim.moving_lists.MovingLists] draws its own per link)."""

    def __init__(self, scenario: Scenario, seed: int, episodes: Sequence[int],
                 layouts: Sequence[Layout], keep_track: bool = False,
                 dense_los: bool = True) -> None:
        dep, ch = scenario.deployment, scenario.channel
        mob = dep.mobility
        self.update_ms, self.model = mob.update_ms, mob.model
        self.step_m = mob.speed_mps * mob.update_ms * 1e-3  # v dt per update
        self.ap = np.stack([lay.ap for lay in layouts]).astype(float)
        self.offset = np.stack([lay.sensor - lay.ap for lay in layouts])
        e, n = self.ap.shape[:2]
        r = dep.radius_m
        self.bounds = (r, r, dep.area_m[0] - r, dep.area_m[1] - r)
        self.keys = counter_keys(seed, episodes, Stream.MOBILITY)
        maps, los_u = [], []
        for ep in episodes:
            g = generator(seed, ep, Stream.SHADOW_MAP)
            maps.append(shadowing_map(dep.area_m, ch.shadowing_grid_m, ch.shadowing_correlation_m,
                                      g))
            if dense_los:  # the N x N LOS uniforms (the sparse medium draws its own)
                los_u.append(g.random((n, n)))
        self.field = np.stack(maps)
        self.los_until = los_until(np.stack(los_u), ch.clutter_density, ch.clutter_size_m,
                                   ch.los_mode) if dense_los else None
        gm, dc = ch.shadowing_grid_m, ch.shadowing_correlation_m
        self.params = np.array([ch.carrier_ghz, ch.shadowing_std_db_los,
                                ch.shadowing_std_db_nlos, dc, ch.min_distance_m, gm,
                                np.exp(-gm / dc), np.exp(-gm * np.sqrt(2.0) / dc)])
        self._scratch = np.empty((5, n))  # large_scale_moving's
        self.min_d, self._close = dep.min_ap_distance_m, np.zeros(n, dtype=np.bool_)
        if self.model == "random_direction":  # first towards the centre of the hall
            centre = np.array(dep.area_m) / 2.0
            d = centre - self.ap
            self.heading = np.arctan2(d[..., 1], d[..., 0])
        else:
            self.points = np.array(mob.waypoints, dtype=float)
            self.ptr, self.nbr = adjacency(len(self.points), mob.waypoint_edges)
            dist = np.linalg.norm(self.ap[:, :, None, :] - self.points[None, None], axis=-1)
            self.target = np.argmin(dist, axis=-1).astype(np.int64)  # the nearest waypoint
        self.updates = 0
        self.track = [self.ap.copy()] if keep_track else None

    def large(self) -> np.ndarray:
        """Large-scale gains of every link at the current positions, [E, M, N] (compiled)."""
        out = np.empty(self.ap.shape[:2] + (self.ap.shape[1],))
        assert self.los_until is not None, "made with dense_los=False"
        large_scale_moving(self.ap, self.offset, (self.field, self.los_until, self.params),
                           out, self._scratch)
        return out

    def advance(self) -> None:
        """Move every access point (and its sensor) by one update of ``update_ms``."""
        self.updates += 1
        if self.model == "random_direction":
            move_random_direction(self.ap, self.heading, self.keys, self.updates, self.step_m,
                                  self.min_d, self.bounds, self._close)
        else:
            move_waypoints(self.ap, self.target, self.keys, self.updates, self.step_m,
                           self.points, self.ptr, self.nbr)
        if self.track is not None:
            self.track.append(self.ap.copy())

    def sensors(self) -> np.ndarray:
        """The sensors' positions now, [E, N, 2]."""
        return self.ap + self.offset
