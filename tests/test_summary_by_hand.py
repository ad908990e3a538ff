"""Every summary field computed by hand: from a trace (failure rate, fallen share, p99 and
median, mean SINR, histograms) and in small cases whose packet accounting is countable on
paper (delivered share, drops, backlog, age).

The hand cases use one subnetwork without interference, so its SINR is Pmax g / (k T B F)
with the gain g the episode drew, and the bits drained per TTI, b = B log2(1 + SINR) x 1 ms,
are known; the packet size is chosen from b.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cosim.engine import simulate
from cosim.episodes import draw_setup
from cosim.scenario import load_scenario

N30 = Path(__file__).resolve().parents[1] / "scenarios" / "n30.yaml"
K_B = 1.380649e-23


def hand_percentile(v: np.ndarray, q: float) -> float:
    """The q-th percentile with linear interpolation between order statistics (rank
    (n - 1) q / 100), written out."""
    s = np.sort(v)
    pos = (s.size - 1) * q / 100.0
    lo = math.floor(pos)
    hi = min(lo + 1, s.size - 1)
    return float(s[lo] + (pos - lo) * (s[hi] - s[lo]))


@pytest.fixture(scope="module")
def stressed():
    """Fixed power in a crowded hall: plants fall, packets drop, SINRs spread."""
    sc = load_scenario(N30, ["deployment.subnetworks=12", "horizon_steps=300",
                             "deployment.area_m=[12,12]", "traffic.packet_bytes=256",
                             "traffic.buffer_packets=2"])
    return sc, simulate(sc, "fixed", episodes=3, seed=7, trace=True)


def test_cost_percentiles_and_fallen_share_from_the_trace(stressed):
    sc, res = stressed
    s = res.summary()
    mean_cost = res.trace.eta.mean(axis=1).ravel()  # per-plant (1/J) sum_t eta(t)
    np.testing.assert_allclose(res.mean_lqr.ravel(), mean_cost, rtol=1e-12)
    assert s["p99_mean_lqr"] == pytest.approx(hand_percentile(mean_cost, 99), rel=1e-12)
    assert s["median_mean_lqr"] == pytest.approx(hand_percentile(mean_cost, 50), rel=1e-12)
    assert s["mean_mean_lqr"] == pytest.approx(sum(mean_cost) / len(mean_cost), rel=1e-12)
    assert s["max_mean_lqr"] == pytest.approx(max(mean_cost), rel=1e-12)
    fallen = sum(1 for c in mean_cost if c > sc.metrics.fallen_cost) / len(mean_cost)
    assert s["fallen_share"] == fallen
    assert 0 < fallen < 1  # the case has both fallen and standing plants


def test_failure_rate_from_the_trace(stressed):
    sc, res = stressed
    s = res.summary()
    tr = res.trace
    samples = tr.x.size
    p_x = np.count_nonzero(np.abs(tr.x) > sc.metrics.x_threshold_m) / samples
    p_th = np.count_nonzero(np.abs(tr.theta) > sc.metrics.theta_threshold_rad) / samples
    assert s["p_x_exceed"] == p_x and s["p_theta_exceed"] == p_th
    assert s["failure_rate"] == max(p_x, p_th)  # paper Sec. IV-C
    assert 0 < p_x != p_th > 0


def test_mean_sinr_from_the_trace(stressed):
    _, res = stressed
    db = res.trace.sinr_db[~np.isnan(res.trace.sinr_db)]  # one slot per TTI: every transmission
    assert res.summary()["mean_sinr_db"] == pytest.approx(db.mean(), rel=1e-12)
    assert res.tx_count.sum() == db.size


def test_histograms_from_the_trace(stressed):
    sc, res = stressed
    lo, hi = sc.metrics.histogram_range_log10
    bins = sc.metrics.histogram_bins
    for hist, v in ((res.hist_x, res.trace.x), (res.hist_theta, res.trace.theta)):
        want = np.zeros(bins + 2, dtype=int)
        for a in np.abs(v.ravel()):
            k = -1 if a == 0 else math.floor((math.log10(a) - lo) * bins / (hi - lo))
            want[min(max(k, -1), bins) + 1] += 1
        np.testing.assert_array_equal(hist, want)
        assert hist.sum() == v.size and np.count_nonzero(hist) > 20  # the states spread


def one_link(*overrides: str):
    """N = 1 without interference, no noises, phase 0: (scenario, bits per TTI)."""
    over = ["deployment.subnetworks=1", "horizon_steps=40", "traffic.phase=zero",
            "plant.measurement_noise=0", *overrides]
    sc = load_scenario(N30, over)
    g = draw_setup(sc, 3, [0]).gain[0, 0, 0]
    r = sc.radio
    noise_mw = K_B * r.temperature_k * r.bandwidth_hz * 10 ** (r.noise_figure_db / 10) * 1e3
    snr = 10 ** (r.p_max_dbm / 10) * g / noise_mw
    return sc, snr, r.bandwidth_hz * math.log2(1 + snr) * 1e-3


def packet_bytes_between(bits: float, lo: float, hi: float) -> int:
    """A whole number of bytes whose bits lie strictly between lo x and hi x ``bits``."""
    b = math.ceil(bits * (lo + hi) / 2 / 8)
    assert lo * bits < 8 * b < hi * bits
    return b


def test_a_packet_of_two_ttis_is_delivered_one_ms_late():
    """Packets of 1.5 TTIs' worth of bits, one every 2 ms: each takes TTIs t and t + 1, so
    every one is delivered, with age 1 ms, and half its bits wait after TTI t."""
    sc, snr, bits = one_link()
    size = packet_bytes_between(bits, 1.2, 1.8)
    sc, *_ = one_link(f"traffic.packet_bytes={size}", "traffic.period_ms=2")
    res = simulate(sc, "no_interference", episodes=1, seed=3, trace=True)
    s = res.summary()
    assert s["packets_generated"] == 20 and s["packets_delivered"] == 20
    assert s["delivered_share"] == 1.0 and s["packets_dropped"] == 0
    assert s["mean_age_ms"] == 1.0
    assert s["mean_sinr_db"] == pytest.approx(10 * math.log10(snr), rel=1e-12)
    backlog = res.trace.backlog[0, :, 0]
    np.testing.assert_allclose(backlog[0::2], 8 * size - bits, rtol=1e-9)
    np.testing.assert_array_equal(backlog[1::2], 0.0)
    force = res.trace.force[0, :, 0]
    assert force[0] == 0.0 and force[1] != 0.0  # the first force comes at t = 1


def test_a_full_buffer_drops_its_oldest_packet():
    """One packet per ms, two TTIs each, a buffer of one: every new sample pushes out the
    half-sent one, so nothing is delivered and all but the last sample are dropped."""
    sc, snr, bits = one_link()
    size = packet_bytes_between(bits, 1.2, 1.8)
    sc, *_ = one_link(f"traffic.packet_bytes={size}", "traffic.period_ms=1",
                      "traffic.buffer_packets=1")
    s = simulate(sc, "no_interference", episodes=1, seed=3).summary()
    assert s["packets_generated"] == 40 and s["packets_delivered"] == 0
    assert s["packets_dropped"] == 39 and s["delivered_share"] == 0.0
    assert s["dropped_share"] == 39 / s["packets_generated"]
    assert math.isnan(s["mean_age_ms"])


def test_a_packet_of_three_ttis_with_a_buffer_of_two():
    """Packets of about 2.5 TTIs, one per 2 ms, a buffer of two: the link serves fewer
    packets than arrive, so the buffer fills and drops. Every packet is accounted for
    (generated = delivered + dropped + still queued), no more bits are delivered than the
    link carried, and a delivered packet waited at least 2 ms."""
    sc, snr, bits = one_link()
    size = packet_bytes_between(bits, 2.2, 2.8)
    sc, *_ = one_link(f"traffic.packet_bytes={size}", "traffic.period_ms=2",
                      "traffic.buffer_packets=2")
    res = simulate(sc, "no_interference", episodes=1, seed=3, trace=True)
    s = res.summary()
    queued = math.ceil(res.trace.backlog[0, -1, 0] / (8 * size) - 1e-9)
    assert s["packets_generated"] == s["packets_delivered"] + s["packets_dropped"] + queued
    assert s["packets_dropped"] > 0 and s["packets_delivered"] > 0
    # bits are never lost while the buffer holds data: delivered packets x D <= 40 b
    assert s["packets_delivered"] * 8 * size <= 40 * bits
    # an older packet is never delivered after a newer one: ages are at least 2 ms
    assert s["mean_age_ms"] >= 2.0


def test_initial_state_and_noise_distributions():
    """x0 ~ U[-s, s] per component (s = 0.2); the process noise N(0, sigma^2): their moments
    over 400 episodes x 4 x 6 draws (KS-free: uniform std s / sqrt 3, normal std sigma)."""
    sc = load_scenario(N30, ["deployment.subnetworks=6", "plant.process_noise_std=0.01"])
    x0 = draw_setup(sc, 1, range(400)).x0
    assert np.abs(x0).max() <= 0.2 and np.abs(x0).max() > 0.199
    assert abs(x0.mean()) < 0.005 and x0.std() == pytest.approx(0.2 / math.sqrt(3), rel=0.02)
    from cosim.episodes import NoiseSource
    from cosim.rng import Stream

    w = NoiseSource(1, range(50), 6, Stream.PROCESS, "normal", 0.01).at(3)
    assert w.shape == (4, 50, 6) and w.std() == pytest.approx(0.01, rel=0.1)
    m = NoiseSource(1, range(50), 6, Stream.MEASUREMENT, "uniform", 0.05).at(0)
    assert np.abs(m).max() <= 0.05 and m.std() == pytest.approx(0.05 / math.sqrt(3), rel=0.1)
