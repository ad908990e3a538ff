"""Sub-bands: K = 1 is the single band bit for bit; the K co-channel medium by hand;
the allocators' properties (SISA, greedy, colouring); bad input in one line."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pandas as pd
import pytest

from cosim.allocators import (
    colouring,
    interference_graph,
    interference_weights,
    masks,
    sequential_greedy,
    sisa,
    sisa_trace,
)
from cosim.cli import main
from cosim.engine import simulate
from cosim.radio import noise_power_mw
from cosim.scenario import ScenarioError, load_scenario
from tests.conftest import N30, ROOT
from tests.montecarlo import disagreements
from tests.perturb import INPUTS, nudged

SUB = ["radio.subbands=3", "schemes.sisa.kind=subband", "schemes.sisa.allocator=sisa"]


SCHEMES_N30 = ("no_interference", "fixed", "rr5", "rr10", "cica", "mpr")


@pytest.fixture(scope="module")
def n30_one_subband():
    """The first 20 episodes of every Table II scheme at N = 30, ``radio.subbands: 1`` written
    out, with the committed results/n30 for those episodes: scheme -> (got, committed)."""
    sc = load_scenario(N30, ["radio.subbands=1"])
    committed = pd.read_csv(ROOT / "results" / "n30" / "mean_lqr.csv")
    out = {}
    for scheme in SCHEMES_N30:
        want = committed[(committed.scheme == scheme) & (committed.episode < 20)]
        want = want.sort_values(["episode", "plant"]).mean_lqr.to_numpy().reshape(20, -1)
        out[scheme] = (simulate(sc, scheme, episodes=20, seed=sc.seed).mean_lqr, want)
    return sc, out


def test_one_subband_is_the_single_band_bit_for_bit(n30_one_subband):
    """On one machine, ``radio.subbands: 1`` written out and the single band of the paper are
    the same run: every plant's mean LQR cost, exactly."""
    sc, runs = n30_one_subband
    single = load_scenario(N30)
    for scheme in ("rr5", "cica", "mpr"):
        got = simulate(single, scheme, episodes=20, seed=single.seed).mean_lqr
        np.testing.assert_array_equal(runs[scheme][0], got, err_msg=scheme)


def test_one_subband_gives_the_committed_table2_within_its_monte_carlo_error(n30_one_subband):
    """Across machines the committed results/n30 hold statistically (tests/montecarlo.py): on
    one with another BLAS kernel the per-plant costs of RR I=5 move by 2e-4 relative and CICA's
    by up to 60 % (the chaotic loop, docs/reproducibility.md), its fallen count and quantiles
    stay within their error. The check is not vacuous: RR I=10's run is rejected as the
    no-interference one, and fixed power's as MPR's."""
    sc, runs = n30_one_subband
    for scheme, (got, want) in runs.items():
        assert disagreements(got, want, sc.metrics.fallen_cost) == [], scheme
    assert disagreements(runs["rr10"][0], runs["no_interference"][1], sc.metrics.fallen_cost)
    assert disagreements(runs["fixed"][0], runs["mpr"][1], sc.metrics.fallen_cost)


@pytest.mark.parametrize("what", INPUTS)
def test_committed_table2_holds_with_inputs_nudged_by_a_kernel_difference(what):
    """The statistical check passes with the LQR gain, the channel gains or the initial states
    moved by 2e-11 (4x the measured kernel difference of the gain) for the two schemes whose
    per-plant costs a kernel difference moves (RR I=5 and CICA)."""
    sc = load_scenario(N30, ["radio.subbands=1"])
    committed = pd.read_csv(ROOT / "results" / "n30" / "mean_lqr.csv")
    for scheme in ("rr5", "cica"):
        want = committed[(committed.scheme == scheme) & (committed.episode < 20)]
        want = want.sort_values(["episode", "plant"]).mean_lqr.to_numpy().reshape(20, -1)
        with nudged(what, 2e-11):
            got = simulate(sc, scheme, episodes=20, seed=sc.seed).mean_lqr
        assert disagreements(got, want, sc.metrics.fallen_cost) == [], scheme


def _four_node_scenario():
    return load_scenario(N30, ["deployment.subnetworks=4", "deployment.area_m=[10, 10]",
                               "radio.subbands=2", "horizon_steps=1", "traffic.phase=zero",
                               "traffic.packet_bytes=100000", "plant.measurement_noise=0",
                               "schemes.sb.kind=subband", "schemes.sb.allocator=fixed_random"])


def test_two_subbands_sinr_and_bits_by_hand():
    """N = 4 on K = 2 sub-bands, one TTI, every buffer full with a packet too big to finish:
    the SINR of each plant and the bits it drained, computed here from the gains by hand."""
    sc = _four_node_scenario()
    res = simulate(sc, "sb", episodes=1, seed=3, trace=True)
    mask = int(res.trace.subbands[0, 0, 0])  # the engine's masks, then everything by hand
    masks_ = res.trace.subbands[0, 0].astype(int)
    assert set(masks_) <= {1, 2} and mask in (1, 2)
    from cosim.episodes import draw_setup

    g = draw_setup(sc, 3, [0]).gain[0]  # [m, n, k]
    b = sc.radio.bandwidth_hz / 2
    noise = noise_power_mw(b, sc.radio.noise_figure_db, sc.radio.temperature_k)
    p = 1.0  # fixed power 1 mW, one sub-band each: no split
    band = [int(math.log2(v)) for v in masks_]
    for n in range(4):
        k = band[n]
        interference = sum(p * g[m, n, k] for m in range(4) if m != n and band[m] == k)
        sinr = p * g[n, n, k] / (interference + noise)
        assert res.trace.sinr_db[0, 0, n] == pytest.approx(10 * math.log10(sinr), rel=1e-12)
        drained = b * math.log2(1 + sinr) * 1e-3
        left = 8 * 100000 - drained  # one packet of 100000 bytes was enqueued at t = 0
        assert res.trace.backlog[0, 0, n] == pytest.approx(left, rel=1e-12)


def test_a_split_power_and_two_subbands_by_hand():
    """Every plant on both sub-bands (the whole band as one shared channel): each sends
    P / 2 on each, the bits are the sum over the two, the SINR the mean of the two."""
    sc = _four_node_scenario()
    res = simulate(sc, "fixed", episodes=1, seed=3, trace=True)
    assert (res.trace.subbands[0, 0] == 3).all()
    from cosim.episodes import draw_setup

    g = draw_setup(sc, 3, [0]).gain[0]
    b = sc.radio.bandwidth_hz / 2
    noise = noise_power_mw(b, sc.radio.noise_figure_db, sc.radio.temperature_k)
    for n in range(4):
        sinrs = [0.5 * g[n, n, k] / (sum(0.5 * g[m, n, k] for m in range(4) if m != n) + noise)
                 for k in (0, 1)]
        drained = sum(b * math.log2(1 + s) * 1e-3 for s in sinrs)
        assert res.trace.backlog[0, 0, n] == pytest.approx(8e5 - drained, rel=1e-12)
        assert res.trace.sinr_db[0, 0, n] == pytest.approx(10 * math.log10(np.mean(sinrs)),
                                                           rel=1e-12)


def _gains(n: int, k: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    g = rng.exponential(1e-9, (n, n, k))
    for i in range(n):
        g[i, i] = rng.exponential(1e-6, k)
    return g


def test_sisa_total_weight_never_rises_and_ends_in_a_local_optimum():
    g = _gains(12, 3, 1)
    init = np.random.default_rng(2).integers(0, 3, 12)
    a, total = sisa_trace(g, init, sweeps=10)
    assert np.all(np.diff(total) <= 1e-18)
    w = interference_weights(g)
    for n in range(12):  # no single move lowers a node's cost
        cost = [sum(w[n, m, k] + w[m, n, k] for m in range(12) if m != n and a[m] == k)
                for k in range(3)]
        assert cost[a[n]] <= min(cost) + 1e-18
    np.testing.assert_array_equal(sisa(g, init, 10), a)  # deterministic


def test_sequential_greedy_five_nodes_by_hand():
    """K = 2: nodes 0, 1 take sub-bands 0, 1; node 2 the band with the least gain from those
    placed (g[0,2,0] = 5 vs g[1,2,1] = 1: band 1); node 3: band 0 gets g[0,3,0] = 1, band 1
    gets g[1,3,1] + g[2,3,1] = 2 + 2: band 0; node 4: band 0 gets 3 + 3, band 1 gets 1 + 1 +
    1: band 1."""
    g = np.zeros((5, 5, 2))
    g[0, 2, 0], g[1, 2, 1] = 5, 1
    g[0, 3, 0], g[1, 3, 1], g[2, 3, 1] = 1, 2, 2
    g[0, 4, 0], g[3, 4, 0], g[1, 4, 1], g[2, 4, 1] = 3, 3, 1, 1
    g[2, 4, 0] = 100  # node 2 is on band 1: its band-0 gain does not count
    for i in range(5):
        g[i, i] = 1.0
    np.testing.assert_array_equal(sequential_greedy(g, 2), [0, 1, 1, 0, 1])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_colouring_is_proper_when_there_are_enough_subbands(seed):
    g = _gains(10, 4, seed)
    graph = interference_graph(g, 4)
    needed = max(nx.coloring.greedy_color(graph, strategy="connected_sequential_bfs",
                                          interchange=True).values()) + 1
    a = colouring(g, 4, np.random.default_rng(seed))
    assert needed <= 4
    assert all(a[u] != a[v] for u, v in graph.edges)


@pytest.mark.parametrize("allocator", ["sisa", "colouring"])
def test_with_as_many_subbands_as_subnetworks_nobody_shares(allocator):
    """K >= N: SISA and colouring give every subnetwork its own sub-band, so every SINR is
    the noise-limited SINR p g_nn / (k T (B / K) F)."""
    sc = load_scenario(N30, ["deployment.subnetworks=4", "radio.subbands=4", "horizon_steps=3",
                             "schemes.a.kind=subband", f"schemes.a.allocator={allocator}",
                             "schemes.a.update_ms=1"])
    res = simulate(sc, "a", episodes=2, seed=5, trace=True)
    from cosim.episodes import draw_setup

    g = draw_setup(sc, 5, [0, 1]).gain
    noise = noise_power_mw(sc.radio.subband_hz, sc.radio.noise_figure_db,
                           sc.radio.temperature_k)
    for e in range(2):
        for t in range(3):
            used = res.trace.subbands[e, t]
            sent = used > 0
            assert len(set(used[sent])) == sent.sum()  # all different
            for n in np.flatnonzero(sent):
                k = int(math.log2(used[n]))
                want = 10 * math.log10(1.0 * g[e, n, n, k] / noise)
                assert res.trace.sinr_db[e, t, n] == pytest.approx(want, rel=1e-12)


def test_masks_are_bits():
    np.testing.assert_array_equal(masks([0, 2, 1]), [1, 4, 2])


@pytest.mark.parametrize("override, key", [
    ("radio.subbands=0", "radio.subbands"),
    ("radio.subbands=65", "radio.subbands"),
    ("schemes.sisa.allocator=best", "schemes.sisa.allocator"),
    ("schemes.sisa.power=mpr2", "schemes.sisa.power"),
    ("schemes.sisa.update_ms=0", "schemes.sisa.update_ms"),
    ("schemes.sisa.s3=50", "schemes.sisa.s3"),
])
def test_bad_subband_input_is_one_line_naming_the_key(override, key, capsys):
    with pytest.raises(ScenarioError) as err:
        load_scenario(N30, [*SUB, override])
    assert err.value.key == key
    assert main(["run", str(N30), "--set", SUB[0], "--set", SUB[1], "--set", SUB[2],
                 "--set", override, "--episodes", "1"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and key in lines[0]


def test_control_aware_policy_is_tuned_in_the_authors_nested_space(tmp_path):
    """``cosim tune --scheme control_aware``: four parameters through the same study code,
    each trial inside the authors' space (k in (0, 1], eta0 in [0, 50], S2 in [eta0, 100],
    S3 in [S2, 150]), the chosen policy written with its four values."""
    import yaml

    from cosim.policy import ControlAwarePolicy, policy_for
    from tests.test_tune import _complete, _study

    sc = load_scenario(ROOT / "scenarios" / "subbands-n30.yaml")
    assert policy_for("subband", sc.scheme("control_aware").params) is ControlAwarePolicy
    assert main(["tune", str(ROOT / "scenarios" / "subbands-n30.yaml"), "--scheme",
                 "control_aware", "--trials", "4", "--episodes", "1", "--startup-trials", "4",
                 "--set", "deployment.subnetworks=6", "--set", "horizon_steps=60",
                 "--validation-episodes", "1", "--out", str(tmp_path), "--jobs", "1",
                 "--no-progress"]) == 0
    trials = _complete(_study(tmp_path))
    assert len(trials) == 4
    for t in trials:
        p = t.params
        assert 0 <= p["k"] <= 1 and 0 <= p["eta0"] <= 50
        assert p["eta0"] <= p["s2"] <= 100 and p["s2"] <= p["s3"] <= 150
    chosen = yaml.safe_load((tmp_path / "chosen.yaml").read_text())
    assert chosen["kind"] == "control_aware" and chosen["paper"] is None
    ControlAwarePolicy.of(chosen)  # the four values, valid


def test_ties_go_to_the_lowest_subband():
    """With no cross gain every sub-band costs nothing: SISA moves everyone to sub-band 0;
    sequential greedy places the first K on 0..K-1 and the rest on 0."""
    g = np.zeros((5, 5, 3))
    for i in range(5):
        g[i, i] = 1.0
    np.testing.assert_array_equal(sisa(g, np.array([2, 1, 2, 0, 1]), 1), [0] * 5)
    np.testing.assert_array_equal(sequential_greedy(g, 3), [0, 1, 2, 0, 0])


def test_schemes_that_do_not_fit_the_radio_are_refused_before_any_work(tmp_path, capsys):
    """kind: mpr works on one band: with K > 1 it is refused in one line (pointing to
    power: mpr) before anything is simulated; a sub-band scheme with K = 1 likewise; MPR
    power with control-aware switching (several sub-bands per plant) too."""
    out = tmp_path / "r"
    assert main(["run", str(N30), "--set", "radio.subbands=3", "--schemes", "fixed,mpr",
                 "--episodes", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "schemes.mpr" in err and "radio.subbands: 1" in err
    assert "power: mpr" in err
    assert not out.exists()
    path = ROOT / "scenarios" / "subbands-n30.yaml"
    assert main(["run", str(path), "--set", "radio.subbands=1", "--schemes", "sisa",
                 "--episodes", "1", "--out", str(out)]) == 2
    assert "needs radio.subbands >= 2" in capsys.readouterr().err
    assert main(["run", str(path), "--set", "schemes.control_aware.power=mpr", "--schemes",
                 "control_aware", "--episodes", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "schemes.control_aware.power" in err
    assert not out.exists()


@pytest.mark.parametrize("allocator", ["random", "sisa", "colouring", "least_interfered",
                                       "control_aware"])
def test_subband_episodes_do_not_depend_on_the_batch(allocator):
    """Each episode's allocator draws come from its own ALLOCATION stream and every
    allocator works per episode: the same numbers in one batch of 3 or three batches of 1."""
    sc = load_scenario(N30, ["deployment.subnetworks=6", "horizon_steps=60", "radio.subbands=3",
                             "schemes.a.kind=subband", f"schemes.a.allocator={allocator}",
                             "schemes.a.update_ms=7"])
    together = simulate(sc, "a", episodes=3, seed=4, batch_size=3, trace=True)
    alone = simulate(sc, "a", episodes=3, seed=4, batch_size=1, trace=True)
    np.testing.assert_array_equal(together.mean_lqr, alone.mean_lqr)
    np.testing.assert_array_equal(together.trace.subbands, alone.trace.subbands)


def test_compiled_colouring_is_networkx_bit_for_bit():
    """colouring_batch against networkx's greedy_color(connected_sequential_bfs,
    interchange=True) on the same graphs: random gains, N = 2..50, K = 2..6, connected and
    disconnected graphs (where networkx's arbitrary start of each component matters), and a
    proper colouring whenever it fits in K colours."""
    import networkx as nx

    from cosim.allocators import colouring_batch, interference_graph

    rng = np.random.default_rng(3)
    disconnected = 0
    for _ in range(150):
        n, k = int(rng.integers(2, 51)), int(rng.integers(2, 7))
        g = rng.exponential(1.0, (2, n, n, k)) * np.exp(rng.normal(0, 2, (2, n, n, 1)))
        got = colouring_batch(g, k)
        for e in range(2):
            graph = interference_graph(g[e], k)
            want = nx.coloring.greedy_color(graph, strategy="connected_sequential_bfs",
                                            interchange=True)
            np.testing.assert_array_equal(got[e], [want[i] for i in range(n)])
            assert all(got[e, a] != got[e, b] for a, b in graph.edges())
            disconnected += not nx.is_connected(graph)
    assert disconnected >= 10


def test_colouring_scheme_folds_like_the_networkx_reference():
    """The scheme's compiled colouring gives the assignments of colouring() (networkx, with
    the same ALLOCATION draws folding colours >= K) for every episode of a batch."""
    from cosim.allocators import colouring
    from cosim.rng import Stream, generator

    sc = load_scenario(N30, ["deployment.subnetworks=12", "horizon_steps=1", "radio.subbands=2",
                             "schemes.c.kind=subband", "schemes.c.allocator=colouring",
                             "schemes.c.update_ms=1"])
    res = simulate(sc, "c", episodes=4, seed=9, trace=True)
    setup = __import__("cosim.episodes", fromlist=["draw_setup"]).draw_setup(sc, 9, range(4))
    for e in range(4):
        want = colouring(setup.gain[e], 2, generator(9, e, Stream.ALLOCATION))
        tx = res.trace.subbands[e, 0] > 0
        np.testing.assert_array_equal(res.trace.subbands[e, 0][tx], (1 << want)[tx])
