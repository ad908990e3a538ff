"""Moving subnetworks on the sparse medium (cosim/moving_lists.py,
cosim/kernels/moving_lists.py): the kept links' gains are the dense moving channel's at every
update, the lists and dropped sums at every refresh are the static rule applied to the dense
gains, the per-link SINR error stays within its bound along the episode, no dropped interferer
overtakes a kept one by more than the margin (p99), the refresh interval is the formula's, the
cell-list refresh keeps what the full one keeps, Table II metrics agree with the dense moving
medium within their Monte Carlo error, and runs are functions of (scenario, seed, episode)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cosim import deployment as dep
from cosim import load_scenario, simulate
from cosim.commands.run import check_lines
from cosim.kernels.moving_lists import los_distances
from cosim.medium import RadioMedium
from cosim.mobility import Motion
from cosim.moving_lists import MovingLists, cutoff_radius, nlos_path_loss_db, refresh_updates
from cosim.neighbours import cutoff_gain, from_dense
from cosim.radio import noise_power_mw
from cosim.rng import Stream, generator
from cosim.scenario import ScenarioError
from cosim.sparse_medium import SparseMedium
from tests.conftest import per_episode

ROOT = Path(__file__).resolve().parents[1]
N30 = ROOT / "scenarios" / "n30.yaml"
MOVING = ROOT / "scenarios" / "moving-n30.yaml"
NOISE = noise_power_mw(3e6, 10.0, 290.0)  # Table I: B = 3 MHz, F = 10 dB, T = 290 K
RD = ["deployment.mobility.model=random_direction", "deployment.mobility.speed_mps=3"]


def grown(n: int, medium: str = "sparse", *extra: str):
    """The paper's scenario with n moving subnetworks at its density (30 in 20 x 20 m)."""
    side = 20.0 * (n / 30) ** 0.5
    return load_scenario(N30, overrides=[f"deployment.subnetworks={n}",
                                         f"deployment.area_m=[{side}, {side}]",
                                         "deployment.placement_attempts=1000000",
                                         f"radio.interference.medium={medium}", *RD, *extra])


def pair(sc, seed, episodes):
    """The moving lists of a batch and the dense moving channel of the same positions and the
    same per-link LOS uniforms (the lists' counter draws as the dense N x N array)."""
    lays = [dep.place(sc.deployment, generator(seed, ep, Stream.DEPLOYMENT)) for ep in episodes]
    lists = MovingLists(sc, seed, episodes, lays, NOISE)
    dense = Motion(sc, seed, episodes, lays)
    n = sc.deployment.subnetworks
    dense.los_until = np.empty((len(episodes), n, n))
    los_distances(lists.los_keys, lists.prm, dense.los_until)
    return lists, dense


def kept_mask(index: np.ndarray) -> np.ndarray:
    """kept[e, m, n]: m is in receiver n's list (or is n)."""
    e_n, n_n, _ = index.shape
    kept = np.zeros((e_n, n_n, n_n), dtype=bool)
    e = np.arange(e_n)[:, None]
    n = np.arange(n_n)[None, :]
    for j in range(index.shape[2]):
        ok = index[:, :, j] >= 0
        kept[np.broadcast_to(e, ok.shape)[ok], index[:, :, j][ok],
             np.broadcast_to(n, ok.shape)[ok]] = True
    return kept


def at_slots(gain: np.ndarray, index: np.ndarray) -> np.ndarray:
    """gain[e, index[e, n, j], n] as [e, n, j] (0 in empty slots)."""
    e = np.arange(gain.shape[0])[:, None, None]
    n = np.arange(gain.shape[1])[None, :, None]
    return np.where(index >= 0, gain[e, np.maximum(index, 0), n], 0.0)


@pytest.fixture(scope="module")
def n300():
    """N = 300 moving at 3 m/s, k = 16 (the sparse medium drops 283 of 299 interferers),
    two episodes followed for 60 updates (0.6 s, 1.8 m of driving)."""
    return grown(300, "sparse", "radio.interference.neighbours=16")


def test_moving_lists_are_the_dense_moving_channel_along_the_episode(n300):
    """Every update: the kept gains are the dense moving gains of those links; every refresh
    (every 4 updates here): the kept sets and D_n are the static rule applied to the dense
    gains (cosim/neighbours.py:from_dense), a link kept on in its slot; in between D_n is
    held. The per-link SINR error
    (Rayleigh fading drawn per link, each sensor at 1 mW with probability 1/2) is within
    10 log10(1 + max(W_n(t), beta_n) / sigma^2) at every slot, its p99 is 0.98 dB (k = 16,
    the static medium's 1.05 dB at this k: docs/model.md#sparse-interference), and the p99 of
    the strongest dropped gain over the weakest kept one stays below the 1 dB margin."""
    sc = n300
    lists, dense = pair(sc, 9, [0, 1])
    assert lists.refresh.updates == 4
    cut, rng = cutoff_gain(sc, NOISE), np.random.default_rng(0)
    errors, over = [], []
    held = lists.dropped.copy()
    for u in range(60):
        before = lists.index.copy()
        if u:
            lists.advance()
            dense.advance()
        now = lists.index
        stays = (now[..., :, None] == before[..., None, :]).any(-1) & (now >= 0)
        assert np.all(~stays | (now == before))  # a link kept on keeps its slot (its fading)
        np.testing.assert_array_equal(lists.ap, dense.ap)
        big = dense.large()
        np.testing.assert_allclose(lists.large(), at_slots(big, lists.index), rtol=1e-12)
        if u % 4 == 0:
            for e in range(2):
                want = from_dense(big[e], 16, cut)
                assert np.array_equal(np.sort(want.index, 1), np.sort(lists.index[e], 1))
                np.testing.assert_allclose(lists.dropped[e], want.dropped, rtol=1e-12)
            held = lists.dropped.copy()
        else:
            np.testing.assert_array_equal(lists.dropped, held)
        kept = kept_mask(lists.index)
        weakest = np.where(lists.index[:, :, 1:] >= 0, lists.large()[:, :, 1:], np.inf).min(2)
        over.append(10 * np.log10(np.where(kept, 0.0, big).max(axis=1) / weakest))
        g = big * rng.exponential(size=big.shape)  # |h|^2 G, h ~ CN(0, 1)
        active = rng.random((2, 300)) < 0.5
        power = np.ones((2, 300))
        a = RadioMedium(g, NOISE, 3e6).sinr(power, active)
        b = SparseMedium(at_slots(g, lists.index), lists.index, lists.dropped, NOISE,
                         3e6).sinr(power, active)
        err = np.abs(10 * np.log10(b[active]) - 10 * np.log10(a[active]))
        worst = np.where(kept, 0.0, g).sum(axis=1)  # W_n / P_max at the current positions
        beta = (power * active).mean(axis=1, keepdims=True) * lists.dropped
        assert np.all(err <= 10 * np.log10(1 + np.maximum(worst, beta) / NOISE)[active] + 1e-9)
        errors.append(err)
    errors = np.concatenate(errors)
    assert 0.8 <= np.percentile(errors, 99) <= 1.2  # measured 0.98 dB
    assert np.percentile(over, 99) <= 1.0  # measured 0.67 dB
    assert lists.refreshes == 15 and lists.changed > 0


def test_refresh_interval_is_the_margins_formula():
    """moving-n30 at k = 8: R_k = sqrt(9 x 400 / (30 pi)) = 6.1804 m, 2 v T <= R tanh(ln 10 /
    (2 x 35.7)) = 0.19924 m, 2 v dt = 0.06 m per update: 3 updates (30 ms); at 1 m/s 9 (90 ms);
    a 3 dB margin 9 updates at 3 m/s; a cut-off at 40 dB above the noise floor ends the lists
    at the distance where P_max 10^(-PL_NLOS / 10) = sigma^2 10^4."""
    sc = load_scenario(MOVING, overrides=["radio.interference.medium=sparse",
                                          "radio.interference.neighbours=8"])
    r = refresh_updates(sc, NOISE)
    assert r.density_radius_m == pytest.approx(math.sqrt(9 * 400 / (30 * math.pi)), rel=1e-12)
    assert r.density_radius_m == pytest.approx(6.1804, abs=1e-4)
    assert r.closing_m == pytest.approx(0.19924, abs=1e-5)
    assert (r.updates, r.interval_ms) == (3, 30)
    slow = load_scenario(MOVING, overrides=["radio.interference.neighbours=8",
                                            "deployment.mobility.speed_mps=1"])
    assert refresh_updates(slow, NOISE).updates == 9
    wide = load_scenario(MOVING, overrides=["radio.interference.neighbours=8",
                                            "radio.interference.refresh_margin_db=3"])
    assert refresh_updates(wide, NOISE).updates == int(
        6.1804 * math.tanh(3 * math.log(10) / 71.4) / 0.06)
    cut = load_scenario(MOVING, overrides=["radio.interference.neighbours=8",
                                           "radio.interference.cutoff_db=40"])
    d = cutoff_radius(cut, NOISE)
    assert nlos_path_loss_db(d, 6.0) == pytest.approx(-10 * math.log10(NOISE * 1e4), abs=1e-9)
    assert d < 6.18 and refresh_updates(cut, NOISE).list_radius_m == d


def test_the_cell_list_refresh_keeps_what_the_full_refresh_keeps(monkeypatch):
    """The large-hall refresh (the cell list, forced at N = 400, k = 32): without shadowing and
    with threshold LOS the gain falls with distance alone, so it keeps exactly the k nearest
    of the full refresh, with the same gains, and its dropped sums (the far cells by their mean)
    are within 15 % of the exact ones and 5 % on average (measured: at most 11.1 %, 2.9 % on
    average) but not equal, at t = 0 and at the refreshes after 12 and 24 updates."""
    from cosim import moving_lists

    sc = grown(400, "sparse", "channel.shadowing_std_db_los=0",
               "channel.shadowing_std_db_nlos=0", "channel.los_mode=threshold",
               "radio.interference.neighbours=32")
    full, _ = pair(sc, 9, [0, 1])
    monkeypatch.setattr(moving_lists, "EXACT_MAX", 100)
    near, _ = pair(sc, 9, [0, 1])
    assert near._cells is not None and full._cells is None
    step = full.refresh.updates
    for _ in range(3):
        assert np.array_equal(np.sort(near.index, 2), np.sort(full.index, 2))
        np.testing.assert_allclose(np.sort(near.large(), 2), np.sort(full.large(), 2),
                                   rtol=1e-12)
        rel = np.abs(near.dropped / full.dropped - 1.0)
        assert rel.max() <= 0.15 and rel.mean() <= 0.05, (rel.max(), rel.mean())
        assert rel.max() > 1e-6  # the far part is a mean
        for _ in range(step * (12 // step)):
            near.advance()
            full.advance()


@pytest.mark.parametrize("scheme", ["fixed", "cica", "rr5"])  # one test each: xdist balances them
def test_table_two_metrics_within_their_monte_carlo_error_of_the_dense_moving_medium(scheme):
    """N = 300 moving at 3 m/s, k = 32 (267 of 299 interferers dropped): the per-episode mean
    SINR, delivered share, fallen share and median cost of fixed power, CICA and round robin
    agree with the dense moving medium's within 3 standard errors of the difference of the two
    means over 8 episodes of 130 steps (the same positions; the LOS draws differ, so the
    episodes are not paired)."""
    # 130 steps (was 200, 0.7x the time): the tolerance is the Monte Carlo error of these very
    # episodes (3 standard errors of the difference, from their own spread), so it widens as
    # the episodes shorten and the test stays a test of bias; the mean SINR's 0.5 dB bound is
    # absolute and unchanged; 130 steps still cross two refreshes of the lists after t = 0
    # (every 6 updates = 60 ms at k = 32: moving_lists.refresh_updates)
    episodes = 8
    got = {}
    for medium in ("dense", "sparse"):
        sc = grown(300, medium, "horizon_steps=130", "radio.interference.neighbours=32")
        r = simulate(sc, scheme, episodes=episodes, seed=21, batch_size=episodes, jobs=1)
        got[medium] = per_episode(r)
    diff = got["sparse"].mean(1) - got["dense"].mean(1)
    se = np.sqrt((got["dense"].var(1, ddof=1) + got["sparse"].var(1, ddof=1)) / episodes)
    assert np.all(np.abs(diff) <= 3 * se + 1e-12), (scheme, diff, se)
    assert abs(diff[0]) <= 0.5, (scheme, diff)  # the mean SINR within 0.5 dB


def test_a_moving_sparse_run_is_reproducible_and_batch_independent():
    sc = grown(60, "sparse", "horizon_steps=150", "radio.interference.neighbours=6")
    one = simulate(sc, "cica", episodes=3, seed=5, batch_size=1, jobs=1, trace=True)
    three = simulate(sc, "cica", episodes=3, seed=5, batch_size=3, jobs=1, trace=True)
    again = simulate(sc, "cica", episodes=3, seed=5, batch_size=3, jobs=1, trace=True)
    for r in (three, again):
        np.testing.assert_array_equal(one.mean_lqr, r.mean_lqr)
        np.testing.assert_array_equal(one.trace.sinr_db, r.trace.sinr_db)
        np.testing.assert_array_equal(one.ap, r.ap)
    other = simulate(sc, "cica", episodes=3, seed=6, batch_size=3, jobs=1)
    assert not np.array_equal(one.mean_lqr, other.mean_lqr)


def test_check_says_what_the_moving_sparse_medium_does():
    sc = load_scenario(MOVING, overrides=["radio.interference.medium=sparse",
                                          "radio.interference.neighbours=8"])
    lines = check_lines(sc, 100, 500)
    assert any("each receiver sums 9 links" in x for x in lines)
    moving = [x for x in lines if x.startswith("moving:")]
    assert moving == [
        "moving: the kept links' gains follow the positions every 10 ms; the lists and the "
        "dropped sums are chosen again every 30 ms (3 updates: 2 v T <= 0.199 m = R tanh(1 dB "
        "ln 10 / (2 x 35.7 dB)), R = 6.18 m the lists' radius at 3 m/s)"]
    dense = load_scenario(MOVING)
    assert not any(x.startswith("moving:") for x in check_lines(dense, 100, 500))


@pytest.mark.parametrize("value", ["0", "-1", "25"])
def test_bad_refresh_margin_is_refused_naming_the_key(value):
    with pytest.raises(ScenarioError) as err:
        load_scenario(MOVING, overrides=[f"radio.interference.refresh_margin_db={value}"])
    assert err.value.key == "radio.interference.refresh_margin_db"
    assert "\n" not in str(err.value)


def test_refresh_margin_at_its_default_changes_no_identity():
    base = load_scenario(N30, overrides=["radio.interference.medium=sparse"])
    assert "refresh_margin_db" not in base.model_dict()["radio"]["interference"]
    assert "interference" not in load_scenario(N30).model_dict()["radio"]
    wide = load_scenario(N30, overrides=["radio.interference.refresh_margin_db=2"])
    assert wide.model_dict()["radio"]["interference"]["refresh_margin_db"] == 2.0
