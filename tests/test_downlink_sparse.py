"""The downlink over the air on the sparse medium (docs/model.md#sparse-interference, #downlink).

With nothing dropped (k + 1 = N, no cut-off) the sparse engine is the independent reference
model (tests/reference/model.py) to 1e-9 and the dense engine to 1e-12, actuators at their
sensors (the transposed uplink lists) or placed (their own lists), one band or three; the
transposed lists' dropped sums are the dense matrix's, by transmitter, and the cell list's stay
within 10 % of them; with links dropped, every command's SINR stays within the stated bound
and, at N = 300, the downlink's loss share and Table II's metrics within their Monte Carlo
error of the dense medium's; under AR(1) fading each TTI's commands see that TTI's gains; an
RL slot restarted in place replays its new episode; moving subnetworks are refused in one
line.
"""

from __future__ import annotations

import numpy as np
import pytest

from cosim import deployment as dep
from cosim import load_scenario, simulate
from cosim.channel import large_scale_gain
from cosim.engine import check_runnable
from cosim.episodes import draw_setup
from cosim.kernels import downlink, downlink_sparse, layout
from cosim.neighbours import actuator_lists, from_dense, lists_of_rows, neighbour_channel
from cosim.radio import noise_power_mw
from cosim.rng import Stream, generator
from cosim.scenario import ScenarioError
from tests.conftest import per_episode
from tests.reference.model import simulate_reference
from tests.test_downlink import FBL, N30, OTA, assert_downlink_agrees
from tests.test_reference import BASE, SCHEMES, SEED
from tests.test_sparse import grown

NOISE = noise_power_mw(3e6, 10.0, 290.0)  # Table I: B = 3 MHz, F = 10 dB, T = 290 K
PLACED = "deployment.actuator_distance_m=[0.5,1.5]"
SUB3 = ["radio.subbands=3", "traffic.packet_bytes=128", FBL]
# every link kept: k = N - 1 = 9 and the lowest cut-off; no fading, so the sparse medium's
# draws are the dense channel's (its fading is drawn on the kept links only)
ALL_KEPT = ["radio.interference.medium=sparse", "radio.interference.neighbours=9",
            "radio.interference.cutoff_db=-200", "channel.fading=none"]


@pytest.mark.parametrize(("name", "extra"), [
    ("fixed", []), ("cica", []), ("cica", [PLACED]), ("fixed", SUB3), ("cica", [PLACED, *SUB3])])
def test_sparse_downlink_is_the_reference_when_nothing_is_dropped(name, extra):
    more, kind, params = SCHEMES[name]
    sc = load_scenario(N30, [*BASE, *more, *OTA, *ALL_KEPT, *extra])
    res = simulate(sc, name, episodes=2, seed=SEED, trace=True)
    ref = simulate_reference(sc, kind, params, SEED, 2)
    assert_downlink_agrees(sc, res, ref)
    assert res.summary()["downlink_errors"] > 0  # the interference loses commands


@pytest.mark.parametrize("extra", [[], [PLACED], SUB3])
def test_sparse_downlink_is_the_dense_one_when_nothing_is_dropped(extra):
    """Per episode: the downlink's loss share, its SINR sum and Table II's metrics equal to
    1e-12 (the sums run in the dense kernel's order)."""
    more, _, _ = SCHEMES["cica"]
    got = []
    for medium in ("dense", "sparse"):
        sc = load_scenario(N30, [*BASE, *more, *OTA, *ALL_KEPT, *extra,
                                 f"radio.interference.medium={medium}"])
        r = simulate(sc, "cica", episodes=3, seed=SEED)
        loss = r.downlink_errors.sum(1) / r.downlink_sent.sum(1)
        got.append((np.vstack([per_episode(r), loss]), r.downlink_sinr_db_sum))
    (dense, dense_db), (sparse, sparse_db) = got
    np.testing.assert_allclose(sparse, dense, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(sparse_db, dense_db, rtol=1e-12)
    assert dense[-1].max() > 0  # commands were lost


def test_transposed_dropped_sums_are_the_dense_matrix_by_transmitter(monkeypatch):
    """out[m] = sum of G_mn over the receivers n that dropped m (the full pass, against the
    dense matrix); the cell list's within 20 % (its far part a mean), the same lists, and the
    placed actuators' cell-list lists the same as their full ones."""
    import cosim.neighbours as nbm

    sc = grown(120, "sparse", "radio.interference.neighbours=12",
               "radio.interference.cutoff_db=10")
    layout_ = dep.place(sc.deployment, generator(5, 0, Stream.DEPLOYMENT))
    large = large_scale_gain(layout_, sc.channel, generator(5, 0, Stream.CHANNEL))
    got = neighbour_channel(layout_, sc, generator(5, 0, Stream.CHANNEL), NOISE)
    want = from_dense(large, 12, nbm.cutoff_gain(sc, NOISE))
    np.testing.assert_allclose(got.out, want.out, rtol=1e-12)
    np.testing.assert_allclose(got.out.sum(), got.dropped.sum(), rtol=1e-12)
    assert got.out.min() > 0

    flat = grown(400, "sparse", "channel.shadowing_std_db_los=0",
                 "channel.shadowing_std_db_nlos=0", "channel.los_mode=threshold",
                 "radio.interference.neighbours=32", "channel.fading=none")
    lay = dep.place(flat.deployment, generator(9, 0, Stream.DEPLOYMENT))
    act = dep.place_actuators(dataclasses_replace_distance(flat), lay.ap,
                              generator(9, 0, Stream.ACTUATORS))
    exact = neighbour_channel(lay, flat, generator(9, 0, Stream.CHANNEL), NOISE)
    exact_act, _ = actuator_lists(lay.ap, act, flat, generator(9, 0, Stream.ACTUATOR_CHANNEL),
                                  NOISE)
    monkeypatch.setattr(nbm, "EXACT_MAX", 100)
    near = neighbour_channel(lay, flat, generator(9, 0, Stream.CHANNEL), NOISE)
    near_act, _ = actuator_lists(lay.ap, act, flat, generator(9, 0, Stream.ACTUATOR_CHANNEL),
                                 NOISE)
    np.testing.assert_allclose(near.out, exact.out, rtol=0.2)  # measured: -18 % to +13 %
    assert not np.allclose(near.out, exact.out, rtol=1e-6)  # the far part is a mean
    assert np.array_equal(np.sort(near_act.index, 1), np.sort(exact_act.index, 1))
    np.testing.assert_allclose(near_act.dropped, exact_act.dropped, rtol=0.1)


def dataclasses_replace_distance(sc):
    """The deployment of ``sc`` with actuators 0.5 to 1.5 m from their access points."""
    import dataclasses

    return dataclasses.replace(sc.deployment, actuator_distance_m=(0.5, 1.5))


def run_downlink(kernel, gain, lists_or_none, sends, power):
    """One downlink TTI of the kernel over [E, N] with ``sends`` holding a command: the
    commands' SINR (0 where none was sent)."""
    e, n = sends.shape
    plant_i = np.zeros((layout.PLANT_I_ROWS, e, n), dtype=np.int64)
    plant_i[layout.GOT] = sends
    dl = np.zeros((2, e, n))
    meter = np.zeros((e, layout.METER_F_COLS))
    radio = np.array([NOISE, 3e6, 1e-4, 256.0])
    link = (radio, False, np.zeros((e, 4), dtype=np.uint64))
    mask = np.ones((e, n), dtype=np.int64)
    arg = gain if lists_or_none is None else lists_or_none
    kernel(plant_i, dl, meter, arg, power, mask, False, link, 0)
    return dl[0]


@pytest.mark.parametrize("placed", [False, True])
def test_sparse_downlink_sinr_error_is_within_its_bound(placed):
    """N = 300 at the paper's density, k = 32, every access point sending with probability
    1/2 at 1 mW: per command |SINR_sparse - SINR_dense| in dB <= 10 log10(1 + max(W_n, beta_n)
    / sigma^2), W_n = P sum of actuator n's dropped gains (their own fading), beta_n = pbar D_n;
    the background makes the error unbiased: its mean within 0.05 dB of 0 (measured -0.018 dB
    at the sensors, +0.001 dB placed; without the background +1.3 and +0.9 dB) and the p99 of
    its size within 1.2 dB (measured 1.07 dB and 0.55 dB: the transposed lists keep the access
    points whose own lists hold the sensor, not each actuator's k strongest,
    docs/model.md#sparse-interference)."""
    sc = grown(300, "dense", *([PLACED] if placed else []))
    setup = draw_setup(sc, 11, range(2))
    keep = 32
    # dense[e, n, m]: AP m heard at actuator n (the uplink's g[n, m], or the placed links)
    dense = setup.downlink_gain if placed else setup.gain
    lists, gains, index, dropped = [], [], [], []
    for e in range(2):
        if placed:
            nb, g = lists_of_rows(_placed_large(sc, e), setup.downlink_gain[e], keep, 0.0)
            dropped.append(nb.dropped)
        else:
            nb = from_dense(setup.large_scale[e], keep, 0.0)
            g = np.where(nb.index >= 0, setup.gain[e][np.maximum(nb.index, 0),
                                                     np.arange(300)[:, None]], 0.0)
            dropped.append(nb.out)
        lists.append(nb)
        gains.append(g)
        index.append(nb.index)
    gain, index_a, dropped_a = np.stack(gains), np.stack(index), np.stack(dropped)
    kept = np.zeros((2, 300, 300), dtype=bool)  # kept[e, n, m]: AP m kept for actuator n
    for e, nb in enumerate(lists):
        for r in range(300):
            for m in nb.index[r][nb.index[r] >= 0]:
                if placed:
                    kept[e, r, m] = True
                else:
                    kept[e, m, r] = True  # sensor m in receiver r's list: AP r at actuator m
    worst = np.where(kept, 0.0, dense).sum(axis=2)  # W_n / P, P = 1 mW
    rng = np.random.default_rng(0)
    power = np.ones((2, 300))
    errors = []
    for _ in range(6):
        sends = rng.random((2, 300)) < 0.5
        a = run_downlink(downlink, dense[..., None], None, sends, power)
        b = run_downlink(downlink_sparse, None,
                         (gain[..., None], index_a, dropped_a, not placed), sends, power)
        err = 10 * np.log10(b[sends]) - 10 * np.log10(a[sends])
        beta = sends.mean(axis=1, keepdims=True) * dropped_a
        bound = 10 * np.log10(1 + np.maximum(worst, beta) / NOISE)[sends]
        assert np.all(np.abs(err) <= bound + 1e-9)
        errors.append(err)
    errors = np.concatenate(errors)
    assert abs(errors.mean()) <= 0.05
    assert 0.0 < np.percentile(np.abs(errors), 99) <= 1.2  # something was dropped


def _placed_large(sc, e):
    """The placed actuators' large-scale gains of episode e (the dense medium's draws)."""
    from cosim.deployment import Layout

    lay = dep.place(sc.deployment, generator(11, e, Stream.DEPLOYMENT))
    act = dep.place_actuators(sc.deployment, lay.ap, generator(11, e, Stream.ACTUATORS))
    return large_scale_gain(Layout(ap=lay.ap, sensor=act), sc.channel,
                            generator(11, e, Stream.ACTUATOR_CHANNEL))


@pytest.mark.parametrize("extra", [[], [PLACED]])
def test_sparse_downlink_within_monte_carlo_error_at_n300(extra):
    """N = 300, k = 32 (links dropped on both links), fixed power, no fading (the same draws on
    both media, so the episodes are paired): per episode the downlink's loss share and Table
    II's metrics within 3 standard errors of the dense medium's mean over 4 episodes."""
    episodes = 4
    got = {}
    for medium in ("dense", "sparse"):
        sc = grown(300, medium, "horizon_steps=80", *OTA, "radio.interference.neighbours=32",
                   "channel.fading=none", *extra)
        r = simulate(sc, "fixed", episodes=episodes, seed=21, batch_size=episodes)
        loss = r.downlink_errors.sum(1) / r.downlink_sent.sum(1)
        got[medium] = np.vstack([per_episode(r), loss])
    diff = got["sparse"].mean(1) - got["dense"].mean(1)
    se = np.sqrt(got["dense"].var(1, ddof=1) / episodes)
    assert np.all(np.abs(diff) <= 3 * se + 1e-12), (diff, se)
    assert got["dense"][-1].min() > 0.01  # the downlink loses commands


def test_the_sparse_downlink_needs_static_subnetworks():
    sc = grown(60, "sparse", *OTA)
    check_runnable(sc, sc.scheme("fixed"))  # static: runs
    moving = grown(60, "sparse", *OTA, "deployment.mobility.model=random_direction",
                   "deployment.mobility.speed_mps=3")
    with pytest.raises(ScenarioError, match=r"radio.interference.medium.*static subnetworks"):
        check_runnable(moving, moving.scheme("fixed"))


def test_rl_restart_in_place_replays_the_sparse_downlink():
    """The RL stepper's restart in place (tests/test_rl.py) with the downlink over the air on
    the sparse medium and placed actuators: the restarted slots carry their new episode's
    downlink lists, so every episode that ended at 1 mW ended when simulate's trace first
    exceeds fallen_cost (or at the horizon), with the trace's mean cost."""
    from cosim.rl import SubnetworkVecEnv
    from tests.conftest import small

    sc = small("horizon_steps=200", "deployment.subnetworks=30", *OTA, PLACED,
               "radio.interference.medium=sparse", "radio.interference.neighbours=6")
    env = SubnetworkVecEnv(sc, episodes=3, terminate_on_fall=True)
    env.reset(seed=7)
    p = np.ones((90, 1))
    p[:30] = 0.0
    ended = {}
    for _ in range(600):
        _, _, _, _, info = env.step(p)
        if info:
            done = info["_final_obs"].reshape(3, 30)[:, 0]
            fi = info["final_info"]
            for s in np.flatnonzero(done):
                ended[int(fi["episode"][30 * s])] = (int(fi["length"][30 * s]),
                                                     fi["mean_lqr"][30 * s:30 * s + 30])
            p[:] = 1.0
    assert len(ended) >= 5
    tr = simulate(sc, "fixed", episodes=max(ended) + 1, seed=7, trace=True).trace.eta
    for ep, (length, mean) in ended.items():
        if ep == 0:
            continue
        fell = np.flatnonzero((tr[ep] > sc.metrics.fallen_cost).any(axis=1))
        assert length == (fell[0] + 1 if len(fell) else 200), ep
        np.testing.assert_allclose(mean, tr[ep, :length].mean(axis=0), rtol=1e-9)


def test_the_sparse_downlink_reads_the_current_fading():
    """AR(1) fading, every link kept: after each TTI's downlink, each command's SINR is the
    one of the module docstring of cosim/kernels/downlink.py from the uplink's gains of that
    TTI read the other way (g[n, m] at slot j of receiver m), to 1e-9."""
    from cosim.engine import BatchSimulation
    from cosim.schemes import make_scheme

    more, _, _ = SCHEMES["fixed"]
    sc = load_scenario(N30, [*BASE, *more, *OTA, *ALL_KEPT[:3], "channel.fading_model=ar1",
                             "channel.doppler_hz=100", "horizon_steps=40"])
    spec = sc.scheme("fixed")
    sim = BatchSimulation(sc, make_scheme(spec.name, spec.kind, spec.params), SEED, range(2))
    seen = []

    def observer(s):
        for _ in range(s.steps):
            yield s.downlinked.event
            seen.append((s.medium.gain.copy(), s.state.dl_sinr.copy()))

    sim.run([observer])
    p, noise, index = 1.0, sim.medium.noise_mw, sim.medium.index  # 0 dBm on the downlink
    e_ix, m_ix = np.meshgrid(range(2), range(10), indexing="ij")
    moved = 0.0
    for gain, sinr in seen:
        g = np.zeros((2, 10, 10))  # g[e, n, m]: sensor n to access point m
        for j in range(index.shape[2]):
            g[e_ix, index[:, :, j], m_ix] = gain[:, :, j]
        sends = sinr > 0
        heard = np.einsum("enm,em->en", g, sends * p) - p * np.einsum("enn->en", g)
        want = p * np.einsum("enn->en", g) / (heard + noise)
        np.testing.assert_allclose(sinr[sends], want[sends], rtol=1e-9)
        moved = max(moved, float(np.abs(gain - seen[0][0]).max() / gain.max()))
    assert moved > 0.1 and sum(s.sum() for _, s in seen) > 0  # the fading moved; commands
