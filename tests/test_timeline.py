"""The exact timeline of the engine on a deterministic case, against a hand-written loop."""

import numpy as np
import pytest

from cosim import simulate
from cosim.plant import build_plant
from tests.conftest import small

QUIET = ["plant.measurement_noise=0", "plant.process_noise_std=0", "traffic.phase=zero",
         "deployment.subnetworks=2", "horizon_steps=12"]


def reference_costs(x0, period, steps, delivered_after=1):
    """eta(t) for a plant whose samples (every `period` ms from t=0) set the force
    `delivered_after` ms after sampling (TTI wait + control delay; 0: over [t, t+1) of the
    sampling ms itself); u = 0 until the first update and held between updates."""
    ts = 1e-3
    ac = np.array([[0, 1, 0, 0], [0, 0, -1.78, 0], [0, 0, 0, 1], [0, 0, 106.91, 0]])
    bc = np.array([0, 1.97, 0, -18.18])
    a, b = np.eye(4) + ac * ts, bc * ts
    q, r = np.diag([1.0, 10, 10, 100]), 0.1
    k = build_plant(small().plant).K[0]
    x, u, samples, etas = np.array(x0, float), 0.0, {}, []
    for t in range(steps):
        if t % period == 0:
            samples[t] = x.copy()
        if t - delivered_after in samples:
            u = -k @ samples[t - delivered_after]
        etas.append(x @ q @ x + r * u * u)
        x = a @ x + b * u
    return np.array(etas)


def test_gain_is_the_dlqr_gain_of_the_1ms_model():
    k = build_plant(small().plant).K[0]
    assert k == pytest.approx([-2.377, -9.474, -74.36, -25.01], abs=0.01)  # docs/model.md#lqr-gain


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_no_interference_cost_trajectory_equals_the_hand_computed_one(delay):
    sc = small(*QUIET, "plant.initial_state_spread=0.1", f"plant.control_delay_ms={delay}")
    res = simulate(sc, "no_interference", episodes=1, seed=5, trace=True)
    x0 = res.trace.x[0, 0], res.trace.theta[0, 0]
    assert res.trace.eta[0, 0, 0] > 0 and np.isfinite(x0).all()
    # rebuild the initial states the engine drew, then replay the timeline by hand
    from cosim.episodes import draw_setup

    init = draw_setup(sc, 5, [0]).x0[:, 0, :]
    for n in range(2):
        want = reference_costs(init[:, n], period=2, steps=12, delivered_after=delay)
        np.testing.assert_allclose(res.trace.eta[0, :, n], want, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(res.mean_lqr[0, n], want.mean(), rtol=1e-12)


@pytest.mark.parametrize("delay", [0, 1])
def test_period_four_holds_the_control_longer(delay):
    sc = small(*QUIET, "traffic.period_ms=4", f"plant.control_delay_ms={delay}")
    res = simulate(sc, "no_interference", episodes=1, seed=5, trace=True)
    from cosim.episodes import draw_setup

    init = draw_setup(sc, 5, [0]).x0[:, 0, 0]
    np.testing.assert_allclose(res.trace.eta[0, :, 0], reference_costs(init, 4, 12, delay),
                               rtol=1e-12)
    force = res.trace.force[0, :, 0]
    # new actions only at t = d, 4 + d, 8 + d (d ms after each sample); u(0) = 0 for d >= 1
    changes = [t for t in range(12) if force[t] != (force[t - 1] if t else 0.0)]
    assert changes == [delay, 4 + delay, 8 + delay]
    assert res.summary()["mean_age_ms"] == pytest.approx(delay)


@pytest.mark.parametrize("delay", [0, 1])
def test_round_robin_waits_for_its_subslot(delay):
    # N = 2, I = 1: subnetwork 1 owns TTIs 1, 3, 5...; its sample of t = 0 waits one TTI
    sc = small(*QUIET, "schemes.rr1.kind=round_robin", "schemes.rr1.subslots=1",
               f"plant.control_delay_ms={delay}")
    res = simulate(sc, "rr1", episodes=1, seed=5, trace=True)
    from cosim.episodes import draw_setup

    init = draw_setup(sc, 5, [0]).x0[:, 0, :]
    for n, wait in ((0, 0), (1, 1)):
        np.testing.assert_allclose(res.trace.eta[0, :, n],
                                   reference_costs(init[:, n], 2, 12, wait + delay), rtol=1e-12)


@pytest.mark.parametrize("delay", [0, 1])
def test_a_packet_of_a_later_subslot_acts_from_the_same_millisecond(delay):
    # N = 2, I = 2: subnetwork 0 sends in sub-slot 0, subnetwork 1 in sub-slot 1 of every TTI;
    # a packet completed in sub-slot 1 of TTI t counts as delivered in TTI t, like sub-slot 0's
    sc = small(*QUIET, "schemes.rr2.kind=round_robin", "schemes.rr2.subslots=2",
               f"plant.control_delay_ms={delay}")
    res = simulate(sc, "rr2", episodes=1, seed=5, trace=True)
    from cosim.episodes import draw_setup

    init = draw_setup(sc, 5, [0]).x0[:, 0, :]
    for n in (0, 1):
        np.testing.assert_allclose(res.trace.eta[0, :, n],
                                   reference_costs(init[:, n], 2, 12, delay), rtol=1e-12)
