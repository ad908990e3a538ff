"""Any linear plant: n states, m inputs, named states and failure tests by name.

The engine against the independent reference model (tests/reference/model.py) on the
double integrator (2 states, 1 input) and the 3-state, 2-input process of scenarios/, with
and without interference, to 1e-9; the cart-pole written out in the general keys (discrete
A, B; a given K; named states and failure tests) is the cart-pole bit for bit; and bad plants
are refused in one line naming the key.
"""

from __future__ import annotations

import numpy as np
import pytest

from cosim.engine import simulate
from cosim.plant import build_plant
from cosim.scenario import ScenarioError, load_scenario
from tests.conftest import ROOT
from tests.reference.model import simulate_reference

SEED, EPISODES = 5, 2
SMALL = ["deployment.subnetworks=8", "horizon_steps=300", "deployment.area_m=[10,10]",
         "traffic.packet_bytes=256", "traffic.buffer_packets=2"]
PLANTS = {"double-integrator": ROOT / "scenarios" / "double-integrator-n30.yaml",
          "process-3x2": ROOT / "scenarios" / "process-3x2-n30.yaml"}
KINDS = {"no_interference": ("no_interference", {}),
         "fixed": ("fixed", {"power_mw": 1.0}),
         "cica": ("cica", {"k": 0.12, "eta0": 56.0})}
INTS = ("packets_generated", "packets_delivered", "packets_dropped")


def agree(sc, res, ref) -> None:
    """Per-step states, inputs, cost, power, backlog; mean costs; summary; histograms."""
    tr = res.trace
    for got, want, what in ((tr.states, ref.states, "states"), (tr.inputs, ref.inputs, "inputs"),
                            (tr.eta, ref.eta, "eta"), (tr.power_mw, ref.power_mw, "power"),
                            (tr.backlog, ref.backlog, "backlog")):
        scale = max(1.0, float(np.max(np.abs(want))))
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * scale, err_msg=what)
    np.testing.assert_allclose(res.mean_lqr, ref.mean_lqr, rtol=1e-9)
    got, want = res.summary(), ref.summary(sc)
    for key, v in want.items():
        if key in INTS:
            assert got[key] == v, key
        else:
            assert got[key] == pytest.approx(v, rel=1e-9, abs=1e-12, nan_ok=True), key
    np.testing.assert_array_equal(res.hist, ref.sums["hist"])
    np.testing.assert_array_equal(res.exceed.sum(axis=0), ref.sums["exceed"])


@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.parametrize("plant", list(PLANTS))
def test_any_linear_plant_agrees_with_the_reference_model(plant, kind):
    sc = load_scenario(PLANTS[plant], SMALL)
    res = simulate(sc, kind, episodes=EPISODES, seed=SEED, trace=True)
    ref = simulate_reference(sc, *KINDS[kind], SEED, EPISODES)
    agree(sc, res, ref)
    if kind == "fixed":  # interference bites: the comparison is not of idle plants
        assert res.summary()["packets_dropped"] > 0


def test_the_plants_shapes_names_and_failure_tests_reach_the_outputs():
    sc = load_scenario(PLANTS["process-3x2"], SMALL)
    model = build_plant(sc.plant, sc.metrics)
    assert model.A.shape == (3, 3) and model.B.shape == (3, 2) and model.K.shape == (2, 3)
    assert model.failure == ((0, 0.5), (2, 1.0))  # level and temperature
    res = simulate(sc, "fixed", episodes=1, seed=SEED, trace=True)
    assert res.trace.states.shape == (1, 300, 3, 8) and res.trace.inputs.shape == (1, 300, 2, 8)
    s = res.summary()
    assert {"p_level_exceed", "p_temperature_exceed"} <= set(s)
    assert s["failure_rate"] == max(s["p_level_exceed"], s["p_temperature_exceed"])
    level = np.abs(res.trace.state("level"))
    assert s["p_level_exceed"] == np.count_nonzero(level > 0.5) / level.size
    # each input saturates at its own bound
    assert np.abs(res.trace.inputs).max() <= 20.0


def test_a_two_input_plant_uses_both_inputs():
    """The 3-state, 2-input process: u = -K x drives both inputs (K couples input 1 to the
    temperature), and with input 1 clamped to almost nothing the temperature stays off
    its set point (measured: mean |temperature| over the last 100 ms 0.17 vs 0.44)."""
    sc = load_scenario(PLANTS["process-3x2"], [*SMALL, "plant.initial_state_spread=1"])
    k = build_plant(sc.plant).K
    assert abs(k[1, 2]) > 0.1 and abs(k[0, 0]) > 0.1
    res = simulate(sc, "no_interference", episodes=1, seed=SEED, trace=True)
    assert np.abs(res.trace.inputs[:, :, 1]).max() > 0.1
    clamped = load_scenario(PLANTS["process-3x2"], [*SMALL, "plant.initial_state_spread=1",
                                                    "plant.force_bound=[20, 0.000001]"])
    worse = simulate(clamped, "no_interference", episodes=1, seed=SEED, trace=True)
    assert np.abs(worse.trace.inputs[:, :, 1]).max() <= 1e-6
    late = [np.abs(r.trace.state("temperature")[:, -100:]).mean() for r in (res, worse)]
    assert late[1] > 2 * late[0]


CARTPOLE_GENERAL = [  # the paper's cart-pole, spelt out in the general keys
    "plant.states=[x, x_dot, theta, theta_dot]",
    "plant.failure={x: 0.68, theta: 0.17278759594743862}",
    "plant.state_bound=[100, 1000, 1000, 1000]", "plant.force_bound=[1000]",
    "plant.measurement_noise=[0.05, 0.05, 0.05, 0.05]", "plant.initial_state_spread=0.2"]


def _cartpole(*overrides: str):
    sc = load_scenario(ROOT / "scenarios" / "n30.yaml", ["deployment.subnetworks=10",
                       "horizon_steps=300", "deployment.area_m=[12,12]", *overrides])
    return simulate(sc, "cica", episodes=2, seed=3, trace=True)


@pytest.mark.parametrize("form", ["names", "discrete", "given"])
def test_the_cartpole_in_the_general_keys_is_the_cartpole_bit_for_bit(form):
    base = _cartpole()
    sc = load_scenario(ROOT / "scenarios" / "n30.yaml")
    model = build_plant(sc.plant)
    extra = {"names": CARTPOLE_GENERAL,
             "discrete": [f"plant.A={model.A.tolist()}", f"plant.B={model.B.tolist()}",
                          "plant.A_c=[]", "plant.B_c=[]"],
             "given": ["plant.gain=given", f"plant.K={model.K.tolist()}"]}[form]
    other = _cartpole(*extra)
    np.testing.assert_array_equal(other.mean_lqr, base.mean_lqr)
    np.testing.assert_array_equal(other.trace.states, base.trace.states)
    assert other.summary()["p_theta_exceed"] == base.summary()["p_theta_exceed"]


BAD = {
    "non-square A_c": ("plant.A_c=[[0, 1], [0, 0], [1, 1]]", "plant.A_c", "square"),
    "B rows": ("plant.B_c=[[0], [1], [0]]", "plant.B_c", "4 x m"),
    "Q size": ("plant.Q=[[1, 0], [0, 1]]", "plant.Q", "4 x 4"),
    "R size": ("plant.R=[[0.1, 0], [0, 0.1]]", "plant.R", "1 x 1"),
    "R not definite": ("plant.R=[[-0.1]]", "plant.R", "positive definite"),
    "Q not semi-definite": ("plant.Q=[[1, 0, 0, 0], [0, -10, 0, 0], [0, 0, 10, 0], "
                            "[0, 0, 0, 100]]", "plant.Q", "positive semi-definite"),
    "unstabilisable": ("plant.B_c=[[0], [0], [0], [0]]", "plant.B_c", "stabilisable"),
    "unknown failure state": ("plant.failure={phi: 0.1}", "plant.failure.phi", "no such state"),
    "failure threshold": ("plant.failure={x: -1}", "plant.failure", "> 0"),
    "K shape": ("plant.gain=given", "plant.K", "1 x 4"),
    "unstabilising K": ("plant.K=[[0, 0, 0, 0]]", "plant.K", "does not stabilise"),
    "per-state length": ("plant.measurement_noise=[0.1, 0.1]", "plant.measurement_noise",
                         "list of 4"),
    "per-input length": ("plant.force_bound=[1, 2]", "plant.force_bound", "list of 1"),
    "names": ("plant.states=[a, b]", "plant.states", "4 states"),
    "both models": ("plant.A=[[1]]", "plant.A", "not both"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_plants_are_refused_naming_the_key(case):
    override, key, words = BAD[case]
    overrides = [override]
    if case == "unstabilising K":
        overrides.insert(0, "plant.gain=given")
    with pytest.raises(ScenarioError) as info:
        load_scenario(ROOT / "scenarios" / "n30.yaml", overrides)
    assert info.value.key == key and words in info.value.message, str(info.value)


# ---- the nonlinear cart-pole --------------------------------------------------------------
NONLINEAR = ROOT / "scenarios" / "nonlinear-cartpole-n30.yaml"


def test_the_authors_gain_table_is_the_lqr_of_the_linearisation():
    """CADIC's length_to_optim_k (control_env.py, lines 150-152), "calculated using lqr() of
    MATLAB", is python-control's lqr of the linearised equations, for both pole lengths."""
    import control

    table = {0.1: [-3.1623, -12.6073, -97.2166, -33.5452],
             0.05: [-3.1623, -12.5765, -96.0126, -32.5741]}
    for length, gain in table.items():
        sc = load_scenario(NONLINEAR, [f"plant.cartpole.half_length_m={length}"])
        a_c, b_c = np.array(sc.plant.A_c), np.array(sc.plant.B_c)
        k = control.lqr(a_c, b_c, np.array(sc.plant.Q), np.array(sc.plant.R))[0]
        np.testing.assert_allclose(k[0], gain, atol=6e-5)
        np.testing.assert_allclose(build_plant(sc.plant).K[0], k[0], rtol=1e-12)


def test_a_nonlinear_step_is_the_cadic_equations_by_hand():
    """One step from (x, x', theta, theta') = (0.1, -0.2, 0.3, 0.5) with F = 2 N, worked out
    by hand from gym's equations (m_c 0.5, m_p 0.1, l 0.1, g 9.8, tau 1 ms)."""
    from cosim.kernels.plant import cartpole_step

    total = 0.6
    temp = (2.0 + 0.1 * 0.1 * 0.25 * np.sin(0.3)) / total
    th_acc = (9.8 * np.sin(0.3) - np.cos(0.3) * temp) / (
        0.1 * (4 / 3 - 0.1 * np.cos(0.3) ** 2 / total))
    x_acc = temp - 0.1 * 0.1 * th_acc * np.cos(0.3) / total
    want = (0.1 - 0.2e-3, -0.2 + 1e-3 * x_acc, 0.3 + 0.5e-3, 0.5 + 1e-3 * th_acc)
    got = cartpole_step(0.1, -0.2, 0.3, 0.5, 2.0, 0.5, 0.1, 0.1, 9.8, 1e-3)
    np.testing.assert_allclose(got, want, rtol=1e-14)
    # by hand: temp = 3.33457, theta'' = (2.89610 - 3.18563) / 0.118122, x'' = temp + 0.03903
    assert th_acc == pytest.approx(-2.4511, abs=1e-4) and x_acc == pytest.approx(3.3736, abs=1e-4)


@pytest.mark.parametrize("kind", ["no_interference", "fixed"])
def test_the_nonlinear_cartpole_agrees_with_the_reference_model(kind):
    sc = load_scenario(NONLINEAR, [*SMALL, "plant.initial_state_spread=0.3"])
    res = simulate(sc, kind, episodes=EPISODES, seed=SEED, trace=True)
    ref = simulate_reference(sc, *KINDS[kind], SEED, EPISODES)
    agree(sc, res, ref)


def test_the_nonlinear_cartpole_departs_from_its_linearisation_at_large_angles():
    """From the same x(0) the two models agree near upright (|x(0)| <= 0.001: the gap after
    one step is second order) and part from 0.3 rad (sin theta != theta)."""
    linear = [f"plant.{k}={np.array(v).tolist()}" for k, v in zip(
        ("A_c", "B_c"), load_scenario(NONLINEAR).plant.cartpole.linearised(), strict=True)]
    gaps = {}
    for spread in (0.001, 0.3):
        runs = []
        for extra in ([], ["plant.dynamics=linear", *linear]):
            sc = load_scenario(NONLINEAR, ["deployment.subnetworks=4", "horizon_steps=20",
                                           "plant.measurement_noise=0", *extra,
                                           f"plant.initial_state_spread={spread}"])
            runs.append(simulate(sc, "no_interference", episodes=1, seed=2, trace=True).trace)
        np.testing.assert_array_equal(runs[0].states[:, 0], runs[1].states[:, 0])
        gaps[spread] = np.abs(runs[0].states[:, 1] - runs[1].states[:, 1]).max()
    assert 0 < gaps[0.001] < 1e-8 and gaps[0.3] > 1e-3


def test_the_nonlinear_cartpole_refuses_its_own_matrices():
    with pytest.raises(ScenarioError) as info:
        load_scenario(NONLINEAR, ["plant.A_c=[[0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], "
                                  "[0, 0, 84, 0]]", "plant.B_c=[[0], [1], [0], [-14]]"])
    assert info.value.key == "plant.A_c" and "linearisation" in info.value.message
