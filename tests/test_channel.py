import math

import numpy as np
import pytest

from cosim.channel import (
    correlated_field,
    gain_matrix,
    link_shadowing_db,
    los_probability,
    path_loss_los_db,
    path_loss_nlos_db,
)
from cosim.deployment import Layout, PlacementError, place
from cosim.rng import Stream, generator
from cosim.scenario import Channel, Deployment


def test_los_path_loss_at_1_and_10_m():
    # TR 38.901 InF LOS: 31.84 + 21.5 log10(d) + 19 log10(6)
    assert path_loss_los_db(np.array(1.0), 6.0) == pytest.approx(31.84 + 19 * math.log10(6))
    assert path_loss_los_db(np.array(10.0), 6.0) == pytest.approx(31.84 + 21.5 + 14.7845, abs=1e-3)


def test_nlos_path_loss_takes_the_largest_branch():
    fc = 6.0
    # at 1 m: LOS 46.62, SL 48.56, DL 34.16 -> SL
    assert path_loss_nlos_db(np.array(1.0), fc) == pytest.approx(33 + 20 * math.log10(6))
    # at 10 m: LOS 68.12, SL 74.06, DL 69.86 -> SL
    assert path_loss_nlos_db(np.array(10.0), fc) == pytest.approx(33 + 25.5 + 20 * math.log10(6))
    # at 100 m: DL branch wins: 18.6 + 71.4 + 15.563
    assert path_loss_nlos_db(np.array(100.0), fc) == pytest.approx(18.6 + 71.4 + 15.5630, abs=1e-3)
    d = np.linspace(0.5, 50, 200)
    assert np.all(path_loss_nlos_db(d, fc) >= path_loss_los_db(d, fc))


def test_los_probability_inf_dl():
    # exp(d ln(1 - 0.6) / 2): 1 at 0 m, 0.4 at 2 m, 0.16 at 4 m
    assert los_probability(np.array(0.0), 0.6, 2.0) == pytest.approx(1.0)
    assert los_probability(np.array(2.0), 0.6, 2.0) == pytest.approx(0.4)
    assert los_probability(np.array(4.0), 0.6, 2.0) == pytest.approx(0.16)


def test_link_shadowing_std_is_sigma_times_one_minus_rho():
    # a 5 m link: Z at both ends from the field, S = sigma (1-rho)/(sqrt2 sqrt(1+rho)) (Za+Zb)
    rng = np.random.default_rng(0)
    pts = np.array([[0.0, 0.0], [5.0, 0.0]])
    s = np.array([link_shadowing_db(z[:1], z[1:], np.array([[5.0]]), np.array(7.2), 10.0)[0, 0]
                  for z in (correlated_field(pts, 10.0, rng) for _ in range(20000))])
    assert np.std(s) == pytest.approx(7.2 * (1 - math.exp(-0.5)), rel=0.03)
    assert abs(np.mean(s)) < 0.05


def test_gain_matrix_without_shadowing_and_fading_is_the_path_loss():
    layout = Layout(ap=np.array([[5.0, 5.0], [15.0, 5.0]]),
                    sensor=np.array([[6.0, 5.0], [15.0, 7.0]]))
    cfg = Channel(los_mode="threshold", shadowing_std_db_los=0.0, shadowing_std_db_nlos=0.0,
                  fading="none")
    g = gain_matrix(layout, cfg, np.random.default_rng(0))
    # sensor 0 -> AP 0 at 1 m: P_LOS = 0.63 > 0.5, LOS
    assert 10 * np.log10(g[0, 0]) == pytest.approx(-path_loss_los_db(np.array(1.0), 6.0))
    # sensor 1 -> AP 0 at sqrt(104) m: NLOS
    d = math.sqrt(100 + 4)
    assert 10 * np.log10(g[1, 0]) == pytest.approx(-path_loss_nlos_db(np.array(d), 6.0))


def test_placement_respects_distances():
    cfg = Deployment(subnetworks=35)
    lay = place(cfg, generator(3, 0, Stream.DEPLOYMENT))
    d = np.linalg.norm(lay.ap[:, None] - lay.ap[None], axis=-1) + np.eye(35) * 99
    assert d.min() >= 2.0
    assert np.all((lay.ap >= 2.0) & (lay.ap <= 18.0))
    r = np.linalg.norm(lay.sensor - lay.ap, axis=1)
    assert np.all((r >= 0.5) & (r <= 2.0))


def test_placement_gives_up_instead_of_hanging():
    cfg = Deployment(subnetworks=90, placement_attempts=3000)
    with pytest.raises(PlacementError, match="too dense"):
        place(cfg, np.random.default_rng(0))
