"""What an agent observes: its local features, read from the engine's packed state by one
compiled pass over the [episode, subnetwork] batch.

Feature f of agent (e, n), in this order (``FEATURES``, units in ``UNITS``):

0. ``cost``: the LQR cost eta = x'Qx + u'Ru of its plant in the last ms (paper eq. (13);
   at reset eta(-1) = x(0)'Q x(0), as the engine starts it): what a CICA access point reads
   ([`cosim.schemes.cica`][cosim.schemes.cica]) before the TTI the action is for;
1. ``age_ms``: ms from the sampling of the newest state its controller has received to the
   next decision (the episode's ms count at reset: no state received yet counts from 0);
2. ``queue``: packets waiting in its sensor's buffer (0 .. L, ``traffic.buffer_packets``);
3. ``sinr_db``: the SINR of its last transmission in dB (paper eq. (5); with K > 1 sub-bands
   the mean of the linear SINRs of the sub-bands used,
   [`cosim.kernels.subband_medium`][cosim.kernels.subband_medium]), floored at
   [`SINR_FLOOR_DB`][cosim.rl.observe.SINR_FLOOR_DB] (also its value before the first transmission);
4. ``interference_dbm_k`` for each sub-band k < K: the interference plus noise its access
   point heard on sub-band k in the last TTI, sum_{m != n} p_{m,k} g_{m,n,k} + sigma_k^2 in
   dBm (the sensing of [`cosim.schemes.subband`][cosim.schemes.subband]; the noise alone before any
   transmission);
5. ``class`` (last, only with ``deployment.classes``): the index of the agent's subnetwork
   class in the scenario's list (docs/model.md#subnetwork-classes), so one policy can serve
   plants of different periods, packets and dynamics. Written by the stepper from the
   batch's class draw, not by the kernel.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cosim.kernels.layout import COUNT, ETA, GOT_TIME, SINR, TX

SINR_FLOOR_DB = -100.0
"""The lowest ``sinr_db`` (and its value before an agent's first transmission). Written out
as -100.0 in [`observe`][cosim.rl.observe.observe]."""

BASE_FEATURES = ("cost", "age_ms", "queue", "sinr_db")
BASE_UNITS = ("LQR cost (dimensionless)", "ms", "packets", "dB")


def feature_names(subbands: int, classes: bool = False) -> tuple[str, ...]:
    """The names of the observation's columns with K = ``subbands`` sub-bands (and the class
    column when the scenario has subnetwork ``classes``)."""
    return (*BASE_FEATURES, *(f"interference_dbm_{k}" for k in range(subbands)),
            *(("class",) if classes else ()))


def feature_lows(subbands: int, noise_mw: float, classes: bool = False) -> np.ndarray:
    """The least value of each feature: 0 for cost, age and queue, the SINR floor, the noise
    (dBm) for the heard interference plus noise, 0 for the class index."""
    return np.array([0.0, 0.0, 0.0, SINR_FLOOR_DB, *[10.0 * math.log10(noise_mw)] * subbands,
                     *((0.0,) if classes else ())])


def feature_units(subbands: int, classes: bool = False) -> tuple[str, ...]:
    """The unit of each column of [`feature_names`][cosim.rl.observe.feature_names]."""
    return (*BASE_UNITS, *("dBm",) * subbands, *(("index",) if classes else ()))


@njit(cache=True)
def observe(plant_f, plant_i, gain, power, used, multi, noise_mw, now, got_origin, out):
    """Write the features of every agent into ``out[e, n, f]`` (module docstring).
    ``gain[e, m, n, k]`` (K = 1: a trailing axis of 1), ``power[e, m]`` the last TTI's total
    powers, ``used[e, m]`` the sub-band masks of its transmitters (``multi``; else every
    transmitter used the one band), ``now`` the batch clock (ms run so far) and
    ``got_origin[e]`` the clock at which slot e's episode started. The heard power is
    summed transmitter by transmitter in index order, each power split evenly over its
    sub-bands (paper eq. (5) per sub-band, the engine's rule)."""
    e_n, n_n, k_n = gain.shape[0], gain.shape[1], gain.shape[3]
    heard = np.empty((n_n, k_n))
    for e in range(e_n):
        heard[:, :] = noise_mw
        for m in range(n_n):
            if plant_i[TX, e, m] == 0:
                continue
            mask = used[e, m] if multi else 1
            c = 0
            for k in range(k_n):
                if (mask >> k) & 1:
                    c += 1
            share = power[e, m] / c
            for k in range(k_n):
                if (mask >> k) & 1:
                    for n in range(n_n):
                        if n != m:
                            heard[n, k] += share * gain[e, m, n, k]
        _write(plant_f, plant_i, heard, e, now, got_origin, out)


@njit(cache=True)
def observe_heard(plant_f, plant_i, heard, now, got_origin, out):
    """[`observe`][cosim.rl.observe.observe] with the heard interference plus noise given,
    ``heard[e, n, k]`` (the sparse medium's:
    [`cosim.kernels.subband_sparse.heard_sparse`][cosim.kernels.subband_sparse.heard_sparse])."""
    for e in range(heard.shape[0]):
        _write(plant_f, plant_i, heard[e], e, now, got_origin, out)


@njit(inline="always")
def _write(plant_f, plant_i, heard, e, now, got_origin, out):
    """The features of episode e's agents, ``heard[n, k]`` their heard power plus noise."""
    for n in range(heard.shape[0]):
        out[e, n, 0] = plant_f[ETA, e, n]
        got = plant_i[GOT_TIME, e, n]
        out[e, n, 1] = now - max(got, got_origin[e])
        out[e, n, 2] = plant_i[COUNT, e, n]
        s = plant_f[SINR, e, n]
        out[e, n, 3] = max(10.0 * math.log10(s), -100.0) if s > 0.0 else -100.0
        for k in range(heard.shape[1]):
            out[e, n, 4 + k] = 10.0 * math.log10(heard[n, k])
