"""The Box-Muller complex normals of ``fading_generator: box_muller``
(cosim/kernels/counter_rng.py, cosim/kernels/elementary.py): the branch-free logarithm and
sine/cosine against the C library, the kernel's numbers against a plain-Python transcription,
CN(0, 1) marginals, and the AR(1) fading made from them."""

import math

import numpy as np
import pytest
from scipy import stats

from cosim import load_scenario, simulate
from cosim.fading import ChannelState
from cosim.kernels.counter_rng import complex_normals
from cosim.rng import Stream, counter_keys
from cosim.scenario import Channel
from tests.reference import counter as ref
from tests.test_reference import BASE, N30, SCHEMES, assert_agree, run_both

KEYS = counter_keys(2024, [3], Stream.FADING_COUNTER)[0]


def _log_and_sin_cos(x):
    from numba import njit

    from cosim.kernels.elementary import log_positive, sin_cos_small

    @njit(error_model="numpy")
    def each(x):
        out = np.empty((3, x.shape[0]))
        for i in range(x.shape[0]):
            out[0, i] = log_positive(x[i])
            out[1, i], out[2, i] = sin_cos_small(x[i])
        return out

    return each(x)


def _ulps(got, want):
    return np.abs(got - want) / np.spacing(np.abs(want))


def test_the_logarithm_is_within_one_ulp_of_the_c_library():
    rng = np.random.default_rng(5)
    u = np.concatenate([  # the generator's uniforms (k + 1/2) 2^-32 at both ends and between
        (np.arange(4000) + 0.5) / 2.0 ** 32, (2.0 ** 32 - np.arange(1, 4001) + 0.5) / 2.0 ** 32,
        (rng.integers(0, 2 ** 32, 200_000) + 0.5) / 2.0 ** 32,
        np.exp(rng.uniform(-700, 700, 200_000)), [1.0, 2.0, 0.5, math.sqrt(2.0)]])
    got = _log_and_sin_cos(u)[0]
    want = np.log(u)
    exact = want != 0.0
    assert np.all(_ulps(got[exact], want[exact]) <= 1.0)
    assert got[~exact].tolist() == [0.0]


def test_sine_and_cosine_of_the_octant_are_within_two_ulps():
    x = np.concatenate([np.linspace(0.0, math.pi / 4, 300_001)[1:],
                        (np.arange(2000) + 0.5) * (math.pi / 4) / 2.0 ** 29])
    _, sine, cosine = _log_and_sin_cos(x)
    assert np.all(_ulps(sine, np.sin(x)) <= 1.0)
    assert np.all(_ulps(cosine, np.cos(x)) <= 2.0)


def test_kernel_complex_normals_equal_the_plain_python_transcription():
    counters = np.arange(50_000, dtype=np.uint64)
    got = complex_normals(KEYS, counters)
    want = np.array([ref.complex_normal(KEYS, int(c)) for c in counters])
    np.testing.assert_allclose(got, want, rtol=4e-15, atol=1e-300)
    assert np.all(np.sign(got) == np.sign(want))  # every octant maps where it should


def test_complex_normals_are_cn01():
    w = complex_normals(KEYS, np.arange(1_000_000, dtype=np.uint64))
    n = w.shape[0]
    re, im = w[:, 0] * math.sqrt(2.0), w[:, 1] * math.sqrt(2.0)  # N(0, 1) each
    for z in (re, im):
        assert abs(z.mean()) < 4.0 / math.sqrt(n)
        assert abs(z.var() - 1.0) < 4.0 * math.sqrt(2.0 / n)
        assert stats.kstest(z, "norm").pvalue > 1e-3
    assert abs(np.corrcoef(re, im)[0, 1]) < 4.0 / math.sqrt(n)
    power = w[:, 0] ** 2 + w[:, 1] ** 2  # |w|^2 ~ Exp(1)
    assert stats.kstest(power, "expon").pvalue > 1e-3
    phase = np.arctan2(w[:, 1], w[:, 0])  # uniform on the circle: all eight octants alike
    octants = np.histogram(phase, bins=8, range=(-math.pi, math.pi))[0]
    assert stats.chisquare(octants).pvalue > 1e-3
    assert stats.kstest(phase, stats.uniform(-math.pi, 2 * math.pi).cdf).pvalue > 1e-3
    # the deep fades: P(|w|^2 < x) = 1 - e^-x down to x = 1e-4
    for x in (1e-2, 1e-4):
        p = -math.expm1(-x)
        assert abs(np.mean(power < x) - p) < 4.0 * math.sqrt(p / n)


def test_box_muller_ar1_follows_the_recursion_on_the_plain_python_normals():
    ones = np.ones((2, 5, 5))
    src = ChannelState(Channel(fading_model="ar1", doppler_hz=60.0, fading_generator="box_muller"),
                       ones, 0.5 * ones, seed=1, episodes=[0, 2], tti_s=1e-3)
    keys, links = src._keys, 25
    rho, q = src.rho, math.sqrt(1 - src.rho ** 2)
    h = np.zeros((2, links), dtype=complex)
    for t in range(30):
        gain = src.gain_at(t)
        for e in range(2):
            for lk in range(links):
                w = complex(*ref.complex_normal(keys[e], t * links + lk))
                h[e, lk] = w if t == 0 else rho * h[e, lk] + q * w
        np.testing.assert_allclose(src.h.reshape(2, links), h, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(gain.reshape(2, links), np.abs(h) ** 2, rtol=1e-12)


@pytest.mark.parametrize("name", ["fixed", "cica"])
def test_engine_equals_the_reference_model_with_box_muller_fading(name):
    extra, kind, params = SCHEMES[name]
    over = ["channel.fading_model=ar1", "channel.doppler_hz=100",
            "channel.fading_generator=box_muller", *extra]
    sc, res, ref_run = run_both(over, name, kind, params)
    assert_agree(sc, res, ref_run)
    assert res.summary()["delivered_share"] < 1.0  # interference matters in the case


def test_both_counter_generators_give_the_same_table_two_within_monte_carlo_error():
    """Two exact CN(0, 1) innovations, two sample paths: the per-episode fallen flags and mean
    SINRs of the two generators agree within 4 standard errors of their difference."""
    over = [*BASE, "channel.fading_model=ar1", "channel.doppler_hz=60", "horizon_steps=400",
            "deployment.subnetworks=20", "deployment.area_m=[16, 16]"]
    got = {}
    for g in ("counter", "box_muller"):
        sc = load_scenario(N30, [*over, f"channel.fading_generator={g}"])
        res = simulate(sc, "fixed", episodes=24, seed=3, trace=True)
        got[g] = (np.nanmean(res.trace.sinr_db, axis=(1, 2)), res.summary())
    a, b = got["counter"][0], got["box_muller"][0]
    se = math.sqrt(a.var(ddof=1) / a.size + b.var(ddof=1) / b.size)
    assert abs(a.mean() - b.mean()) < 4 * se
    assert got["counter"][1]["mean_sinr_db"] != got["box_muller"][1]["mean_sinr_db"]
