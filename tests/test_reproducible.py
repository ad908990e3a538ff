"""An episode depends on (scenario, seed, episode index) only."""

import numpy as np
import pytest

from cosim import simulate
from tests.conftest import small


@pytest.mark.parametrize("scheme", ["fixed", "cica", "rr5"])
def test_batch_size_does_not_change_episodes(scheme):
    sc = small("horizon_steps=200")
    whole = simulate(sc, scheme, episodes=5, seed=11, batch_size=5)
    ones = simulate(sc, scheme, episodes=5, seed=11, batch_size=1)
    mixed = simulate(sc, scheme, episodes=5, seed=11, batch_size=3)
    np.testing.assert_array_equal(whole.mean_lqr, ones.mean_lqr)
    np.testing.assert_array_equal(whole.mean_lqr, mixed.mean_lqr)
    np.testing.assert_array_equal(whole.dropped, mixed.dropped)
    assert whole.summary()["failure_rate"] == mixed.summary()["failure_rate"]


def test_episode_offset_and_process_count():
    sc = small("horizon_steps=150")
    full = simulate(sc, "cica", episodes=4, seed=3, batch_size=2)
    tail = simulate(sc, "cica", episodes=2, seed=3, first_episode=2)
    np.testing.assert_array_equal(full.mean_lqr[2:], tail.mean_lqr)
    two = simulate(sc, "cica", episodes=4, seed=3, batch_size=1, jobs=2)
    np.testing.assert_array_equal(full.mean_lqr, two.mean_lqr)


def test_seed_changes_the_result_and_schemes_share_deployments():
    sc = small("horizon_steps=100")
    a = simulate(sc, "fixed", episodes=2, seed=1)
    b = simulate(sc, "fixed", episodes=2, seed=2)
    assert not np.array_equal(a.mean_lqr, b.mean_lqr)
    c = simulate(sc, "cica", episodes=2, seed=1)
    np.testing.assert_array_equal(a.ap, c.ap)


def test_block_fading_is_batch_independent_and_changes_over_time():
    # tiny packets, common phase: every sensor sends at every even TTI, alone in none
    sc = small("horizon_steps=120", "channel.fading_model=block", "channel.fading_coherence_ms=7",
               "traffic.phase=zero", "traffic.packet_bytes=4")
    whole = simulate(sc, "fixed", episodes=3, seed=4, batch_size=3, trace=True)
    ones = simulate(sc, "fixed", episodes=3, seed=4, batch_size=1, trace=True)
    np.testing.assert_array_equal(whole.mean_lqr, ones.mean_lqr)
    np.testing.assert_array_equal(whole.trace.sinr_db, ones.trace.sinr_db)
    sinr = whole.trace.sinr_db[0, :, 0]
    assert np.isfinite(sinr[::2]).all() and np.isnan(sinr[1::2]).all()
    per_block = [np.unique(sinr[k:k + 7][np.isfinite(sinr[k:k + 7])]) for k in range(0, 119, 7)]
    assert all(v.size == 1 for v in per_block)  # constant within a coherence block
    assert np.unique(np.concatenate(per_block)).size == len(per_block)  # new draw per block
    static = simulate(small("horizon_steps=120", "traffic.phase=zero", "traffic.packet_bytes=4"),
                      "fixed", episodes=1, seed=4, trace=True)
    s = static.trace.sinr_db[0, :, 0]
    assert np.unique(s[np.isfinite(s)]).size == 1  # static channel, same active set


def test_ar1_fading_runs_are_batch_independent():
    sc = small("horizon_steps=120", "channel.fading_model=ar1", "channel.doppler_hz=100")
    for scheme in ("fixed", "mpr"):
        whole = simulate(sc, scheme, episodes=3, seed=4, batch_size=3)
        ones = simulate(sc, scheme, episodes=3, seed=4, batch_size=1)
        np.testing.assert_array_equal(whole.mean_lqr, ones.mean_lqr)
        np.testing.assert_array_equal(whole.delivered, ones.delivered)
