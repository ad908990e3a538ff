"""MPR and the sub-band allocators in a moving hall on the sparse medium: with nothing dropped
(k + 1 >= N) the sparse medium's neighbour lists are the whole gain matrix, so at every TTI of a
real moving run (random direction, the lists refreshed as the subnetworks drive) each decision
equals the one the dense form of the same scheme takes on the dense gains the lists hold
(docs/mobility.md#sparse)."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.engine import BatchSimulation
from cosim.medium import RadioMedium
from cosim.scenario import load_scenario
from cosim.schemes import make_scheme
from cosim.sparse_medium import SparseMedium
from tests.conftest import N30, ROOT

SUB = ROOT / "scenarios" / "subbands-n30.yaml"
# 12 subnetworks at the paper's density, k = 11: every link kept, nothing dropped; moving at
# 3 m/s (AR(1) fading at the speed's correlation, the positions every 10 ms)
HALL = ["deployment.subnetworks=12", "deployment.area_m=[12.65, 12.65]",
        "radio.interference.medium=sparse", "radio.interference.neighbours=11",
        "deployment.mobility.model=random_direction", "deployment.mobility.speed_mps=3",
        "horizon_steps=80"]


def dense_of(medium: SparseMedium) -> np.ndarray:
    """The dense gain [E, M, N(, K)] the lists hold: g[e, index[e, n, j], n] = kept[e, n, j]."""
    g = medium.gain
    out = np.zeros((g.shape[0], g.shape[1], *g.shape[1:2], *g.shape[3:]))
    e, n, j = np.nonzero(medium.index >= 0)
    out[e, medium.index[e, n, j], n] = g[e, n, j]
    return out


def twin_run(path, scheme: str, *extra: str):
    """A moving sparse run of ``scheme`` and, decision by decision, the same scheme on the
    dense medium of the lists' gains (fed the same views and the same channel changes):
    (result, sparse allocations, dense allocations, motion)."""
    sc = load_scenario(path, overrides=[*HALL, *extra])
    spec = sc.scheme(scheme)
    sim = BatchSimulation(sc, make_scheme(spec.name, spec.kind, spec.params), 5, range(2))
    medium = sim.medium
    assert isinstance(medium, SparseMedium) and not medium.dropped.any()
    twin = make_scheme(spec.name, spec.kind, spec.params)
    dense = RadioMedium(dense_of(medium), medium.noise_mw, medium.bandwidth_hz)
    twin.start_batch(dense)
    seen = {"gain": medium.gain}
    got: list = []
    want: list = []
    allocate = sim.scheme.allocate

    def both(view):
        a = allocate(view)
        if medium.gain is not seen["gain"]:  # the engine moved the channel (set_gain)
            seen["gain"] = medium.gain
            dense.set_gain(dense_of(medium))
            twin.channel_changed(dense)
        b = twin.allocate(view)
        got.append((np.array(a.power_mw), None if a.subbands is None else np.array(a.subbands)))
        want.append((np.array(b.power_mw), None if b.subbands is None else np.array(b.subbands)))
        return a

    sim.scheme.allocate = both
    start = dense_of(medium)
    result = sim.run()
    assert not np.allclose(dense_of(medium), start, rtol=0.1)  # the gains moved
    return result, got, want, sim.motion


@pytest.mark.parametrize("scheme", ["sisa", "sequential_greedy", "colouring",
                                    "least_interfered", "sisa_mpr"])
def test_sub_band_allocators_in_a_moving_hall_are_the_dense_ones_when_nothing_is_dropped(
        scheme):
    """K = 3 sub-bands, 2 episodes x 80 TTIs (8 updates of the positions, refreshes of the
    lists every few): the same sub-bands every TTI (SISA, greedy and colouring from the lists'
    walks, least-interfered from the interference sensed on the lists), and the same powers
    (MPR per co-channel set: to the solver's tolerance)."""
    _, got, want, motion = twin_run(SUB, scheme)
    assert len(got) == 80 and motion.updates == 7 and motion.refreshes >= 2
    for (p, s), (q, r) in zip(got, want, strict=True):
        np.testing.assert_array_equal(s, r)
        if scheme == "sisa_mpr":
            np.testing.assert_allclose(p, q, rtol=1e-5)
        else:
            np.testing.assert_array_equal(p, q)
    bands = np.stack([s for _, s in got])
    assert len(np.unique(bands)) >= 2  # sub-bands were chosen, not all the same one
    assert (bands != bands[0]).any()  # and the assignment moves with the hall


def test_mpr_in_a_moving_hall_is_the_dense_mpr_when_nothing_is_dropped():
    """One band, one neighbourhood of all 12 (neighbourhood >= N), no cache: the sparse MPR
    solves the dense problem on the moving gains, so the same powers every TTI, bit for bit,
    and not all at Pmax."""
    result, got, want, motion = twin_run(N30, "mpr", "schemes.mpr.cache=false")
    assert len(got) == 80 and motion.updates == 7
    for (p, _), (q, _) in zip(got, want, strict=True):
        np.testing.assert_array_equal(p, q)
    power = np.stack([p for p, _ in got])
    sent = power[power > 0]
    assert sent.min() < 0.5 * sent.max()
    assert np.isfinite(result.mean_lqr).all()
