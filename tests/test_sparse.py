"""The sparse medium against the dense one: the neighbour lists hold the dense channel's gains,
the sparse kernels reproduce the dense SINR when nothing is dropped, the per-link SINR error
from dropping stays within the stated bound (and its p99 within 0.1 dB at N = 300), Table II
metrics agree within their Monte Carlo error, and the deployment's cell list places exactly
what the full rejection loop placed."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from cosim import deployment as dep
from cosim import load_scenario, simulate
from cosim.channel import large_scale_gain
from cosim.engine import BatchSimulation
from cosim.episodes import draw_setup
from cosim.errors import LimitError
from cosim.limits import check_batch
from cosim.medium import RadioMedium
from cosim.neighbours import cutoff_gain, from_dense, medium_choice, neighbour_channel
from cosim.radio import noise_power_mw
from cosim.rng import Stream, generator
from cosim.schemes import make_scheme
from cosim.sparse_medium import SparseMedium
from tests.conftest import per_episode

ROOT = Path(__file__).resolve().parents[1]
N30 = ROOT / "scenarios" / "n30.yaml"
SUB = ROOT / "scenarios" / "subbands-n30.yaml"
NOISE = noise_power_mw(3e6, 10.0, 290.0)  # Table I: B = 3 MHz, F = 10 dB, T = 290 K


def grown(n: int, medium: str = "dense", *extra: str, path: Path = N30):
    """The paper's scenario with n subnetworks at its density (30 in 20 x 20 m)."""
    side = 20.0 * (n / 30) ** 0.5
    return load_scenario(path, overrides=[f"deployment.subnetworks={n}",
                                          f"deployment.area_m=[{side}, {side}]",
                                          "deployment.placement_attempts=1000000",
                                          f"radio.interference.medium={medium}", *extra])


def sparse_gains(gain: np.ndarray, index: np.ndarray) -> np.ndarray:
    """gain[e, index[e, n, j], n(, k)] laid out as the sparse medium's [e, n, j(, k)]."""
    e = np.arange(gain.shape[0])[:, None, None]
    n = np.arange(gain.shape[1])[None, :, None]
    out = gain[e, np.maximum(index, 0), n]
    mask = index >= 0
    return np.where(mask[..., None] if gain.ndim == 4 else mask, out, 0.0)


def test_neighbour_lists_hold_the_dense_channels_gains():
    sc = grown(120, "sparse", "radio.interference.neighbours=12",
               "radio.interference.cutoff_db=10")
    for ep in range(2):
        layout = dep.place(sc.deployment, generator(5, ep, Stream.DEPLOYMENT))
        large = large_scale_gain(layout, sc.channel, generator(5, ep, Stream.CHANNEL))
        got = neighbour_channel(layout, sc, generator(5, ep, Stream.CHANNEL), NOISE)
        want = from_dense(large, 12, cutoff_gain(sc, NOISE))
        assert np.array_equal(np.sort(got.index, 1), np.sort(want.index, 1))
        np.testing.assert_allclose(np.sort(got.large, 1), np.sort(want.large, 1), rtol=1e-12)
        np.testing.assert_allclose(got.dropped, want.dropped, rtol=1e-12)
        # every link is either kept or dropped: the kept plus the dropped are the whole column
        off = large.sum(axis=0) - np.diagonal(large)
        np.testing.assert_allclose(got.large[:, 1:].sum(1) + got.dropped, off, rtol=1e-12)
        # the cut-off: no kept interferer below it, P_max G >= sigma^2 10^(10 / 10)
        kept = got.large[:, 1:][got.index[:, 1:] >= 0]
        assert kept.min() >= NOISE * 10.0 and (got.index[:, 1:] >= 0).sum(1).max() <= 12


@pytest.mark.parametrize("path,scheme", [(N30, "fixed"), (N30, "cica"), (SUB, "fixed")])
def test_sparse_kernels_are_the_dense_medium_when_nothing_is_dropped(path, scheme):
    """k = N - 1, no cut-off: the sparse kernels sum every link, so every result is the dense
    engine's (to rounding: the sums run in another order)."""
    sc = load_scenario(path, overrides=["horizon_steps=150"])
    spec = sc.scheme(scheme)
    results = []
    for sparse in (False, True):
        sim = BatchSimulation(sc, make_scheme(spec.name, spec.kind, spec.params), 3, range(3))
        if sparse:
            n = sc.deployment.subnetworks
            lists = [from_dense(g, n - 1, 0.0) for g in sim.setup.large_scale]
            index = np.stack([nb.index for nb in lists])
            sim.medium = SparseMedium(sparse_gains(sim.medium.gain, index), index,
                                      np.zeros(index.shape[:2]), sim.medium.noise_mw,
                                      sim.medium.bandwidth_hz)
        results.append(sim.run())
    dense, sparse = results
    np.testing.assert_allclose(sparse.sinr_db_sum, dense.sinr_db_sum, rtol=1e-9)
    np.testing.assert_array_equal(sparse.delivered, dense.delivered)
    np.testing.assert_allclose(sparse.mean_lqr, dense.mean_lqr, rtol=1e-9)


@pytest.fixture(scope="module")
def n300():
    """Four deployments of N = 300 at the paper's density, dense channel."""
    sc = grown(300)
    return sc, draw_setup(sc, 11, range(4))


def test_sinr_error_of_the_dropped_interference_is_within_its_bound(n300):
    """Per link: |SINR_sparse - SINR_dense| in dB <= 10 log10(1 + max(W_n, beta_n) / sigma^2),
    W_n = P_max sum_{dropped} g_mn (every dropped interferer at full power, its own fading),
    beta_n the background; and the p99 over links and slots <= 0.1 dB at N = 300 (k = 160, each
    sensor transmitting with probability 1/2, the paper's 1 mW)."""
    sc, setup = n300
    keep = 160
    lists = [from_dense(g, keep, 0.0) for g in setup.large_scale]
    index = np.stack([nb.index for nb in lists])
    dropped = np.stack([nb.dropped for nb in lists])
    dense = RadioMedium(setup.gain, NOISE, 3e6)
    sparse = SparseMedium(sparse_gains(setup.gain, index), index, dropped, NOISE, 3e6)
    kept = np.zeros(setup.gain.shape, dtype=bool)  # kept[e, m, n]
    e_ix, n_ix = np.meshgrid(range(4), range(300), indexing="ij")
    for j in range(index.shape[2]):
        kept[e_ix, index[:, :, j], n_ix] = True
    worst = np.where(kept, 0.0, setup.gain).sum(axis=1)  # W_n / P_max, P_max = 1 mW
    rng = np.random.default_rng(0)
    errors = []
    power = np.ones((4, 300))
    for _ in range(10):
        active = rng.random((4, 300)) < 0.5
        a, b = dense.sinr(power, active), sparse.sinr(power, active)
        err = np.abs(10 * np.log10(b[active]) - 10 * np.log10(a[active]))
        beta = (power * active).mean(axis=1, keepdims=True) * dropped
        bound = 10 * np.log10(1 + np.maximum(worst, beta) / NOISE)[active]
        assert np.all(err <= bound + 1e-9)
        errors.append(err)
    errors = np.concatenate(errors)
    assert np.percentile(errors, 99) <= 0.1
    assert np.percentile(errors, 99) > 0.0  # something was dropped: the test measures it


def test_table_two_metrics_within_their_monte_carlo_error_of_the_dense_medium():
    """N = 300, the default k = 128: the per-episode mean SINR, delivered share, fallen share
    and median cost of fixed power, CICA and round robin agree with the dense medium's within
    the Monte Carlo error of the dense result (3 standard errors of its mean over 6 episodes of
    200 steps; the same episodes on both media, so the paired differences are also small)."""
    episodes = 6
    for scheme in ("fixed", "cica", "rr5"):
        got = {}
        for medium in ("dense", "sparse"):
            sc = grown(300, medium, "horizon_steps=200")
            r = simulate(sc, scheme, episodes=episodes, seed=21, batch_size=episodes, jobs=1)
            got[medium] = per_episode(r)
        diff = got["sparse"].mean(1) - got["dense"].mean(1)
        se = np.sqrt(got["dense"].var(1, ddof=1) / episodes)
        assert np.all(np.abs(diff) <= 3 * se + 1e-12), (scheme, diff, se)


def test_medium_choice_and_its_refusals():
    assert medium_choice(grown(30, "auto"))[0] == "dense"
    assert medium_choice(grown(1000, "auto"))[0] == "sparse"
    assert "radio.interference.medium is sparse" in medium_choice(grown(30, "sparse"))[1]
    # MPR runs within each interference neighbourhood (tests/test_subband_sparse.py)
    assert simulate(grown(60, "sparse", "horizon_steps=5"), "mpr", episodes=1).mean_lqr.shape \
        == (1, 60)
    with pytest.raises(LimitError, match=r"needs about 20.9 GB.*limit of 4 GB"):
        check_batch("--batch", 4, 4, grown(10_000, "dense", "episodes=4", "horizon_steps=200"))
    check_batch("--batch", 4, 4, grown(10_000, "sparse"))  # the sparse medium fits
    with pytest.raises(LimitError, match=r"links per receiver \(dense medium\)"):
        grown(10_000, "dense")  # 500 episodes x 4000 steps x N^2: years


def test_the_cell_list_places_what_the_full_loop_placed():
    sc = load_scenario(N30)
    for n, side in [(30, 20.0), (35, 20.0), (300, 63.2)]:
        cfg = dataclasses.replace(sc.deployment, subnetworks=n, area_m=(side, side),
                                  placement_attempts=10**6)
        for ep in range(3):
            rng = generator(7, ep, Stream.DEPLOYMENT)
            lo = np.array([cfg.radius_m, cfg.radius_m])
            span = np.array(cfg.area_m) - 2 * cfg.radius_m
            ap, placed = np.empty((n, 2)), 0
            while placed < n:  # the reference: every candidate against every placed point
                placed = dep._accept(ap, placed, lo + rng.random((256, 2)) * span,
                                     cfg.min_ap_distance_m ** 2)
            got = dep.place(cfg, generator(7, ep, Stream.DEPLOYMENT)).ap
            np.testing.assert_array_equal(got, ap)
            gaps = np.sqrt(((got[:, None] - got[None]) ** 2).sum(-1)) + np.eye(n) * 1e9
            assert gaps.min() >= cfg.min_ap_distance_m


def test_large_halls_visit_only_nearby_pairs_and_add_the_far_ones_by_their_mean(monkeypatch):
    """Without shadowing and with threshold LOS the gain falls with distance alone, so the near
    pass (cell list) must keep exactly the k nearest of the full pass, and its dropped sum (the
    near links exactly, the far cells by their gain at the cells' centres) stays within 10 % of
    the exact one."""
    import cosim.neighbours as nbm

    sc = grown(400, "sparse", "channel.shadowing_std_db_los=0", "channel.shadowing_std_db_nlos=0",
               "channel.los_mode=threshold", "radio.interference.neighbours=32")
    layout = dep.place(sc.deployment, generator(9, 0, Stream.DEPLOYMENT))
    exact = neighbour_channel(layout, sc, generator(9, 0, Stream.CHANNEL), NOISE)
    monkeypatch.setattr(nbm, "EXACT_MAX", 100)
    near = neighbour_channel(layout, sc, generator(9, 0, Stream.CHANNEL), NOISE)
    assert np.array_equal(np.sort(near.index, 1), np.sort(exact.index, 1))
    np.testing.assert_allclose(np.sort(near.large, 1), np.sort(exact.large, 1), rtol=1e-12)
    np.testing.assert_allclose(near.dropped, exact.dropped, rtol=0.1)
    assert not np.allclose(near.dropped, exact.dropped, rtol=1e-6)  # the far part is a mean


@pytest.mark.parametrize("path", [N30, SUB])
def test_sparse_kernels_compute_the_sparse_sinr_with_its_background(path):
    """With k = 6 of 29 interferers kept, every traced SINR of the sparse engine is the sparse
    medium's formula p g_nn / (kept interference + pbar D_n + sigma^2) of the traced powers
    (one band; with K = 3 sub-bands the mean over the sub-bands of that formula per sub-band,
    each at P / 3, pbar_k the mean of the powers on sub-band k)."""
    sc = load_scenario(path, overrides=["horizon_steps=40"])
    spec = sc.scheme("fixed")
    sim = BatchSimulation(sc, make_scheme(spec.name, spec.kind, spec.params), 4, range(2),
                          trace=True)
    lists = [from_dense(g, 6, 0.0) for g in sim.setup.large_scale]
    index = np.stack([nb.index for nb in lists])
    dropped = np.stack([nb.dropped for nb in lists])
    medium = SparseMedium(sparse_gains(sim.medium.gain, index), index, dropped,
                          sim.medium.noise_mw, sim.medium.bandwidth_hz)
    sim.medium = medium
    tr = sim.run().trace
    assert tr is not None and dropped.min() > 0
    bands = sc.radio.subbands
    checked = 0
    for t in range(40):
        active = np.isfinite(tr.sinr_db[:, t])
        if not active.any():
            continue
        power = tr.power_mw[:, t] / bands
        per_band = [SparseMedium(medium.gain[..., k] if bands > 1 else medium.gain, index,
                                 dropped, medium.noise_mw, 1.0).sinr(power, active)
                    for k in range(bands)]
        want = 10 * np.log10(np.mean(per_band, axis=0)[active])
        np.testing.assert_allclose(tr.sinr_db[:, t][active], want, rtol=1e-9, atol=1e-9)
        checked += int(active.sum())
    assert checked > 100


def test_far_background_carries_the_receivers_own_shadowing(monkeypatch):
    """With shadowing on, a far link's shadowing is sigma (Z_m + Z_n) / sqrt 2 (Adeogun et al.),
    so the dropped background D_n of the dense channel falls with the receiver's own field Z_n:
    log D_n against Z_n has a slope near -sigma_NLOS ln10 / (10 sqrt 2) = -1.17 per unit Z. The
    large-hall pass (cell list, far cells by their mean times the receiver's factor) must give
    the dense channel's slope: over 8 episodes of N = 400, k = 32, the per-episode slopes differ
    by -0.066 on average (standard error 0.054); without the receiver's factor on the far part
    the difference was +0.351 (0.069), the far share of D_n losing its tie to Z_n."""
    import cosim.neighbours as nbm

    sc = grown(400, "sparse", "radio.interference.neighbours=32")
    fields: list[np.ndarray] = []
    draw = nbm.shadowing_field

    def keep(*args, **kwargs):
        fields.append(draw(*args, **kwargs))
        return fields[-1]

    monkeypatch.setattr(nbm, "shadowing_field", keep)
    slopes: dict[int, list[float]] = {500: [], 100: []}
    for ep in range(8):
        layout = dep.place(sc.deployment, generator(9, ep, Stream.DEPLOYMENT))
        for exact_max in slopes:  # 500: every pair, the dense channel's sums; 100: the cells
            monkeypatch.setattr(nbm, "EXACT_MAX", exact_max)
            nb = neighbour_channel(layout, sc, generator(9, ep, Stream.CHANNEL), NOISE)
            z_rx = fields[-1][400:]  # the field at the access points
            slopes[exact_max].append(float(np.polyfit(z_rx, np.log(nb.dropped), 1)[0]))
    dense = np.array(slopes[500])
    diff = np.array(slopes[100]) - dense
    se = diff.std(ddof=1) / np.sqrt(diff.size)
    assert -1.3 < dense.mean() < -0.7  # the dense channel's own tie to Z_n
    assert abs(diff.mean()) < 0.2 and abs(diff.mean()) < 3 * se
