"""The engine's observers, its histogram bins against the log10 formula, its event streams,
its noise blocks and AR(1) step against numpy's expressions, and the CICA curve against
scipy (the numbers of whole runs: tests/test_golden.py)."""

import numpy as np
import pytest

from cosim import engine, kernels
from tests.conftest import small


def log10_bins(v, lo, hi, bins):
    """The bin of |v| by the formula: clip(floor((log10|v| - lo) bins / (hi - lo)), -1, bins)
    + 1 (0: underflow, bins + 1: overflow), counted."""
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        idx = np.floor((np.log10(np.abs(v)) - lo) * (bins / (hi - lo)))
    idx = np.clip(idx, -1, bins).astype(np.int64) + 1
    return np.bincount(idx.ravel(), minlength=bins + 2)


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
    got = np.bincount(kernels.hist_bins(edges, table, v), minlength=bins + 2)
    np.testing.assert_array_equal(got, log10_bins(v, lo, hi, bins))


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
        got = raw.lower[:, None] + raw.width[:, None] * chunk[row]  # [E, 4, N], per state
        np.testing.assert_array_equal(got, ref.at(t).transpose(1, 0, 2))


def test_compiled_ar1_update_is_the_numpy_expression():
    from cosim.episodes import ChunkedDraws
    from cosim.fading import FADING_CHUNK, ChannelState, complex_normal
    from cosim.rng import Stream, generator
    from cosim.scenario import Channel

    rng = np.random.default_rng(5)
    large = rng.uniform(1e-9, 1e-6, (2, 4, 4))
    ch = ChannelState(Channel(fading_model="ar1", doppler_hz=100.0, fading_generator="stream"),
                      large, large, 7, [0, 3], 1e-3)
    draws = ChunkedDraws([generator(7, ep, Stream.FADING) for ep in (0, 3)], FADING_CHUNK, 1,
                         lambda g: complex_normal(g, (FADING_CHUNK, 4, 4)))
    h = None
    for t in range(40):
        w = draws.row(t)
        h = w if t == 0 else ch.rho * h + ch._innovation * w
        np.testing.assert_array_equal(ch.gain_at(t), large * (h.real ** 2 + h.imag ** 2))


def test_counter_ar1_update_is_the_numpy_expression_of_its_normals():
    """The counter-based AR(1) kernel: w(t) of link l is (a + i b) / sqrt 2 of the normal pair
    at counter t L + l of the episode's FADING_COUNTER keys; h and the gains as numpy."""
    from cosim.fading import ChannelState
    from cosim.kernels.counter_rng import normals
    from cosim.rng import Stream, counter_keys
    from cosim.scenario import Channel

    rng = np.random.default_rng(5)
    large = rng.uniform(1e-9, 1e-6, (2, 4, 4))
    ch = ChannelState(Channel(fading_model="ar1", doppler_hz=100.0), large, large, 7, [0, 3],
                      1e-3)
    keys = counter_keys(7, [0, 3], Stream.FADING_COUNTER)
    h = None
    for t in range(40):
        c = np.arange(t * 16, (t + 1) * 16, dtype=np.uint64)
        w = np.stack([normals(keys[e], c) for e in range(2)])  # [E, L, 2]
        w = ((w[..., 0] / np.sqrt(2.0)) + 1j * (w[..., 1] / np.sqrt(2.0))).reshape(2, 4, 4)
        h = w if t == 0 else ch.rho * h + ch._innovation * w
        np.testing.assert_allclose(ch.gain_at(t), large * (h.real ** 2 + h.imag ** 2),
                                   rtol=1e-13, atol=0)


def test_cica_power_is_the_logistic_of_scipy_bit_for_bit():
    from scipy.special import expit

    from cosim.schemes import cica_power

    eta = np.random.default_rng(1).lognormal(3.0, 3.0, (7, 30))
    out = np.empty_like(eta)
    want = 0.8 * expit(0.12 * (eta - 56.0))  # the expression every committed result used
    np.testing.assert_array_equal(cica_power(eta, 0.12, 56.0, 0.8, out), want)
    np.testing.assert_array_equal(out, want)
    np.testing.assert_array_equal(cica_power(eta, 0.12, 56.0, 0.8), want)
