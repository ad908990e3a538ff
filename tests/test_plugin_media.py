"""Plugins on the sparse radio medium: a scheme, allocator or power declares the media it runs
on (``MEDIA``, dense only by default). The example plugin's sub-band allocator and power
policy (examples/cosim-mylab, installed as a real distribution) declare both and give the
dense medium's Table II numbers exactly when nothing is dropped; a plugin that declares
nothing is refused on the sparse medium in one line, so one that reads the gain as the dense
[E, M, N] matrix cannot misread the neighbour lists; the contract's helpers against sums by
hand."""

from __future__ import annotations

import json
import math
from importlib import metadata
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from cosim import Allocation, Scheme, load_scenario, simulate
from cosim.cli import main
from cosim.engine import BatchSimulation
from cosim.medium import RadioMedium
from cosim.neighbours import from_dense
from cosim.registry import BUILTINS, media
from cosim.results import merge
from cosim.scenario import ScenarioError
from cosim.schemes import make_scheme
from cosim.sparse_medium import SparseMedium, interferer_gain
from tests.conftest import N30, ROOT

SUB = ROOT / "scenarios" / "subbands-n30.yaml"
FL = "schemes.fl={kind: subband, allocator: full_load, power: age, full_at_ms: 4, every_ms: 5}"
EVERY_LINK = ["radio.interference.cutoff_db=-200", "radio.interference.neighbours=128"]


@pytest.fixture(scope="module")
def mylab():
    """The example plugin, installed as a distribution (as tests/test_plugins.py has it)."""
    try:
        metadata.distribution("cosim-mylab")
    except metadata.PackageNotFoundError:
        pytest.skip("examples/cosim-mylab is not installed (pip install -e examples/cosim-mylab)")


def sparse_twin(sim: BatchSimulation) -> None:
    """Put the sparse medium of every link (k = N - 1, no cut-off, nothing dropped) in place
    of ``sim``'s dense one: the same faded gains, laid out as [e, n, slot, k]."""
    dense = sim.medium
    lists = [from_dense(g, dense.gain.shape[1] - 1, 0.0) for g in sim.setup.large_scale]
    index = np.stack([nb.index for nb in lists])
    dropped = np.stack([nb.dropped for nb in lists])
    e = np.arange(index.shape[0])[:, None, None]
    n = np.arange(index.shape[1])[None, :, None]
    gain = np.where((index >= 0)[..., None], dense.gain[e, np.maximum(index, 0), n], 0.0)
    sim.medium = SparseMedium(np.ascontiguousarray(gain), index, dropped, dense.noise_mw,
                              dense.bandwidth_hz)


def full_load_masks_by_hand(gain: np.ndarray, noise_mw: float, p_max_mw: float) -> np.ndarray:
    """k_n = argmax_k g_nn,k / (sum_{m != n} g_mn,k + sigma^2 / Pmax), link by link (paper
    eq. (5) with every sensor at Pmax), as bit masks, from the dense gain [E, M, N, K]."""
    e_n, n_n, k_n = gain.shape[0], gain.shape[1], gain.shape[3]
    out = np.zeros((e_n, n_n), dtype=np.int64)
    for e in range(e_n):
        for n in range(n_n):
            best, pick = -1.0, 0
            for k in range(k_n):
                heard = sum(gain[e, m, n, k] for m in range(n_n) if m != n)
                sinr = gain[e, n, n, k] / (heard + noise_mw / p_max_mw)
                if sinr > best:
                    best, pick = sinr, k
            out[e, n] = 1 << pick
    return out


def table_ii(result) -> dict:
    row = result.summary()
    return {k: v for k, v in row.items() if k not in ("elapsed_s", "plant_steps_per_s")}


def assert_same_rows(got: dict, want: dict) -> None:
    """Every number the same, the mean SINR to rounding: the sparse kernels sum a receiver's
    interference in its list's order, the dense ones transmitter by transmitter."""
    assert got.keys() == want.keys()
    for key in want:
        if key == "mean_sinr_db":
            assert got[key] == pytest.approx(want[key], rel=1e-12, abs=0), key
        else:
            assert got[key] == want[key] or (got[key] != got[key] and want[key] != want[key]), key


def test_sparse_capable_plugins_give_the_dense_numbers_when_nothing_is_dropped(mylab):
    """K = 3, N = 30, Rayleigh fading: the full-load allocator and the age power (both
    declaring the sparse medium) on the sparse medium of every link choose the dense medium's
    sub-bands at every TTI, the ones computed by hand, and give its Table II row (every cost,
    delivery and fall the same; the mean SINR to rounding)."""
    sc = load_scenario(SUB, overrides=["horizon_steps=200", FL])
    spec = sc.scheme("fl")
    rows, bands = {}, {}
    for sparse in (False, True):
        sim = BatchSimulation(sc, make_scheme(spec.name, spec.kind, spec.params), 3, range(3),
                              trace=True)
        if sparse:
            sparse_twin(sim)
        else:
            want = full_load_masks_by_hand(sim.medium.gain, sim.medium.noise_mw, 1.0)
        res = merge(spec.name, spec.kind, [sim.run()], sc, 1.0)
        rows[sparse], bands[sparse] = table_ii(res), res.trace.subbands
    assert not sim.medium.dropped.any()
    np.testing.assert_array_equal(bands[True], bands[False])
    sent = bands[False] > 0
    np.testing.assert_array_equal(bands[False], np.where(sent, want[:, None, :], 0))
    assert len(np.unique(bands[False][sent])) == 3  # the channel chose, not a default
    assert_same_rows(rows[True], rows[False])
    assert 0 < rows[False]["mean_sinr_db"] and rows[False]["delivered_share"] > 0.9


def _rows(out: Path) -> dict[str, dict]:
    return {r["scheme"]: {k: v for k, v in r.items() if k not in ("elapsed_s",
                                                                   "plant_steps_per_s")}
            for r in json.loads((out / "summary.json").read_text())["schemes"]}


def test_the_same_rows_on_both_media_in_run(mylab, tmp_path):
    """`cosim run` on the sparse and the dense medium, the same seed, nothing dropped (k +
    1 >= N, no cut-off) and no fading (the sparse medium draws its Rayleigh gains link by
    kept link, not the dense channel's draws): the plugin scheme, the plugin allocator and
    power, and a plugin reading ``medium.direct`` give the same summary rows on both."""
    sets = ["--set", FL, "--set", "schemes.direct.kind=tests.plugins.media:DirectReader",
            "--set", "schemes.np.kind=numpy_cica", "--set", "horizon_steps=300",
            "--set", "channel.fading=none", *[a for s in EVERY_LINK for a in ("--set", s)]]
    rows = {}
    for medium in ("dense", "sparse"):
        out = tmp_path / medium
        assert main(["run", str(SUB), "--episodes", "2", "--schemes", "fl,direct,np,cica",
                     "--out", str(out), "--no-progress", *sets,
                     "--set", f"radio.interference.medium={medium}"]) == 0
        rows[medium] = _rows(out)
    assert rows["sparse"].keys() == rows["dense"].keys()
    for name in rows["dense"]:
        assert_same_rows(rows["sparse"][name], rows["dense"][name])
    assert rows["dense"]["np"]["p99_mean_lqr"] == rows["dense"]["cica"]["p99_mean_lqr"]
    assert rows["dense"]["fl"]["mean_sinr_db"] != rows["dense"]["cica"]["mean_sinr_db"]


REFUSED = [
    ("schemes.mine.kind=tests.plugins.media:DiagReader", "schemes.mine.kind",
     "the plugin scheme 'DiagReader' may read the whole gain matrix"),
    ("schemes.mine={kind: subband, allocator: sinr_switch, power: age}",
     "schemes.mine.allocator", "the plugin allocator 'sinr_switch' may read the whole gain"),
    ("schemes.mine={kind: subband, allocator: full_load, power: tests.plugins.media:HalfPower}",
     "schemes.mine.power", "the plugin power 'tests.plugins.media:HalfPower' may read"),
]


@pytest.mark.parametrize("plugin,key,words", REFUSED)
def test_a_plugin_without_the_sparse_medium_is_refused_in_one_line(mylab, tmp_path, capsys,
                                                                   plugin, key, words):
    """Exit 2, one line naming the key, nothing written; the same scheme runs on the dense
    medium, and `--check` lists it among those that will run there."""
    sets = ["--set", plugin, "--set", "horizon_steps=20", "--set", "radio.subbands=3"]
    out = tmp_path / "run"
    assert main(["run", str(N30), "--episodes", "1", "--schemes", "mine", "--out", str(out),
                 "--no-progress", *sets, "--set", "radio.interference.medium=sparse"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert f"n30.yaml: {key}: {words}" in err and "MEDIA = ('dense',)" in err, err
    assert "set radio.interference.medium: dense" in err and not out.exists()
    assert main(["run", str(N30), "--episodes", "1", "--schemes", "mine", "--check",
                 *sets]) == 0
    assert "schemes that will run (1 of 1): mine" in capsys.readouterr().out


def test_check_lists_the_plugins_that_run_on_the_sparse_medium(mylab, capsys):
    assert main(["run", str(SUB), "--check", "--schemes", "fl,np,diag,sisa",
                 "--set", FL, "--set", "schemes.np.kind=numpy_cica",
                 "--set", "schemes.diag.kind=tests.plugins.media:DiagReader",
                 "--set", "radio.interference.medium=sparse"]) == 2
    lines = capsys.readouterr().out.splitlines()
    assert "schemes that will run (3 of 4): fl, np, sisa" in lines
    refused = [line for line in lines if line.startswith("refused: ")]
    assert len(refused) == 1 and refused[0].startswith(
        "refused: diag: ") and "schemes.diag.kind: the plugin scheme 'DiagReader'" in refused[0]


def test_a_dense_reader_cannot_misread_the_neighbour_lists():
    """At k + 1 = N the sparse gain [E, N, N] has the dense matrix's shape, and its diagonal
    is not g_nn (the powers read from it would differ): a scheme reading it so is refused
    through the API too (by kind, class or instance, a class of a test's own included); one
    that declares the sparse medium and reads ``direct`` runs, and with no fading gives the
    dense medium's costs."""
    from tests.plugins.media import DiagReader, DirectReader, weak_loud

    over = ["deployment.subnetworks=8", "horizon_steps=100", "channel.fading=none",
            "radio.interference.neighbours=7", "radio.interference.cutoff_db=-200",
            "schemes.diag.kind=tests.plugins.media:DiagReader"]
    sparse = load_scenario(N30, [*over, "radio.interference.medium=sparse"])
    dense = load_scenario(N30, over)
    sim = BatchSimulation(sparse, DirectReader("d", {}), 1, [0])
    g = sim.medium.gain
    assert isinstance(sim.medium, SparseMedium) and g.shape == (1, 8, 8)
    assert not np.allclose(np.diagonal(g, axis1=1, axis2=2), sim.medium.direct)

    class Local(Scheme):  # importable by no path: the instance's own class is asked
        def allocate(self, view):
            return Allocation(np.ones(view.nonempty.shape), view.nonempty)

    for scheme in ("diag", DiagReader, DiagReader("x", {}), Local("local", {})):
        with pytest.raises(ScenarioError, match=r"schemes\.\w+\.kind: the plugin scheme "
                           r"'(DiagReader|Local)' may read the whole gain matrix"):
            simulate(sparse, scheme, episodes=1)

    class LocalBoth(Local):
        MEDIA = ("dense", "sparse")

    assert simulate(sparse, LocalBoth("both", {}), episodes=1).mean_lqr.shape == (1, 8)
    np.testing.assert_array_equal(simulate(sparse, DirectReader, episodes=2).mean_lqr,
                                  simulate(dense, DirectReader, episodes=2).mean_lqr)
    on_dense = simulate(dense, "diag", episodes=2, trace=True).trace.power_mw
    np.testing.assert_array_equal(  # on the dense medium the diagonal is g_nn
        on_dense, simulate(dense, DirectReader, episodes=2, trace=True).trace.power_mw)
    view = SimpleNamespace(p_max_mw=1.0, nonempty=np.ones((1, 8), bool))
    misread = weak_loud(np.diagonal(g, axis1=1, axis2=2), view).power_mw
    assert not np.array_equal(misread, weak_loud(sim.medium.direct, view).power_mw)


def test_a_media_declaration_that_is_not_a_tuple_is_one_line(tmp_path, capsys):
    assert main(["run", str(N30), "--episodes", "1", "--schemes", "b", "--out",
                 str(tmp_path / "run"), "--no-progress", "--set",
                 "schemes.b.kind=tests.plugins.media:BadMedia"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "n30.yaml: schemes.b.kind: " \
        "'tests.plugins.media:BadMedia' declares MEDIA = 'dense, sparse': it must be a " \
        "tuple of the media it runs on" in err, err


def test_every_builtin_declares_both_media_and_a_plugin_dense_by_default(mylab):
    for role in ("scheme", "allocator", "power"):
        for name in BUILTINS[role]:
            assert media(role, name) == ("dense", "sparse"), (role, name)
    assert media("allocator", "sinr_switch") == ("dense",)
    assert media("allocator", "full_load") == ("dense", "sparse")
    assert media("power", "age") == ("dense", "sparse")
    assert media("scheme", "numpy_cica") == ("dense", "sparse")


def random_lists(seed: int, e: int, n: int, keep: int, k: int):
    """Random faded gains g[e, m, n, k] and the lists of the ``keep`` strongest."""
    rng = np.random.default_rng(seed)
    large = 10.0 ** (-rng.uniform(6, 11, (e, n, n)))
    large[:, np.arange(n), np.arange(n)] = 10.0 ** (-rng.uniform(4, 5, (e, n)))
    gain = large[..., None] * rng.exponential(1.0, (e, n, n, k))
    lists = [from_dense(g, keep, 0.0) for g in large]
    index = np.stack([nb.index for nb in lists])
    dropped = np.stack([nb.dropped for nb in lists])
    ee = np.arange(e)[:, None, None]
    nn = np.arange(n)[None, :, None]
    sg = np.where((index >= 0)[..., None], gain[ee, np.maximum(index, 0), nn], 0.0)
    return large, gain, index, dropped, np.ascontiguousarray(sg)


@pytest.mark.parametrize("k", [1, 3])
def test_the_contracts_helpers_against_sums_by_hand(k):
    """N = 9, 4 interferers kept of 8: ``interferers`` are the kept slots, ``heard`` the kept
    powers times gains plus pbar D_n plus the noise, ``interferer_gain`` the kept gains plus
    D_n (and on the dense medium every m != n), link by link."""
    large, gain, index, dropped, sg = random_lists(3 + k, 2, 9, 4, k)
    if k == 1:
        gain, sg = gain[..., 0], sg[..., 0]
    noise = 1e-11
    sparse = SparseMedium(sg, index, dropped, noise, 1e6)
    assert sparse.slots == 5 and dropped.min() > 0
    tx, g = sparse.interferers
    assert tx.dtype == np.int64 and tx.shape == (2, 9, 4) and g.shape == sg[:, :, 1:].shape
    rng = np.random.default_rng(7)
    p = rng.uniform(0, 1, (2, 9) if k == 1 else (2, 9, k)) * (rng.random((2, 9, 1)) < 0.6
                                                               if k > 1 else 1.0)
    heard = sparse.heard(p)
    per = np.atleast_3d(p) if k == 1 else p
    gk = sg[..., None] if k == 1 else sg
    fk = gain[..., None] if k == 1 else gain
    dense_sum = interferer_gain(RadioMedium(gain, noise, 1e6))
    kept_sum = interferer_gain(sparse)
    for e in range(2):
        for n in range(9):
            for b in range(k):
                assert n not in tx[e, n] and sorted(tx[e, n]) == sorted(
                    int(m) for m in index[e, n] if m >= 0 and m != n)
                for j, m in enumerate(tx[e, n]):  # the gain from m to n, faded
                    g_j = g[e, n, j] if k == 1 else g[e, n, j, b]
                    assert g_j == fk[e, m, n, b]
                pbar = sum(per[e, m, b] for m in range(9)) / 9
                kept = [int(m) for m in index[e, n, 1:] if m >= 0]
                want = sum(per[e, m, b] * fk[e, m, n, b] for m in kept) + pbar * dropped[e, n]
                got = heard[e, n] if k == 1 else heard[e, n, b]
                assert math.isclose(got, want + noise, rel_tol=1e-12)
                assert math.isclose(float(np.asarray(kept_sum)[e, n, ...].ravel()[b]),
                                    sum(gk[e, n, j, b] for j in range(1, 5)) + dropped[e, n],
                                    rel_tol=1e-12)
                every = sum(fk[e, m, n, b] for m in range(9) if m != n)
                assert math.isclose(float(np.asarray(dense_sum)[e, n, ...].ravel()[b]), every,
                                    rel_tol=1e-12)
    assert heard.shape == p.shape and kept_sum.shape == dense_sum.shape == sparse.direct.shape


def test_rl_takes_its_sub_bands_from_a_sparse_capable_plugin_allocator(mylab):
    """N = 60 at the paper's density, k = 16 (links dropped): the agents at 1 mW with the
    full-load allocator's sub-bands get simulate's costs of the same scheme on the sparse
    medium, and the allocator chose (its costs are not those of every sub-band)."""
    pytest.importorskip("gymnasium")
    from cosim.rl import SubnetworkVecEnv

    side = 20.0 * (60 / 30) ** 0.5
    sc = load_scenario(SUB, overrides=[
        "deployment.subnetworks=60", f"deployment.area_m=[{side}, {side}]",
        "deployment.placement_attempts=1000000", "radio.interference.medium=sparse",
        "radio.interference.neighbours=16", "horizon_steps=120",
        "schemes.fl={kind: subband, allocator: full_load, power: fixed, power_mw: 1.0}"])
    env = SubnetworkVecEnv(sc, episodes=2, terminate_on_fall=False, subbands_from="fl")
    env.reset(seed=6)
    rewards = np.array([env.step(np.ones((120, 1)))[1] for _ in range(120)])
    want = simulate(sc, "fl", episodes=2, seed=6).mean_lqr.ravel()
    np.testing.assert_allclose(-rewards.mean(axis=0), want, rtol=1e-9)
    every = simulate(sc, "fixed", episodes=2, seed=6).mean_lqr.ravel()
    assert np.abs(every - want).max() > 1e-3
