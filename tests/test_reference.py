"""The real engine against the plain reference model (tests/reference/model.py), to 1e-9.

Each case runs :func:`cosim.engine.simulate` with a trace and the reference on the same
scenario, seed and episodes, and compares the per-step state, force, cost, transmit power,
SINR (and where it is NaN: who was silent) and backlog, the per-plant mean cost and every
summary field. The scenario is the paper's n30.yaml with N = 10 in a 12 m x 12 m hall,
256-byte packets and 2-packet buffers: interference then decides deliveries (drops, queueing
and fallen plants occur), so the shared medium is exercised, not only the plants.

MPR: the reference takes the powers the engine traced (its projected-Newton optimum is
accurate to its stopping tolerance, not to 1e-9); those powers are checked separately against
the problem's optimality conditions and an independent SLSQP solve
(:func:`test_mpr_powers_are_the_optimum_of_the_product_of_rates`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize

from cosim.engine import simulate
from cosim.episodes import draw_setup
from cosim.scenario import load_scenario
from tests.reference.model import BOLTZMANN, channel_gains, plant_matrices, simulate_reference

N30 = Path(__file__).resolve().parents[1] / "scenarios" / "n30.yaml"
SEED, EPISODES = 11, 2
BASE = ["deployment.subnetworks=10", "horizon_steps=300", "deployment.area_m=[12,12]",
        "traffic.packet_bytes=256", "traffic.buffer_packets=2", "plant.process_noise_std=0.002"]
FADING = {"static": [], "ar1": ["channel.fading_model=ar1", "channel.doppler_hz=100"],
          "ar1-stream": ["channel.fading_model=ar1", "channel.doppler_hz=100",
                         "channel.fading_generator=stream"]}
# scheme name -> (overrides that set its parameters, kind and parameters for the reference)
SCHEMES = {
    "no_interference": ([], "no_interference", {}),
    "fixed": (["schemes.fixed.power_mw=0.5"], "fixed", {"power_mw": 0.5}),
    "rr5": (["schemes.rr5.subslots=5", "traffic.packet_bytes=1024"], "round_robin",
            {"subslots": 5}),
    "rr10": (["schemes.rr10.subslots=10", "traffic.packet_bytes=700"], "round_robin",
             {"subslots": 10}),
    "cica": (["schemes.cica.k=0.2", "schemes.cica.eta0=20"], "cica", {"k": 0.2, "eta0": 20.0}),
    "mpr": (["traffic.packet_bytes=512"], "mpr", {}),
}
INTS = ("packets_generated", "packets_delivered", "packets_dropped")


def run_both(overrides: list[str], name: str, kind: str, params: dict):
    sc = load_scenario(N30, [*BASE, *overrides])
    res = simulate(sc, name, episodes=EPISODES, seed=SEED, trace=True)
    powers = res.trace.power_mw if kind == "mpr" else None
    ref = simulate_reference(sc, kind, params, SEED, EPISODES, powers=powers)
    return sc, res, ref


def assert_agree(sc, res, ref) -> None:
    """Trace, mean costs and summary of the engine equal the reference's to 1e-9."""
    tr = res.trace
    for f in ("x", "theta", "force", "eta", "power_mw", "backlog"):
        got, want = getattr(tr, f), getattr(ref, f)
        scale = max(1.0, float(np.max(np.abs(want))))
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * scale, err_msg=f)
    np.testing.assert_array_equal(np.isnan(tr.sinr_db), np.isnan(ref.sinr_db))
    np.testing.assert_allclose(tr.sinr_db, ref.sinr_db, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(res.mean_lqr, ref.mean_lqr, rtol=1e-9)
    got, want = res.summary(), ref.summary(sc)
    for key, v in want.items():
        if key in INTS:
            assert got[key] == v, key
        else:
            assert got[key] == pytest.approx(v, rel=1e-9, abs=1e-12), key
    np.testing.assert_array_equal(res.hist, ref.sums["hist"])
    np.testing.assert_array_equal(res.exceed.sum(axis=0), ref.sums["exceed"])


@pytest.mark.parametrize("fading", sorted(FADING))
@pytest.mark.parametrize("delay", [0, 1])
@pytest.mark.parametrize("name", list(SCHEMES))
def test_engine_equals_the_reference_model(name, delay, fading):
    extra, kind, params = SCHEMES[name]
    sc, res, ref = run_both([*FADING[fading], *extra, f"plant.control_delay_ms={delay}"],
                            name, kind, params)
    assert_agree(sc, res, ref)
    s = res.summary()
    assert s["packets_delivered"] > 0
    if name in ("fixed", "cica", "mpr"):  # the case is one where interference matters
        assert s["delivered_share"] < 1.0


def test_the_stress_case_has_drops_and_fallen_plants():
    """The comparison covers the clipped regime where plants fall (fixed power, this density)."""
    sc, res, ref = run_both([], "fixed", "fixed", {"power_mw": 1.0})
    s = res.summary()
    assert s["packets_dropped"] > 0 and s["fallen_share"] > 0
    assert_agree(sc, res, ref)


FBL = "radio.link_model=finite_blocklength"


@pytest.mark.parametrize("fading", ["static", "ar1"])
@pytest.mark.parametrize("delay", [0, 1])
@pytest.mark.parametrize("name", ["fixed", "rr5", "cica", "mpr"])
def test_engine_equals_the_reference_model_with_short_packets(name, delay, fading):
    """The finite-blocklength link (docs/short-packets.md): the engine's kernels against the
    reference's plain loop written from the normal approximation, to 1e-9, with every packet
    decision equal (delivered counts exactly). rr5 sends 1024-byte packets over 600 channel
    uses per sub-slot, so packets span sub-slots (the carried totals); in the interference
    cases packets are lost that the Shannon drain delivers."""
    extra, kind, params = SCHEMES[name]
    over = [*FADING[fading], *extra, f"plant.control_delay_ms={delay}"]
    sc, res, ref = run_both([*over, FBL], name, kind, params)
    assert_agree(sc, res, ref)
    shannon = simulate(load_scenario(N30, [*BASE, *over]), name, episodes=EPISODES, seed=SEED)
    got, base = res.summary()["packets_delivered"], shannon.summary()["packets_delivered"]
    assert 0 < got <= base
    if name != "rr5":
        assert got < base


@pytest.mark.parametrize("name", ["fixed", "cica"])
def test_engine_equals_the_reference_model_with_short_packets_on_three_subbands(name):
    """K = 3 with the finite-blocklength link: one codeword over the used sub-bands (n, n C
    and n V summed over them), engine against reference to 1e-9, static and AR(1)."""
    params, kind = SUBBAND_SCHEMES[name]
    over = [f"schemes.{name}.{k}={v}" for k, v in params.items()]
    for fading in ("static", "ar1"):
        sc = load_scenario(N30, [*BASE, *FADING[fading], "radio.subbands=3", *over, FBL])
        res = simulate(sc, name, episodes=EPISODES, seed=SEED, trace=True)
        ref = simulate_reference(sc, kind, {**sc.scheme(name).params}, SEED, EPISODES,
                                 masks=res.trace.subbands)
        assert_agree(sc, res, ref)
        shannon = simulate(load_scenario(N30, [*BASE, *FADING[fading], "radio.subbands=3",
                                               *over]), name, episodes=EPISODES, seed=SEED)
        assert res.summary()["packets_delivered"] < shannon.summary()["packets_delivered"]


OPTIONS = [
    ["plant.discretisation=zoh"],
    ["plant.gain=lqr"],
    ["plant.wrap_angle=true", "plant.state_bound=[100,.inf,.inf,.inf]"],
    ["plant.force_bound=2", "plant.state_bound=[1,5,0.5,5]"],  # clipping levels bite
    ["plant.control_delay_ms=2"],
    ["plant.control_delay_ms=3", "traffic.period_ms=3"],
    ["traffic.buffer_packets=1"],
    ["traffic.period_ms=1", "traffic.buffer_packets=3"],
    ["traffic.phase=zero"],
    ["channel.fading_model=block", "channel.fading_coherence_ms=7"],
    ["channel.fading_model=block", "channel.fading_coherence_ms=7",
     "channel.fading_generator=stream"],
    ["channel.los_mode=threshold", "channel.fading=none"],
    ["plant.measurement_noise=0.2", "plant.initial_state_spread=0.5"],
    ["plant.process_noise_std=0.02", "horizon_steps=520"],  # noise chunks of 250 steps
    ["radio.p_max_dbm=-10", "radio.noise_figure_db=5", "radio.bandwidth_hz=5.0e+6"],
]


@pytest.mark.parametrize("opts", OPTIONS, ids=lambda o: o[0])
def test_engine_equals_the_reference_with_options(opts):
    over = ["deployment.subnetworks=6", "horizon_steps=200", "schemes.cica.k=0.2",
            "schemes.cica.eta0=20", *opts]
    sc, res, ref = run_both(over, "cica", "cica", {"k": 0.2, "eta0": 20.0})
    assert_agree(sc, res, ref)


def test_plant_options_change_the_model():
    """The options the reference follows do change the numbers (no option is a no-op)."""
    base = load_scenario(N30, BASE)
    k_d = plant_matrices(base)[4]
    k_c = plant_matrices(load_scenario(N30, [*BASE, "plant.gain=lqr"]))[4]
    a_e = plant_matrices(base)[0]
    a_z = plant_matrices(load_scenario(N30, [*BASE, "plant.discretisation=zoh"]))[0]
    # the gains and the unstable eigenvalue of docs/model.md#plant-numbers and #plant-matrices
    k_d, k_c = k_d[0], k_c[0]
    assert k_d == pytest.approx([-2.377, -9.474, -74.36, -25.01], abs=0.01)
    assert k_c == pytest.approx([-3.162, -12.595, -96.78, -33.17], abs=0.01)
    assert max(abs(np.linalg.eigvals(a_e))) == pytest.approx(1.0104, abs=1e-4)
    assert 0 < np.max(np.abs(a_z - a_e)) < 1e-3
    for opts in (["plant.gain=lqr"], ["plant.discretisation=zoh"], ["plant.force_bound=2"],
                 ["plant.wrap_angle=true", "plant.state_bound=[100,.inf,.inf,.inf]",
                  "plant.initial_state_spread=3"]):
        sc0 = load_scenario(N30, ["deployment.subnetworks=3", "horizon_steps=100",
                                  "plant.initial_state_spread=1"])
        sc1 = load_scenario(N30, ["deployment.subnetworks=3", "horizon_steps=100",
                                  "plant.initial_state_spread=1", *opts])
        a = simulate(sc0, "no_interference", episodes=1, seed=3, trace=True).trace
        b = simulate(sc1, "no_interference", episodes=1, seed=3, trace=True).trace
        assert not np.allclose(a.force, b.force), opts


def test_channel_gains_equal_the_reference_channel():
    """The engine's episode gains (path loss, LOS draws, shadowing field, static Rayleigh
    fading) equal the reference's, re-drawn from the CHANNEL stream."""
    for opts in ([], ["channel.los_mode=threshold"], ["channel.fading=none"]):
        sc = load_scenario(N30, [*BASE, *opts])
        setup = draw_setup(sc, SEED, [0, 1, 2])
        for e in range(3):
            lay = setup.layouts[e]
            large, gain = channel_gains(sc, SEED, e, lay.sensor, lay.ap)
            np.testing.assert_allclose(setup.large_scale[e], large, rtol=1e-10)
            np.testing.assert_allclose(setup.gain[e], gain, rtol=1e-10)


def _log_rate_sum(q, g, active, noise):
    p = np.where(active, np.exp(q), 0.0)
    total = 0.0
    for n in np.flatnonzero(active):
        interference = sum(p[m] * g[m, n] for m in np.flatnonzero(active) if m != n)
        total += np.log(np.log2(1 + p[n] * g[n, n] / (interference + noise)))
    return total


def test_mpr_powers_are_the_optimum_of_the_product_of_rates():
    """At TTIs with different active sets, the engine's MPR powers maximise sum log R_n
    over [p_lo, Pmax]: SLSQP from several starts finds no better point (1e-7) and lands on
    the same powers (1e-3 in log-power), and the projected gradient vanishes (KKT)."""
    sc = load_scenario(N30, [*BASE, "traffic.packet_bytes=512"])
    res = simulate(sc, "mpr", episodes=1, seed=SEED, trace=True)
    gain = simulate_reference(sc, "fixed", {"power_mw": 1.0}, SEED, 1).gain[0]
    radio = sc.radio
    noise = BOLTZMANN * radio.temperature_k * radio.bandwidth_hz * 10 ** (
        radio.noise_figure_db / 10) * 1e3
    lo, hi = np.log(1e-4), np.log(1.0)  # p_min -40 dBm, Pmax 0 dBm
    tx = ~np.isnan(res.trace.sinr_db[0])
    seen, checked = set(), 0
    rng = np.random.default_rng(0)
    for t in range(sc.horizon_steps):
        key = tuple(tx[t])
        if tx[t].sum() < 2 or key in seen:
            continue
        seen.add(key)
        act = tx[t]
        q_eng = np.log(res.trace.power_mw[0, t, act])
        idx = np.flatnonzero(act)

        def f(qa, idx=idx, act=act):
            q = np.zeros(act.size)
            q[idx] = qa
            return -_log_rate_sum(q, gain, act, noise)

        best = min((minimize(f, rng.uniform(lo, hi, idx.size), method="SLSQP",
                             bounds=[(lo, hi)] * idx.size, options={"ftol": 1e-13,
                                                                    "maxiter": 500})
                    for _ in range(3)), key=lambda r: r.fun)
        assert -f(q_eng) >= -best.fun - 1e-7
        np.testing.assert_allclose(q_eng, best.x, atol=1e-3)
        eps = 1e-6  # projected gradient by central differences
        for i in range(idx.size):
            dq = np.zeros(idx.size)
            dq[i] = eps
            grad = -(f(q_eng + dq) - f(q_eng - dq)) / (2 * eps)
            if q_eng[i] >= hi - 1e-9:
                assert grad >= -1e-4
            elif q_eng[i] <= lo + 1e-9:
                assert grad <= 1e-4
            else:
                assert abs(grad) < 1e-4
        checked += 1
        if checked == 8:
            break
    assert checked >= 3


# ---- K > 1 sub-bands ------------------------------------------------------------------
SUBBAND_SCHEMES = {  # name -> (its allocator and power, the reference's parameters)
    "sisa": ({"allocator": "sisa", "power": "fixed", "power_mw": 0.5, "update_ms": 5},
             "subband"),
    "random": ({"allocator": "random", "power": "fixed", "power_mw": 1.0, "update_ms": 3},
               "subband"),
    "sisa_cica": ({"allocator": "sisa", "power": "cica", "k": 0.2, "eta0": 20.0,
                   "update_ms": 5}, "subband"),
    "control_aware": ({"allocator": "control_aware", "k": 0.3, "eta0": 10.0, "s2": 12.0,
                       "s3": 30.0, "sensing_window_ms": 4}, "subband"),
    "fixed": ({"power_mw": 0.5}, "fixed"),
    "cica": ({"k": 0.2, "eta0": 20.0}, "cica"),
}


@pytest.mark.parametrize("fading", sorted(FADING))
@pytest.mark.parametrize("name", list(SUBBAND_SCHEMES))
def test_engine_equals_the_reference_model_on_three_subbands(name, fading):
    """K = 3: the co-channel sets, the split power, the summed bits and the mean SINR of the
    engine's sub-band kernel against the reference's plain loops, to 1e-9 (the allocators'
    masks come from the engine's trace; the algorithms are tested in tests/test_subbands.py).
    The single-band schemes use every sub-band."""
    params, kind = SUBBAND_SCHEMES[name]
    over = [f"schemes.{name}.{k}={v}" for k, v in params.items()]
    if kind == "subband":
        over.append(f"schemes.{name}.kind=subband")
    sc = load_scenario(N30, [*BASE, *FADING[fading], "radio.subbands=3", *over])
    res = simulate(sc, name, episodes=EPISODES, seed=SEED, trace=True)
    full = {**sc.scheme(name).params}
    ref = simulate_reference(sc, kind, full, SEED, EPISODES, masks=res.trace.subbands)
    assert_agree(sc, res, ref)
    bands = res.trace.subbands[res.trace.subbands > 0]
    assert set(np.unique(bands)) <= set(range(1, 8))
    if kind == "subband" and name != "control_aware":
        assert set(np.unique(bands)) == {1, 2, 4}  # one sub-band each, all three in use


MOVING = {
    "random_direction": ["deployment.mobility.model=random_direction",
                         "deployment.mobility.speed_mps=3", "deployment.mobility.update_ms=7"],
    "waypoints": ["deployment.mobility.model=waypoints", "deployment.mobility.speed_mps=2",
                  "deployment.mobility.waypoints=[[3,3],[9,3],[9,9],[3,9]]",
                  "deployment.mobility.waypoint_edges=[[0,1],[1,2],[2,3],[3,0],[0,2]]",
                  "channel.los_mode=threshold"],
}


@pytest.mark.parametrize("name", ["fixed", "rr5", "cica", "mpr"])
@pytest.mark.parametrize("model", sorted(MOVING))
@pytest.mark.parametrize("delay", [0, 1])
def test_engine_equals_the_reference_model_when_subnetworks_move(name, model, delay):
    """Moving subnetworks: the reference recomputes every link's large-scale gain from the
    positions the engine traced (its own path loss, LOS rule and map lookup), and fades them
    with AR(1) at the speed's correlation, to 1e-9 on the whole trace and summary."""
    extra, kind, params = SCHEMES[name]
    sc = load_scenario(N30, [*BASE, *MOVING[model], *extra, f"plant.control_delay_ms={delay}"])
    res = simulate(sc, name, episodes=EPISODES, seed=SEED, trace=True)
    powers = res.trace.power_mw if kind == "mpr" else None
    ref = simulate_reference(sc, kind, params, SEED, EPISODES, powers=powers,
                             tracks=res.ap_track)
    assert_agree(sc, res, ref)
    assert not np.allclose(res.ap_track[:, 0], res.ap_track[:, -1])  # they did move


@pytest.mark.parametrize("name", ["sisa_cica", "control_aware", "fixed"])
def test_engine_equals_the_reference_model_on_three_moving_subbands(name):
    """K = 3 with moving subnetworks: the large-scale gain, recomputed every update, is common
    to the sub-bands, the AR(1) fading of the speed independent per sub-band."""
    params, kind = SUBBAND_SCHEMES[name]
    over = [f"schemes.{name}.{k}={v}" for k, v in params.items()]
    if kind == "subband":
        over.append(f"schemes.{name}.kind=subband")
    sc = load_scenario(N30, [*BASE, *MOVING["random_direction"], "radio.subbands=3", *over])
    res = simulate(sc, name, episodes=EPISODES, seed=SEED, trace=True)
    ref = simulate_reference(sc, kind, {**sc.scheme(name).params}, SEED, EPISODES,
                             masks=res.trace.subbands, tracks=res.ap_track)
    assert_agree(sc, res, ref)


@pytest.mark.parametrize("allocator", ["sisa", "random"])
def test_subband_mpr_powers_are_the_optimum_on_each_co_channel_set(allocator):
    """power: mpr with K = 3: at TTIs with different sets, the powers on each sub-band k
    maximise sum log R_n over the subnetworks on k alone, with k's gains and noise (SLSQP from
    several starts finds no better point, and lands on the same powers to 1e-3 in log-power);
    the SINRs are those of the co-channel set; the reference model's drain with these powers
    and masks equals the engine's (to 1e-9)."""
    over = [*BASE, "radio.subbands=3", "traffic.packet_bytes=512", "horizon_steps=120",
            "schemes.s.kind=subband", f"schemes.s.allocator={allocator}", "schemes.s.power=mpr",
            "schemes.s.update_ms=20"]
    sc = load_scenario(N30, over)
    res = simulate(sc, "s", episodes=1, seed=SEED, trace=True)
    ref = simulate_reference(sc, "mpr", {}, SEED, 1, powers=res.trace.power_mw,
                             masks=res.trace.subbands)
    assert_agree(sc, res, ref)
    gain = ref.gain[0]  # [M, N, K]
    radio = sc.radio
    noise = BOLTZMANN * radio.temperature_k * radio.bandwidth_hz / 3 * 10 ** (
        radio.noise_figure_db / 10) * 1e3
    lo, hi = np.log(1e-4), np.log(1.0)
    rng = np.random.default_rng(1)
    seen, checked = set(), 0
    tr = res.trace
    for t in range(sc.horizon_steps):
        for k in range(3):
            act = tr.subbands[0, t] == (1 << k)
            key = (k, tuple(act))
            if act.sum() < 2 or key in seen:
                continue
            seen.add(key)
            g = gain[:, :, k]
            idx = np.flatnonzero(act)
            q_eng = np.log(tr.power_mw[0, t, act])

            def f(qa, idx=idx, act=act, g=g):
                q = np.zeros(act.size)
                q[idx] = qa
                return -_log_rate_sum(q, g, act, noise)

            best = min((minimize(f, rng.uniform(lo, hi, idx.size), method="SLSQP",
                                 bounds=[(lo, hi)] * idx.size,
                                 options={"ftol": 1e-13, "maxiter": 500})
                        for _ in range(3)), key=lambda r: r.fun)
            assert -f(q_eng) >= -best.fun - 1e-7
            np.testing.assert_allclose(q_eng, best.x, atol=1e-3)
            checked += 1
        if checked >= 6:
            break
    assert checked >= 3


@pytest.mark.parametrize("fading", [["channel.fading_model=block", "channel.fading_coherence_ms=9"],
                                    ["channel.fading_model=ar1", "channel.doppler_hz=40"],
                                    ["channel.fading=none"]], ids=["block", "ar1-doppler", "none"])
def test_moving_subnetworks_with_the_other_fading_models(fading):
    """Moving with block fading (the gains recomputed at updates and at block starts), with
    the scenario's own Doppler (rho = J0(2 pi f_d T), not the speed's), and with no fading."""
    sc = load_scenario(N30, [*BASE, *MOVING["random_direction"], *fading,
                             "schemes.cica.k=0.2", "schemes.cica.eta0=20"])
    res = simulate(sc, "cica", episodes=EPISODES, seed=SEED, trace=True)
    ref = simulate_reference(sc, "cica", {"k": 0.2, "eta0": 20.0}, SEED, EPISODES,
                             tracks=res.ap_track)
    assert_agree(sc, res, ref)


@pytest.mark.parametrize("name", ["fixed", "cica"])
def test_moving_subnetworks_over_the_finite_blocklength_link(name):
    """Motion and short-packet errors together: the reference's moving gains and its own
    normal-approximation errors (same counter draws) against the engine, to 1e-9."""
    extra, kind, params = SCHEMES[name]
    sc = load_scenario(N30, [*BASE, *MOVING["random_direction"], *extra,
                             "radio.link_model=finite_blocklength"])
    res = simulate(sc, name, episodes=EPISODES, seed=SEED, trace=True)
    ref = simulate_reference(sc, kind, params, SEED, EPISODES, tracks=res.ap_track)
    assert_agree(sc, res, ref)
    shannon = simulate(load_scenario(N30, [*BASE, *MOVING["random_direction"], *extra]), name,
                       episodes=EPISODES, seed=SEED)
    assert res.delivered.sum() < shannon.delivered.sum()  # errors cost deliveries
