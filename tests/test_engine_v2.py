"""The compiled engine (cosim.engine) against the previous numpy engine (cosim.engine_v1),
its histogram bins against the log10 formula, and its event streams."""

import numpy as np
import pytest

from cosim import engine, engine_v1, kernels
from cosim.metrics import LogHistogram
from tests.conftest import small


def assert_same_run(a, b):
    np.testing.assert_allclose(b.mean_lqr, a.mean_lqr, rtol=1e-12, atol=0)
    for field in ("exceed_x", "exceed_theta", "tx_count", "updates", "generated", "delivered",
                  "dropped", "hist_x", "hist_theta"):
        np.testing.assert_array_equal(getattr(b, field), getattr(a, field), err_msg=field)
    np.testing.assert_allclose(b.age_sum, a.age_sum, rtol=0, atol=0)
    np.testing.assert_allclose(b.sinr_db_sum, a.sinr_db_sum, rtol=1e-12)
    assert b.summary()["p99_mean_lqr"] == pytest.approx(a.summary()["p99_mean_lqr"], rel=1e-12)


@pytest.mark.parametrize("scheme", ["no_interference", "fixed", "rr5", "cica", "mpr"])
@pytest.mark.parametrize("delay", [0, 1])
def test_compiled_engine_matches_the_previous_one(scheme, delay):
    sc = small("horizon_steps=250", f"plant.control_delay_ms={delay}")
    assert_same_run(engine_v1.simulate(sc, scheme, episodes=3, seed=8),
                    engine.simulate(sc, scheme, episodes=3, seed=8))


@pytest.mark.parametrize("scheme", ["fixed", "rr10", "cica", "mpr"])
def test_compiled_engine_matches_with_moving_channel_noise_and_delay(scheme):
    sc = small("horizon_steps=200", "plant.control_delay_ms=2", "plant.process_noise_std=0.01",
               "plant.wrap_angle=true", "channel.fading_model=ar1", "channel.doppler_hz=100",
               "traffic.buffer_packets=2", "schemes.cica.cost_source=controller")
    assert_same_run(engine_v1.simulate(sc, scheme, episodes=2, seed=3),
                    engine.simulate(sc, scheme, episodes=2, seed=3))


@pytest.mark.parametrize("scheme", ["fixed", "rr5"])
def test_traces_match_the_previous_engine(scheme):
    sc = small("horizon_steps=120", "channel.fading_model=block", "channel.fading_coherence_ms=9")
    a = engine_v1.simulate(sc, scheme, episodes=2, seed=6, trace=True).trace
    b = engine.simulate(sc, scheme, episodes=2, seed=6, trace=True).trace
    for field in ("eta", "x", "theta", "force", "power_mw", "backlog"):
        np.testing.assert_allclose(getattr(b, field), getattr(a, field), rtol=1e-12, atol=0,
                                   err_msg=field)
    np.testing.assert_array_equal(np.isnan(b.sinr_db), np.isnan(a.sinr_db))
    np.testing.assert_allclose(b.sinr_db, a.sinr_db, rtol=1e-12)


def test_trace_and_progress_only_observe():
    sc = small("horizon_steps=150")
    seen = []
    plain = engine.simulate(sc, "cica", episodes=2, seed=2)
    observed = engine.simulate(sc, "cica", episodes=2, seed=2, trace=True, progress=seen.append)
    np.testing.assert_array_equal(plain.mean_lqr, observed.mean_lqr)
    assert sum(seen) == pytest.approx(2.0)
    np.testing.assert_allclose(observed.trace.eta.mean(axis=1), observed.mean_lqr, rtol=1e-12)


@pytest.mark.parametrize("lo,hi,bins", [(-4.0, 3.0, 140), (-4.0, 3.0, 120), (-2.5, 1.0, 7),
                                        (-6.0, 2.0, 1000)])
def test_histogram_bins_equal_the_log10_formula(lo, hi, bins):
    edges = kernels.histogram_edges(lo, hi, bins)
    table = kernels.histogram_table(edges)
    rng = np.random.default_rng(0)
    v = rng.standard_normal(200_000) * 10.0 ** rng.uniform(lo - 2, hi + 2, 200_000)
    # the edges themselves and their neighbouring doubles: ties go where the formula puts them
    v = np.concatenate([v, edges, -edges, np.nextafter(edges, 0), np.nextafter(edges, np.inf),
                        10.0 ** (lo + np.arange(bins + 1) * (hi - lo) / bins),
                        [0.0, -0.0, np.inf, -np.inf, 5e-324, 1e308]])
    ref = LogHistogram(lo, hi, bins)
    with np.errstate(over="ignore"):
        ref.add(v)
    got = np.bincount(kernels.hist_bins(edges, table, v), minlength=bins + 2)
    np.testing.assert_array_equal(got, ref.counts)


def test_streams_wait_on_each_other():
    """One millisecond's order as an observer on the same events sees it (d = 0, rr5):
    sampled -> sensed -> five sub-slots -> tti_done -> decided -> costed."""
    from cosim.schemes import make_scheme

    sc = small("horizon_steps=3", "deployment.subnetworks=2")
    spec = sc.scheme("rr5")
    sim = engine.BatchSimulation(sc, make_scheme(spec.name, spec.kind, spec.params), 1, [0])
    log = []

    def watcher(name):
        def observe(s):
            while True:
                yield getattr(s, name).event
                log.append((s.env.now, name))
        return observe

    names = ("sampled", "sensed", "slot", "tti_done", "decided", "costed")
    sim.run(observers=[watcher(n) for n in names])
    first_ms = [entry for entry in log if entry[0] < 5]
    assert [n for _, n in first_ms] == ["sampled", "sensed", "slot", "slot", "slot", "slot",
                                        "slot", "tti_done", "decided", "costed"]
    assert [t for t, _ in first_ms] == [0, 0, 0, 1, 2, 3, 4, 4, 4, 4]


def test_raw_uniform_blocks_are_numpys_uniform_draws():
    from cosim.episodes import NoiseSource, UniformBlocks
    from cosim.rng import Stream

    ref = NoiseSource(4, [3, 7], 5, Stream.MEASUREMENT, "uniform", 0.05)
    raw = UniformBlocks(4, [3, 7], 5, Stream.MEASUREMENT, 0.05)  # 25 steps a refill
    for t in (0, 1, 24, 25, 26, 249, 250, 600, 601):
        chunk, row = raw.block(t)
        got = raw.lower + raw.width * chunk[row]  # [E, 4, N]
        np.testing.assert_array_equal(got, ref.at(t).transpose(1, 0, 2))


def test_compiled_ar1_update_is_the_numpy_expression():
    from cosim.episodes import ChunkedDraws
    from cosim.fading import FADING_CHUNK, ChannelState, complex_normal
    from cosim.rng import Stream, generator
    from cosim.scenario import Channel

    rng = np.random.default_rng(5)
    large = rng.uniform(1e-9, 1e-6, (2, 4, 4))
    ch = ChannelState(Channel(fading_model="ar1", doppler_hz=100.0), large, large, 7, [0, 3],
                      1e-3)
    draws = ChunkedDraws([generator(7, ep, Stream.FADING) for ep in (0, 3)], FADING_CHUNK, 1,
                         lambda g: complex_normal(g, (FADING_CHUNK, 4, 4)))
    h = None
    for t in range(40):
        w = draws.row(t)
        h = w if t == 0 else ch.rho * h + ch._innovation * w
        np.testing.assert_array_equal(ch.gain_at(t), large * (h.real ** 2 + h.imag ** 2))


def test_cica_power_is_the_logistic_of_scipy_bit_for_bit():
    from scipy.special import expit

    from cosim.schemes import cica_power

    eta = np.random.default_rng(1).lognormal(3.0, 3.0, (7, 30))
    out = np.empty_like(eta)
    want = 0.8 * expit(0.12 * (eta - 56.0))  # the expression engine v1's results used
    np.testing.assert_array_equal(cica_power(eta, 0.12, 56.0, 0.8, out), want)
    np.testing.assert_array_equal(out, want)
    np.testing.assert_array_equal(cica_power(eta, 0.12, 56.0, 0.8), want)
