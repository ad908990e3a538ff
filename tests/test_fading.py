"""The channel over time (cosim/fading.py): block and AR(1) Rayleigh fading."""

import math

import numpy as np
import pytest
from scipy.special import j0

from cosim.fading import ChannelState, jakes_correlation
from cosim.scenario import Channel
from tests.reference import counter as ref


def state(episodes, n=3, **cfg) -> ChannelState:
    ones = np.ones((len(episodes), n, n))
    return ChannelState(Channel(**cfg), ones, 0.5 * ones, seed=1, episodes=episodes, tti_s=1e-3)


def test_static_fading_is_the_setup_gain_and_never_changes():
    s = state([0, 1])
    np.testing.assert_array_equal(s.gain_at(0), 0.5)
    assert all(s.gain_at(t) is None for t in range(1, 50))


def test_block_fading_has_unit_mean_and_follows_its_blocks():
    src = state([0, 1], fading_model="block", fading_coherence_ms=5)
    gains = [src.gain_at(t) for t in range(5000)]
    assert gains[0].shape == (2, 3, 3)
    assert all(g is None for t, g in enumerate(gains) if t % 5)
    assert not np.array_equal(gains[0], gains[5])
    many = np.stack([g for g in gains[10:] if g is not None])
    assert many.mean() == pytest.approx(1.0, rel=0.05)  # E|h|^2 = 1 for h ~ CN(0, 1)
    assert np.mean(many < 0.1) == pytest.approx(1 - math.exp(-0.1), abs=0.01)  # Exp(1) CDF
    one = state([1], fading_model="block", fading_coherence_ms=5)
    np.testing.assert_array_equal(one.gain_at(0)[0], gains[0][1])


def test_jakes_correlation_of_the_authors_setting():
    # 3 m/s at 10 GHz: f_d = v fc / c = 100 Hz; T = 1 ms -> rho = J0(0.2 pi) = 0.9037
    assert jakes_correlation(100.0, 1e-3) == pytest.approx(0.9037, abs=1e-4)
    assert jakes_correlation(100.0, 1e-3) == pytest.approx(j0(2 * math.pi * 0.1))


def test_ar1_fading_has_unit_power_and_lag_one_correlation_rho():
    steps = 6000
    src = state([0, 1, 2], n=4, fading_model="ar1", doppler_hz=100.0)
    rho = src.rho
    h = []
    for t in range(steps):
        src.gain_at(t)
        h.append(src.h.copy())
    h = np.stack(h)  # [t, e, m, n] complex
    p = np.abs(h) ** 2
    # 48 links x 6000 steps, correlated in time: mean within a few % of 1
    assert p.mean() == pytest.approx(1.0, abs=0.05)
    lag1 = np.mean(h[1:] * np.conj(h[:-1])) / np.mean(np.abs(h) ** 2)
    assert lag1.real == pytest.approx(rho, abs=0.01)
    assert abs(lag1.imag) < 0.01
    # |h|^2 is Exp(1) marginally
    assert np.mean(p < 0.1) == pytest.approx(1 - math.exp(-0.1), abs=0.015)


def test_counter_ar1_follows_the_recursion_on_the_plain_python_normals():
    # h(0) = w(0), h(t) = rho h(t-1) + sqrt(1 - rho^2) w(t), w = (a + i b) / sqrt 2 with
    # (a, b) the transcribed normal pair of counter t L + l, every link (redone ones too)
    src = state([0, 2], n=5, fading_model="ar1", doppler_hz=60.0)
    keys, links = src._keys, 25
    rho, q = src.rho, math.sqrt(1 - src.rho ** 2)
    h = np.zeros((2, links), dtype=complex)
    redone = 0
    for t in range(30):
        gain = src.gain_at(t)
        for e in range(2):
            for lk in range(links):
                c = t * links + lk
                a, b = ref.normal_pair(keys[e], c)
                w = complex(a / math.sqrt(2.0), b / math.sqrt(2.0))
                h[e, lk] = w if t == 0 else rho * h[e, lk] + q * w
                word = ref.word(int(keys[e, 0]), int(keys[e, 1]), c)
                redone += not (ref.in_rectangle(word & 0xFFFFFFFF)
                               and ref.in_rectangle(word >> 32))
        np.testing.assert_allclose(src.h.reshape(2, links), h, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(gain.reshape(2, links), np.abs(h) ** 2, rtol=1e-12)
    assert redone > 0  # some links took the exact (slow) path


def test_ar1_fading_changes_every_tti_and_is_batch_independent():
    both = state([0, 1], fading_model="ar1", doppler_hz=60.0)
    alone = state([1], fading_model="ar1", doppler_hz=60.0)
    for t in range(40):
        g2, g1 = both.gain_at(t), alone.gain_at(t)
        assert g2 is not None
        np.testing.assert_array_equal(g2[1], g1[0])


def test_legacy_coherence_alone_means_block_fading(tmp_path):
    """A scenario saved before ``channel.fading_model`` existed, with only
    ``fading_coherence_ms: k > 0``, loads as block fading of k TTIs (and gives the same run
    as the explicit model); k = 0 stays static."""
    import yaml

    from cosim.engine import simulate
    from cosim.scenario import load_scenario
    from tests.conftest import N30

    data = yaml.safe_load(N30.read_text())
    del data["channel"]["fading_model"]
    data["channel"]["fading_coherence_ms"] = 5
    old = tmp_path / "old.yaml"
    old.write_text(yaml.safe_dump(data))
    over = ["deployment.subnetworks=4", "horizon_steps=60"]
    from cosim.scenario.compat import OldKeyWarning

    with pytest.warns(OldKeyWarning, match="fading_coherence_ms without channel.fading_model"):
        sc = load_scenario(old, over)
    assert sc.channel.fading_model == "block" and sc.channel.fading_coherence_ms == 5
    new = load_scenario(N30, [*over, "channel.fading_model=block", "channel.fading_coherence_ms=5"])
    a = simulate(sc, "fixed", episodes=1, seed=2, trace=True).trace.sinr_db
    b = simulate(new, "fixed", episodes=1, seed=2, trace=True).trace.sinr_db
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a[0, 4], a[0, 5])  # the gains moved at t = 5
    np.testing.assert_array_equal(a[0, 0], a[0, 4])
    data["channel"]["fading_coherence_ms"] = 0
    old.write_text(yaml.safe_dump(data))
    assert load_scenario(old, over).channel.fading_model == "static"


def test_counter_ar1_kernel_equals_the_normal_pairs_over_many_blocks():
    """The AR(1) kernel (blocks of AR1_BLOCK links, the missed halves settled by the second
    look or the whole sampler) against the recursion on ``normals`` (normal_pair, link by
    link) over 3 episodes x 90,000 links (44 blocks each, the last one short) and 4 TTIs:
    the same bits for h and the gains."""
    from cosim.kernels.counter_rng import normals
    from cosim.kernels.fading import AR1_BLOCK

    n = 300
    links = n * n
    assert links % AR1_BLOCK and links > 40 * AR1_BLOCK
    large = np.random.default_rng(5).random((3, n, n))
    src = ChannelState(Channel(fading_model="ar1", doppler_hz=60.0), large, large, seed=4,
                       episodes=[0, 3, 7], tti_s=1e-3)
    rho, q, s = src.rho, math.sqrt(1 - src.rho ** 2), 1 / math.sqrt(2.0)
    hr, hi = np.zeros((3, links)), np.zeros((3, links))
    for t in range(4):
        gain = src.gain_at(t).reshape(3, links)
        for e in range(3):
            z = normals(src._keys[e], np.arange(t * links, (t + 1) * links, dtype=np.uint64))
            r, qq = (rho, q) if t else (0.0, 1.0)
            hr[e] = r * hr[e] + qq * (z[:, 0] * s)
            hi[e] = r * hi[e] + qq * (z[:, 1] * s)
        h = src.h.reshape(3, links)
        np.testing.assert_array_equal(h.real, hr)
        np.testing.assert_array_equal(h.imag, hi)
        np.testing.assert_array_equal(gain, large.reshape(3, links) * (hr * hr + hi * hi))
