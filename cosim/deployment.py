"""Where the subnetworks stand: access points and sensors in the factory hall.

Access points are drawn uniformly in the inner (L - 2r) x (L - 2r) square, each at
least ``min_ap_distance_m`` from all earlier ones (sequential rejection sampling,
as in the authors' code, docs/model.md#deployment); each sensor sits at a distance uniform in
``sensor_distance_m`` from its access point, at a uniform angle.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from cosim.scenario import Deployment


class PlacementError(RuntimeError):
    """The requested density could not be placed within the attempt budget."""


@dataclass(frozen=True)
class Layout:
    """Positions of one episode, in metres: ``ap[n]`` and ``sensor[n]``, shape [N, 2]."""

    ap: np.ndarray
    sensor: np.ndarray


def place(cfg: Deployment, rng: np.random.Generator) -> Layout:
    """Draw one deployment. Raises [`PlacementError`][cosim.deployment.PlacementError] rather than
    looping forever."""
    n = cfg.subnetworks
    lo = np.array([cfg.radius_m, cfg.radius_m])
    span = np.array(cfg.area_m) - 2 * cfg.radius_m
    d2 = cfg.min_ap_distance_m**2
    ap = np.empty((n, 2))
    budget = cfg.placement_attempts
    placed = 0
    while placed < n:
        if budget <= 0:
            raise PlacementError(
                f"too dense: placed only {placed} of {n} access points "
                f"{cfg.min_ap_distance_m:g} m apart in {cfg.placement_attempts} attempts"
            )
        k = min(budget, 256)
        budget -= k
        cand = lo + rng.random((k, 2)) * span
        placed = _accept(ap, placed, cand, d2)
    dmin, dmax = cfg.sensor_distance_m
    dist = rng.uniform(dmin, dmax, n)
    ang = rng.uniform(0.0, 2 * np.pi, n)
    sensor = ap + np.stack([dist * np.cos(ang), dist * np.sin(ang)], axis=1)
    return Layout(ap=ap, sensor=sensor)


def _accept(ap, placed, cand, d2):
    """``_accept_loop``, compiled on first use (importing this module loads no numba:
    the CLI imports it to build its parser)."""
    return _compiled_accept()(ap, placed, cand, d2)


@lru_cache(maxsize=1)
def _compiled_accept():
    from numba import njit

    return njit(cache=True)(_accept_loop)


def _accept_loop(ap, placed, cand, d2):
    """Take the candidates in order that are at least sqrt(d2) from every access point placed
    so far (squared distance dx^2 + dy^2 >= d2), until all are placed; returns the count."""
    n = ap.shape[0]
    for c in range(cand.shape[0]):
        if placed == n:
            break
        ok = True
        for i in range(placed):
            dx = ap[i, 0] - cand[c, 0]
            dy = ap[i, 1] - cand[c, 1]
            if dx * dx + dy * dy < d2:
                ok = False
                break
        if ok:
            ap[placed, 0] = cand[c, 0]
            ap[placed, 1] = cand[c, 1]
            placed += 1
    return placed
