"""The sub-band allocators on the sparse medium's neighbour graph (cosim/kernels/subband_sparse.py):
the dense allocations exactly when nothing is dropped (k + 1 >= N), Table II metrics within their
Monte Carlo error of the dense medium's at N = 300 with dropped links, and the refusals."""

from __future__ import annotations

import importlib.util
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
from tests.conftest import per_episode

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


def test_sisa_and_greedy_weigh_the_dropped_links_as_the_background_by_hand():
    """N = 3, K = 2, one kept slot per receiver, built by hand so that the dropped links
    decide. SISA moving node 0 (node 1 on sub-band 1 kept both ways with weights 0.3 + 0.3,
    node 2 on sub-band 0 dropped at 0 with D_0 = 0.5, d_0 = 1): cost = [2 x 0.5 / 1, 0.6], so
    node 0 joins node 1 on sub-band 1 (without the background, or with one direction only,
    it would take sub-band 0). Greedy placing node 2 (nodes 0, 1 on sub-bands 0, 1; node 0
    kept at gain 1, node 1 dropped with D_2 = 3): load = [1, 3], sub-band 0."""
    index = np.array([[[0, 1], [1, 0], [2, 1]]])  # 0 keeps 1, 1 keeps 0, 2 keeps 1
    gain = np.zeros((1, 3, 2, 2))
    gain[0, :, 0, :] = 1.0  # the own links
    gain[0, 0, 1, :] = 0.3  # 1 -> 0
    gain[0, 1, 1, :] = 0.3  # 0 -> 1
    gain[0, 2, 1, :] = 0.3  # 1 -> 2
    dropped = np.array([[0.5, 0.0, 3.0]])
    a = np.array([[0, 1, 0]])
    sisa_sparse_batch(gain, index, dropped, a, 1)
    assert a[0, 0] == 1
    gain[0, 0, 1, :] = 0.26  # cost [1.0, 0.56]; with D_0 counted once: [0.5, 0.56]
    a = np.array([[0, 1, 0]])
    sisa_sparse_batch(gain, index, dropped, a, 1)
    assert a[0, 0] == 1
    dropped[0, 0] = 0.2  # cost [0.4, 0.56]: now sub-band 0
    a = np.array([[0, 1, 0]])
    sisa_sparse_batch(gain, index, dropped, a, 1)
    assert a[0, 0] == 0
    # N = 4: node 1 (sub-band 1) kept both ways, nodes 2 (sub-band 1) and 3 (sub-band 0)
    # dropped at 0, D_0 = 1.5, d_0 = 2: cost = [2 x 1 x 0.75, 0.56 + (2 x 2 - 1 - 1) x 0.75]
    four = np.array([[[0, 1], [1, 0], [2, 1], [3, 1]]])
    g4 = np.zeros((1, 4, 2, 2))
    g4[0, :, 0, :] = 1.0
    g4[0, 0, 1, :], g4[0, 1:, 1, :] = 0.26, 0.3
    a = np.array([[1, 1, 1, 0]])
    sisa_sparse_batch(g4, four, np.array([[1.5, 0.0, 0.0, 0.0]]), a, 1)
    assert a[0, 0] == 0  # [1.5, 2.06] (each dropped subnetwork counted once: [0.75, 0.56])
    index[0, 2, 1] = 0  # greedy: 2 keeps 0 at gain 1, 1 dropped at 2 (D_2 = 3)
    gain[0, 2, 1, :] = 1.0
    out = np.zeros((1, 3), np.int64)
    greedy_sparse_batch(gain, index, dropped, 2, out)
    assert out.tolist() == [[0, 1, 0]]
    dropped[0, 2] = 0.9  # load [1, 0.9]: now sub-band 1
    greedy_sparse_batch(gain, index, dropped, 2, out)
    assert out.tolist() == [[0, 1, 1]]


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
        got[medium] = per_episode(r, ("sinr_db", "delivered", "median_cost"))
    diff = got["sparse"].mean(1) - got["dense"].mean(1)
    se = np.sqrt(got["dense"].var(1, ddof=1) / episodes)
    assert np.all(np.abs(diff) <= 3 * se + 1e-12), (scheme, diff, se)
    assert np.all(np.abs(diff) > 0)  # the media differ: links were dropped


def test_plugin_allocators_are_refused_on_the_sparse_medium_in_one_line():
    pytest.importorskip("mylab")
    sc = grown(60, "sparse", "horizon_steps=5",
               "schemes.plug={kind: subband, allocator: sinr_switch, power: fixed}")
    with pytest.raises(ScenarioError, match=r"schemes.plug.allocator: the plugin allocator "
                       r"'sinr_switch' may read the whole gain matrix.*medium: dense"):
        simulate(sc, "plug", episodes=1)
    r = simulate(sc, "sisa", episodes=1)  # the built-in allocators run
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
    plug = grown(60, "sparse", "horizon_steps=120",
                 "schemes.plug={kind: subband, allocator: sinr_switch, power: fixed}")
    if importlib.util.find_spec("mylab") is not None:
        with pytest.raises(ValueError, match=r"subbands_from='plug'.*plugin allocator.*sparse"):
            SubnetworkVecEnv(plug, episodes=1, terminate_on_fall=False, subbands_from="plug")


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
    assert main(["run", str(SUB), "--check", *flags]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == (
        "schemes that will run (12 of 12): no_interference, fixed, cica, fixed_random, random, "
        "sequential_greedy, sisa, colouring, least_interfered, sisa_cica, sisa_mpr, "
        "control_aware")
    pytest.importorskip("mylab")
    plug = ["--set", "schemes.plug={kind: subband, allocator: sinr_switch, power: fixed}"]
    assert main(["run", str(SUB), "--check", "--schemes", "sisa,plug", *flags, *plug]) == 2
    out = capsys.readouterr().out.splitlines()
    assert out[-2] == "schemes that will run (1 of 2): sisa"
    assert out[-1].startswith("refused: plug: ") and "schemes.plug.allocator: the plugin " \
        "allocator 'sinr_switch'" in out[-1] and out[-1].endswith("medium: dense")


@pytest.mark.parametrize("path,scheme", [(ROOT / "scenarios" / "n30.yaml", "mpr"),
                                         (SUB, "sisa_mpr")])
def test_mpr_on_the_whole_neighbourhood_is_the_dense_mpr(path, scheme):
    """Nothing dropped and one neighbourhood of all N (neighbourhood >= N): MPR on the sparse
    medium solves the dense problem, so (without the dense cache, which the sparse MPR does
    not keep) the same powers every TTI, bit for bit; with sub-bands the same per sub-band."""
    sc = load_scenario(path, overrides=["horizon_steps=100", f"schemes.{scheme}.cache=false"]
                       if scheme == "mpr" else ["horizon_steps=100"])
    spec = sc.scheme(scheme)
    results, stats = [], []
    for sparse in (False, True):
        obj = make_scheme(spec.name, spec.kind, spec.params)
        sim = BatchSimulation(sc, obj, 3, range(3), trace=True)
        if sparse:
            index, dropped = lists_of(sim.setup.large_scale, sc.deployment.subnetworks - 1)
            sim.medium = SparseMedium(sparse_gains(sim.medium.gain, index)
                                      if sim.medium.gain.ndim == 4 else
                                      sparse_gains(sim.medium.gain[..., None], index)[..., 0],
                                      index, dropped, sim.medium.noise_mw,
                                      sim.medium.bandwidth_hz)
        results.append(sim.run())
        stats.append(obj.stats())
    dense, sparse = results
    assert stats[1]["solves"] > 0 and stats[1]["fallbacks"] == 0
    if scheme == "mpr":  # the same problems from the same warm starts: the same bits
        np.testing.assert_array_equal(sparse.trace.power_mw, dense.trace.power_mw)
        assert stats[0]["solves"] == stats[1]["solves"]
    else:  # the dense sub-band MPR caches its optima: equal to the solver's tolerance
        np.testing.assert_allclose(sparse.trace.power_mw, dense.trace.power_mw, rtol=1e-5)
    p = dense.trace.power_mw[np.isfinite(dense.trace.power_mw) & (dense.trace.power_mw > 0)]
    assert p.min() < 0.5 * p.max()  # MPR's powers, not all at Pmax
    np.testing.assert_allclose(sparse.mean_lqr, dense.mean_lqr, rtol=1e-6)


def test_mpr_neighbourhoods_cover_every_subnetwork_once_in_bounded_groups():
    from cosim.schemes.mpr_kernel import neighbourhoods

    large, gain = random_channel(9, 3, 100, 1)
    index, _ = lists_of(large, 12)
    sg = np.ascontiguousarray(sparse_gains(gain, index)[..., 0])
    members, bounds, count = neighbourhoods(sg, index, 16)
    for e in range(3):
        groups = [members[e, bounds[e, c]:bounds[e, c + 1]] for c in range(count[e])]
        assert sorted(np.concatenate(groups).tolist()) == list(range(100))
        assert max(len(g) for g in groups) == 16 and count[e] >= 7
        assert all(np.all(np.diff(g) > 0) for g in groups)
        assert groups[0][0] == 0  # the first grows from subnetwork 0 through its kept links
        assert set(groups[0]) & set(index[e, 0, 1:].tolist())
    one = neighbourhoods(sg, index, 100)[2]
    assert (one <= 3).all()  # large groups: few


def log_rate_objective(q: np.ndarray, gain: np.ndarray, noise: float) -> np.ndarray:
    """MPR's objective sum_n log ln(1 + SINR_n) of every episode, all sensors on, the dense
    gains gain[e, m, n]."""
    p = np.exp(q)
    direct = np.diagonal(gain, axis1=1, axis2=2)
    heard = np.einsum("em,emn->en", p, gain) - p * direct + noise
    return np.log(np.log1p(p * direct / heard)).sum(axis=1)


def test_priced_neighbourhoods_reach_the_global_mpr_optimum():
    """N = 40, every link kept, neighbourhoods of 8: repeated from its own result (as the
    TTIs repeat it), MPR within the neighbourhoods with the outside interference priced
    (Huang, Berry and Honig 2006) reaches the optimum of the one problem of all 40 to 1 % of
    what MPR gains over Pmax; one pass from Pmax gets well short of it."""
    from cosim.schemes.mpr_kernel import neighbourhoods, solve_neighbourhoods

    n, noise = 40, 1e-9
    large, gain = random_channel(11, 2, n, 1)
    gain *= 1e3
    index, dropped = lists_of(large, n - 1)
    sg = np.ascontiguousarray(sparse_gains(gain, index)[..., 0])
    outs = out_lists(index)
    on = np.ones((2, n), bool)
    rules = (np.log(1e-4), 0.0, 1e-9, 50, 1e-4, 30, 1e-9)
    q_star = solve_neighbourhoods(sg, index, dropped, on, np.zeros((2, n)),
                                  neighbourhoods(sg, index, n), outs, noise, rules)[0]
    hood = neighbourhoods(sg, index, 8)
    assert (hood[2] == 5).all()
    q = np.zeros((2, n))
    for it in range(60):
        q = solve_neighbourhoods(sg, index, dropped, on, q, hood, outs, noise, rules)[0]
        if it == 0:
            first = log_rate_objective(q, gain[..., 0], noise)
    best = log_rate_objective(q_star, gain[..., 0], noise)
    gained = best - log_rate_objective(np.zeros((2, n)), gain[..., 0], noise)
    assert np.all(gained > 1.0)
    assert np.all(best - log_rate_objective(q, gain[..., 0], noise) <= 0.01 * gained)
    assert np.all(best - first > 0.1 * gained)


def test_sparse_mpr_within_its_monte_carlo_error_of_the_dense_mpr():
    """N = 120, k = 24 (95 of 119 interferers dropped), two neighbourhoods of 64 at most: the
    mean SINR, delivered share and median cost within 3 standard errors of the dense MPR's
    (6 episodes x 120 steps), and above fixed power's mean delivered share on the same
    episodes."""
    # 120 steps (was 200): the tolerance is 3 standard errors of these very episodes, so it
    # follows the shorter episodes; more than two neighbourhoods solved per TTI on average
    # (6 x 120 x 2 = 1440; measured 1560, 2600 at 200 steps)
    episodes = 6
    got = {}
    for medium, scheme in (("dense", "mpr"), ("sparse", "mpr"), ("sparse", "fixed")):
        sc = n30_grown(120, "horizon_steps=120", "radio.interference.neighbours=24",
                       f"radio.interference.medium={medium}")
        r = simulate(sc, scheme, episodes=episodes, seed=21, batch_size=episodes, jobs=1)
        got[medium, scheme] = per_episode(r, ("sinr_db", "delivered", "median_cost"))
        if medium == "sparse" and scheme == "mpr":
            assert r.summary()["stat_fallbacks"] == 0 and r.summary()["stat_solves"] > 6 * 120 * 2
    dense, sparse = got["dense", "mpr"], got["sparse", "mpr"]
    diff = sparse.mean(1) - dense.mean(1)
    se = np.sqrt(dense.var(1, ddof=1) / episodes)
    assert np.all(np.abs(diff) <= 3 * se), (diff, se)
    assert sparse[1].mean() > got["sparse", "fixed"][1].mean() + 0.005  # MPR delivers more


def test_the_views_sub_band_sinr_on_the_sparse_medium():
    """SlotView.sinr_db_subbands's sparse form: the kept links plus pbar_k D_n by hand, and the
    dense form when nothing is dropped."""
    from cosim.schemes.base import sparse_subband_sinr_db, subband_sinr_db

    rng = np.random.default_rng(4)
    large, gain = random_channel(12, 2, 20, 3)
    power = rng.uniform(0.1, 1.0, (2, 20))
    mask = rng.integers(1, 8, (2, 20))
    tx = rng.random((2, 20)) < 0.7
    index, dropped = lists_of(large, 19)
    whole = sparse_subband_sinr_db(sparse_gains(gain, index), index, dropped, power, mask, tx,
                                   1e-10)
    np.testing.assert_allclose(whole, subband_sinr_db(gain, power, mask, tx, 1e-10),
                               rtol=1e-12)
    index, dropped = lists_of(large, 5)
    got = sparse_subband_sinr_db(sparse_gains(gain, index), index, dropped, power, mask, tx,
                                 1e-10)
    on = ((mask[..., None] >> np.arange(3)) & 1).astype(bool) & tx[..., None]
    p_k = np.where(on, (power / np.maximum(on.sum(-1), 1))[..., None], 0.0)
    kept = np.zeros((2, 20, 20), bool)
    for e in range(2):
        for n in range(20):
            kept[e, index[e, n, 1:], n] = True
    heard = np.einsum("emk,emnk->enk", p_k, gain * kept[..., None]) \
        + p_k.mean(axis=1)[:, None, :] * dropped[..., None] + 1e-10
    signal = p_k * np.diagonal(gain, axis1=1, axis2=2).transpose(0, 2, 1)
    np.testing.assert_allclose(got[on], 10 * np.log10(signal[on] / heard[on]), rtol=1e-12)
    assert np.isnan(got[~on]).all() and np.abs(got[on] - whole[on]).max() > 0.01


def test_the_walks_follow_refreshed_lists():
    """A moving hall refreshes the neighbour lists in place (cosim/moving_lists.py): the
    scheme's walks of the lists are made again when the lists change, not before."""
    from cosim.kernels.subband_sparse import sisa_graph

    large, gain = random_channel(13, 1, 30, 3)
    index, dropped = lists_of(large, 6)
    medium = SparseMedium(sparse_gains(gain, index), index, dropped, 1e-10, 1e6)
    sc = load_scenario(SUB)
    spec = sc.scheme("sisa")
    scheme = make_scheme(spec.name, spec.kind, spec.params)
    scheme.start_batch(medium)
    first = scheme._graph(medium, "sisa")
    assert scheme._graph(medium, "sisa") is first  # the same lists: made once
    medium.index[0, 3, 1:] = medium.index[0, 3, 1:][::-1].copy()
    medium.index[0, 3, 1] = -1  # receiver 3 drops its first slot's interferer
    again = scheme._graph(medium, "sisa")
    assert again is not first
    want = sisa_graph(medium.index)
    used = want[0][0, -1]  # the entries past ptr[e, N] are not written
    np.testing.assert_array_equal(again[0], want[0])
    np.testing.assert_array_equal(again[4], want[4])
    for got, w in zip(again[1:4], want[1:4], strict=True):
        np.testing.assert_array_equal(got[:, :used], w[:, :used])
    assert again[4][0, 3] == first[4][0, 3] - 1
