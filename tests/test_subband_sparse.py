"""The sub-band allocators on the sparse medium's neighbour graph (cosim/kernels/subband_sparse.py):
the dense allocations exactly when nothing is dropped (k + 1 >= N), Table II metrics within their
Monte Carlo error of the dense medium's at N = 300 with dropped links, and the refusals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim import allocators, load_scenario, simulate
from cosim.engine import BatchSimulation
from cosim.kernels.subband_sparse import (
    greedy_sparse_batch,
    heard_sparse,
    out_lists,
    sisa_sparse_batch,
)
from cosim.neighbours import from_dense
from cosim.scenario import ScenarioError
from cosim.schemes import make_scheme
from cosim.sparse_medium import SparseMedium

ROOT = Path(__file__).resolve().parents[1]
SUB = ROOT / "scenarios" / "subbands-n30.yaml"


def sparse_gains(gain: np.ndarray, index: np.ndarray) -> np.ndarray:
    """gain[e, index[e, n, j], n, k] laid out as the sparse medium's [e, n, j, k]."""
    e = np.arange(gain.shape[0])[:, None, None]
    n = np.arange(gain.shape[1])[None, :, None]
    return np.where((index >= 0)[..., None], gain[e, np.maximum(index, 0), n], 0.0)


def lists_of(large: np.ndarray, keep: int) -> tuple[np.ndarray, np.ndarray]:
    """index[e, n, j], dropped[e, n] of the k = ``keep`` strongest by ``large[e, m, n]``."""
    nb = [from_dense(g, keep, 0.0) for g in large]
    return np.stack([b.index for b in nb]), np.stack([b.dropped for b in nb])


def random_channel(seed: int, e: int, n: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Large-scale gains with a strong diagonal and Rayleigh-faded gains [e, m, n, k]."""
    rng = np.random.default_rng(seed)
    large = 10.0 ** (-rng.uniform(6, 11, (e, n, n)))
    large[:, np.arange(n), np.arange(n)] = 10.0 ** (-rng.uniform(4, 5, (e, n)))
    return large, large[..., None] * rng.exponential(1.0, (e, n, n, k))


@pytest.mark.parametrize("n,k_n", [(12, 3), (25, 4), (40, 2)])
def test_allocators_on_the_whole_neighbour_graph_are_the_dense_ones(n, k_n):
    """k = N - 1, no cut-off: every link kept (in the lists' own order, strongest first), so
    SISA, the sequential greedy and the colouring give the dense assignment exactly."""
    large, gain = random_channel(n, 4, n, k_n)
    index, dropped = lists_of(large, n - 1)
    assert not dropped.any()
    sg = np.ascontiguousarray(sparse_gains(gain, index))
    start = np.random.default_rng(1).integers(0, k_n, (4, n))
    want, got = start.copy(), start.copy()
    allocators.sisa_batch(gain, want, 7)
    sisa_sparse_batch(sg, index, dropped, got, 7)
    np.testing.assert_array_equal(got, want)
    want, got = np.zeros((4, n), np.int64), np.zeros((4, n), np.int64)
    allocators.greedy_batch(gain, k_n, want)
    greedy_sparse_batch(sg, index, dropped, k_n, got)
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(allocators.colouring_sparse_batch(sg, index, k_n),
                                  allocators.colouring_batch(gain, k_n))
    # and the allocation is not trivial: SISA moved subnetworks, several sub-bands in use
    assert (want != start).any() and len(np.unique(want)) == k_n


def test_sisa_and_greedy_costs_on_a_dropped_graph_by_hand():
    """N = 4, K = 2, each receiver keeps one interferer: the costs of one SISA move and one
    greedy placement computed by hand, background included (D_n / d_n per dropped
    subnetwork on the sub-band, both directions for SISA)."""
    large, gain = random_channel(3, 1, 4, 2)
    index, dropped = lists_of(large, 1)
    sg = np.ascontiguousarray(sparse_gains(gain, index))
    a = np.array([[0, 1, 0, 1]])
    # SISA, one sweep: node 0 moves first; by hand from the lists
    g = sg[0]
    cost = np.zeros(2)
    for m in range(1, 4):
        k = a[0, m]
        w_in = g[0, 1, k] / g[0, 0, k] if index[0, 0, 1] == m else 0.0
        rows = [r for r in range(4) if index[0, r, 1] == 0 and r == m]
        w_out = g[m, 1, k] / g[m, 0, k] if rows else 0.0
        cost[k] += w_in + w_out
    for k in range(2):
        others = int((a[0, 1:] == k).sum())
        kin = int(index[0, 0, 1] >= 0 and a[0, index[0, 0, 1]] == k)
        kout = sum(1 for r in range(1, 4) if index[0, r, 1] == 0 and a[0, r] == k)
        cost[k] += (2 * others - kin - kout) * dropped[0, 0] / (2 * g[0, 0, k])
    got = a.copy()
    sisa_sparse_batch(sg, index, dropped, got, 1)
    assert got[0, 0] == int(np.argmin(cost)) and cost.min() < cost.max()
    # greedy: node 2 (K = 2: nodes 0, 1 on sub-bands 0, 1), then node 3
    out = np.zeros((1, 4), np.int64)
    greedy_sparse_batch(sg, index, dropped, 2, out)
    load = np.zeros(2)
    for k in range(2):
        load[k] = dropped[0, 2] / 2  # one of 0, 1 on each sub-band; d_2 = 2 dropped
    m = index[0, 2, 1]
    if m < 2:
        load[m] += g[2, 1, m] - dropped[0, 2] / 2  # the kept one replaces a dropped one
    assert out[0, 2] == int(np.argmin(load))


def test_sensing_on_the_lists_is_the_sparse_mediums_interference():
    large, gain = random_channel(5, 2, 20, 3)
    index, dropped = lists_of(large, 6)
    sg = sparse_gains(gain, index)
    p_k = np.random.default_rng(2).uniform(0, 1, (2, 20, 3)) * (
        np.random.default_rng(3).random((2, 20, 3)) < 0.5)
    out = np.empty((2, 20, 3))
    heard_sparse(sg, index, dropped, p_k, 1e-12, out)
    kept = np.zeros((2, 20, 20), bool)  # kept[e, m, n]
    for e in range(2):
        for n in range(20):
            kept[e, index[e, n, 1:], n] = True
    want = np.einsum("emk,emnk->enk", p_k, gain * kept[..., None]) \
        + p_k.mean(axis=1)[:, None, :] * dropped[..., None] + 1e-12
    np.testing.assert_allclose(out, want, rtol=1e-12)


def test_out_lists_are_the_transposed_graph():
    large, _ = random_channel(7, 3, 30, 1)
    index, _ = lists_of(large, 5)
    start, rx, slot = out_lists(index)
    for e in range(3):
        for n in range(30):
            got = [(int(rx[e, p]), int(slot[e, p])) for p in range(start[e, n], start[e, n + 1])]
            want = [(m, j) for m in range(30) for j in range(1, index.shape[2])
                    if index[e, m, j] == n]
            assert got == want


SCHEMES = ("sisa", "sequential_greedy", "colouring", "least_interfered", "control_aware",
           "sisa_cica", "random")


@pytest.mark.parametrize("scheme", SCHEMES)
def test_sub_band_schemes_on_the_sparse_medium_are_the_dense_ones_when_nothing_is_dropped(
        scheme):
    """The engine with the sparse medium of every link (k = N - 1, no background): the same
    sub-bands every TTI (traced), so the same deliveries and costs."""
    sc = load_scenario(SUB, overrides=["horizon_steps=120"])
    spec = sc.scheme(scheme)
    results = []
    for sparse in (False, True):
        sim = BatchSimulation(sc, make_scheme(spec.name, spec.kind, spec.params), 3, range(3),
                              trace=True)
        if sparse:
            index, dropped = lists_of(sim.setup.large_scale, sc.deployment.subnetworks - 1)
            sim.medium = SparseMedium(sparse_gains(sim.medium.gain, index), index, dropped,
                                      sim.medium.noise_mw, sim.medium.bandwidth_hz)
        results.append(sim.run())
    dense, sparse = results
    np.testing.assert_array_equal(sparse.trace.subbands, dense.trace.subbands)
    assert len(np.unique(dense.trace.subbands)) > 2  # sub-bands were chosen, not all of them
    np.testing.assert_array_equal(sparse.delivered, dense.delivered)
    np.testing.assert_allclose(sparse.mean_lqr, dense.mean_lqr, rtol=1e-9)


def grown(n: int, medium: str, *extra: str):
    """The sub-band scenario with n subnetworks at the paper's density (30 in 20 x 20 m)."""
    side = 20.0 * (n / 30) ** 0.5
    return load_scenario(SUB, overrides=[f"deployment.subnetworks={n}",
                                         f"deployment.area_m=[{side}, {side}]",
                                         "deployment.placement_attempts=1000000",
                                         f"radio.interference.medium={medium}", *extra])


@pytest.mark.parametrize("scheme", ["sisa", "sequential_greedy", "colouring",
                                    "least_interfered"])
def test_sub_band_schemes_within_their_monte_carlo_error_of_the_dense_medium(scheme):
    """N = 300, k = 64 (so 235 of 299 interferers dropped at every receiver): the per-episode
    mean SINR, delivered share and median cost agree with the dense medium's within 3 standard
    errors of the dense mean over 6 episodes of 200 steps (the approximation of the dropped
    links, docs/subbands.md#sparse)."""
    episodes = 6
    got = {}
    for medium in ("dense", "sparse"):
        sc = grown(300, medium, "horizon_steps=200", "radio.interference.neighbours=64")
        r = simulate(sc, scheme, episodes=episodes, seed=21, batch_size=episodes, jobs=1)
        got[medium] = np.stack([r.sinr_db_sum / np.maximum(r.tx_count, 1),
                                r.delivered.sum(1) / r.generated.sum(1),
                                np.median(r.mean_lqr, axis=1)])
    diff = got["sparse"].mean(1) - got["dense"].mean(1)
    se = np.sqrt(got["dense"].var(1, ddof=1) / episodes)
    assert np.all(np.abs(diff) <= 3 * se + 1e-12), (scheme, diff, se)
    assert np.all(np.abs(diff) > 0)  # the media differ: links were dropped


def test_what_still_needs_the_dense_medium_is_refused_in_one_line():
    sc = grown(60, "sparse", "horizon_steps=5")
    with pytest.raises(ScenarioError, match="schemes.sisa_mpr.*sparse"):
        simulate(sc, "sisa_mpr", episodes=1)
    r = simulate(sc, "sisa", episodes=1)  # the allocators run
    assert r.mean_lqr.shape == (1, 60)


def n30_grown(n: int, *extra: str):
    """The paper's single-band scenario with n subnetworks at its density, sparse medium."""
    side = 20.0 * (n / 30) ** 0.5
    return load_scenario(ROOT / "scenarios" / "n30.yaml", overrides=[
        f"deployment.subnetworks={n}", f"deployment.area_m=[{side}, {side}]",
        "deployment.placement_attempts=1000000", "radio.interference.medium=sparse", *extra])


def rl_drive(env, seed: int, steps: int, act) -> tuple[np.ndarray, list[np.ndarray]]:
    obs, _ = env.reset(seed=seed)
    rewards, seen = [], []
    for _ in range(steps):
        obs, r, *_ = env.step(act)
        rewards.append(r)
        seen.append(obs)
    return np.array(rewards), seen


def test_rl_on_the_sparse_medium_is_simulate_and_observes_its_interference():
    """N = 60, k = 16 (43 of 59 interferers dropped): 1 mW from every agent gives
    simulate(sc, "fixed")'s costs on the same sparse medium to 1e-9, and the heard
    interference plus noise of each observation is the sparse medium's, kept links plus
    pbar D_n, by hand from the trace's powers."""
    pytest.importorskip("gymnasium")
    from cosim.episodes import draw_setup
    from cosim.rl import SubnetworkVecEnv

    sc = n30_grown(60, "horizon_steps=150", "radio.interference.neighbours=16")
    env = SubnetworkVecEnv(sc, episodes=2, terminate_on_fall=False)
    rewards, seen = rl_drive(env, 4, 150, np.ones((120, 1)))
    res = simulate(sc, "fixed", episodes=2, seed=4, trace=True)
    np.testing.assert_allclose(-rewards.mean(axis=0), res.mean_lqr.ravel(), rtol=1e-9)
    setup = draw_setup(sc, 4, [0, 1])
    assert setup.index is not None and setup.dropped is not None and setup.dropped.min() > 0
    e = np.arange(2)[:, None, None]
    noise = env.parts.stepper.noise_mw
    for t in (0, 50, 148):
        p = np.nan_to_num(res.trace.power_mw[:, t])
        kept = np.where(setup.index[:, :, 1:] >= 0,
                        p[e, np.maximum(setup.index[:, :, 1:], 0)] * setup.gain[:, :, 1:], 0.0)
        heard = kept.sum(axis=2) + p.mean(axis=1, keepdims=True) * setup.dropped + noise
        np.testing.assert_allclose(seen[t].reshape(2, 60, -1)[..., 4], 10 * np.log10(heard),
                                   rtol=1e-12)


def test_rl_sub_bands_from_an_allocator_on_the_sparse_medium():
    """K = 3, N = 60, k = 16: SISA's sub-bands with the agents at 1 mW are simulate's sisa on
    the sparse medium; an allocator the sparse medium cannot run is refused in one line."""
    pytest.importorskip("gymnasium")
    from cosim.rl import SubnetworkVecEnv

    sc = grown(60, "sparse", "horizon_steps=120", "radio.interference.neighbours=16")
    env = SubnetworkVecEnv(sc, episodes=2, terminate_on_fall=False, subbands_from="sisa")
    rewards, _ = rl_drive(env, 6, 120, np.ones((120, 1)))
    want = simulate(sc, "sisa", episodes=2, seed=6).mean_lqr.ravel()
    np.testing.assert_allclose(-rewards.mean(axis=0), want, rtol=1e-9)
    every = simulate(sc, "fixed", episodes=2, seed=6).mean_lqr.ravel()
    assert np.abs(every - want).max() > 1e-3  # SISA's masks are not all sub-bands
    with pytest.raises(ValueError, match=r"subbands_from='sisa_mpr'.*power mpr.*sparse"):
        SubnetworkVecEnv(sc, episodes=1, terminate_on_fall=False, subbands_from="sisa_mpr")


def test_rl_restart_in_place_takes_the_new_episodes_neighbour_lists():
    pytest.importorskip("gymnasium")
    from cosim.episodes import draw_setup
    from cosim.rl import SubnetworkVecEnv

    sc = n30_grown(60, "horizon_steps=50", "radio.interference.neighbours=16")
    env = SubnetworkVecEnv(sc, episodes=2, terminate_on_fall=True)
    env.reset(seed=3)
    sim = env.parts.stepper.sim
    sim.restart(0, 7)
    want = draw_setup(sc, 3, [7])
    np.testing.assert_array_equal(sim.medium.index[0], want.index[0])
    np.testing.assert_array_equal(sim.medium.dropped[0], want.dropped[0])
    assert not np.array_equal(sim.medium.index[0], sim.medium.index[1])


def test_run_check_tells_which_schemes_will_run_on_the_sparse_medium(capsys):
    from cosim.cli import main

    flags = ["--set", "radio.interference.medium=sparse", "--set",
             "radio.interference.neighbours=16"]
    assert main(["run", str(SUB), "--check", *flags]) == 2  # sisa_mpr would be refused
    out = capsys.readouterr().out.splitlines()
    assert out[-2] == ("schemes that will run (11 of 12): no_interference, fixed, cica, "
                       "fixed_random, random, sequential_greedy, sisa, colouring, "
                       "least_interfered, sisa_cica, control_aware")
    assert out[-1].startswith("refused: sisa_mpr: ") and "schemes.sisa_mpr.power: power mpr" \
        in out[-1] and out[-1].endswith("set radio.interference.medium: dense")
    assert main(["run", str(SUB), "--check", "--schemes", "sisa,colouring", *flags]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == \
        "schemes that will run (2 of 2): sisa, colouring"
