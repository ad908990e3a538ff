"""Moving subnetworks (cosim/mobility.py, cosim/kernels/mobility.py, cosim/shadow_map.py):
the motion rules worked by hand, the moving large-scale gains against the static channel's
numpy formulas, the shadowing map's statistics, and runs that stay functions of
(scenario, seed, episode)."""

import math

import numpy as np
import pytest
from scipy.special import j0

from cosim import engine
from cosim.channel import link_shadowing_db, path_loss_los_db, path_loss_nlos_db
from cosim.deployment import Layout
from cosim.fading import mobile_correlation
from cosim.mobility import Motion, adjacency, los_until
from cosim.rng import Stream, counter_keys
from cosim.scenario import ScenarioError
from cosim.shadow_map import field_at, shadowing_map
from tests.conftest import small
from tests.reference import counter as ref

RD = ["deployment.mobility.model=random_direction", "deployment.mobility.speed_mps=3"]
LINE = ["deployment.mobility.model=waypoints", "deployment.mobility.speed_mps=2",
        "deployment.mobility.waypoints=[[4,10],[16,10]]",
        "deployment.mobility.waypoint_edges=[[0,1]]"]


def two_aps(*over, ap=((5.0, 5.0), (15.0, 15.0)), offset=((1.0, 0.0), (0.0, 1.0))):
    sc = small("deployment.subnetworks=2", *over)
    ap = np.array(ap)
    lay = Layout(ap=ap, sensor=ap + np.array(offset))
    return sc, Motion(sc, 7, [0], [lay])


# ---- motion by hand --------------------------------------------------------------------------
def test_random_direction_heads_for_the_centre_and_moves_v_dt():
    sc, m = two_aps(*RD)
    np.testing.assert_allclose(m.heading[0], [math.pi / 4, -3 * math.pi / 4])
    m.advance()  # 10 ms at 3 m/s: 3 cm towards (10, 10)
    step = 0.03 / math.sqrt(2)
    np.testing.assert_allclose(m.ap[0], [[5 + step, 5 + step], [15 - step, 15 - step]],
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.sensors()[0], m.ap[0] + [[1, 0], [0, 1]])  # they ride along


def test_a_wall_clamps_and_draws_the_counter_heading():
    sc, m = two_aps(*RD, ap=((2.01, 10.0), (15.0, 15.0)))
    m.heading[0, 0] = math.pi  # straight into the wall x = r = 2
    m.advance()
    assert m.ap[0, 0, 0] == 2.0 and m.ap[0, 0, 1] == 10.0
    keys = counter_keys(7, [0], Stream.MOBILITY)[0]
    u = ref.uniform(ref.word(int(keys[0]), int(keys[1]), 1 * 2 + 0))  # update 1, AP 0
    assert m.heading[0, 0] == pytest.approx(2 * math.pi * u, abs=1e-15)


def test_two_aps_that_meet_turn_round():
    sc, m = two_aps(*RD, ap=((9.0, 10.0), (11.015, 10.0)))  # 2.015 m apart, min distance 2 m
    m.heading[0] = [0.0, math.pi]  # towards each other: 1.955 m after one step
    m.advance()
    np.testing.assert_allclose(m.heading[0], [math.pi, 2 * math.pi])
    np.testing.assert_allclose(m.ap[0, :, 0], [9.0, 11.015], atol=1e-12)  # stepped back


def test_the_cell_list_finds_every_pair_closer_than_the_minimum_distance():
    """too_close through its cell list gives every-pair's answer, for points in the hall, at
    its walls, a step outside them and at the minimum distance exactly."""
    from cosim.kernels.mobility import too_close

    rng = np.random.default_rng(3)
    hall = (2.0, 2.0, 40.0, 30.0)
    for n, spread in [(300, 0.0), (60, 0.5), (2, 0.0)]:
        ap = np.column_stack([rng.uniform(hall[0] - spread, hall[2] + spread, n),
                              rng.uniform(hall[1] - spread, hall[3] + spread, n)])
        if n == 2:
            ap = np.array([[5.0, 5.0], [7.0, 5.0]])  # exactly min_d apart: close
        for min_d in (2.0, 0.7, 0.0):
            got = np.zeros(n, dtype=np.bool_)
            too_close(ap, min_d, hall, got)
            d2 = ((ap[:, None] - ap[None]) ** 2).sum(-1) + np.eye(n) * 1e18
            np.testing.assert_array_equal(got, (d2 <= min_d ** 2).any(1))
            assert n != 300 or min_d != 2.0 or 0 < got.sum() < n


def test_waypoints_walk_the_line_and_turn_at_its_end():
    sc, m = two_aps(*LINE, ap=((5.0, 10.0), (15.0, 12.0)))
    np.testing.assert_array_equal(m.target[0], [0, 1])  # the nearest waypoints first
    for _ in range(51):  # 0.51 s at 2 m/s = 1.02 m
        m.advance()
    # AP 0: 1 m to (4, 10), then its only neighbour, point 1, is the next target: 2 cm on;
    # AP 1: sqrt(1 + 4) = 2.236 m to (16, 10), so 1.02 m along that segment
    np.testing.assert_allclose(m.ap[0, 0], [4.02, 10.0], atol=1e-9)
    assert m.target[0, 0] == 1
    d = np.array([1.0, -2.0]) / math.sqrt(5.0)
    np.testing.assert_allclose(m.ap[0, 1], np.array([15.0, 12.0]) + 1.02 * d, atol=1e-9)
    for _ in range(49):
        m.advance()
    np.testing.assert_allclose(m.ap[0, 0], [5.0, 10.0], atol=1e-9)  # 1 m back along the line


def test_adjacency_and_los_threshold():
    ptr, nbr = adjacency(4, [(0, 1), (1, 2), (3, 1)])
    assert [list(nbr[ptr[i]:ptr[i + 1]]) for i in range(4)] == [[1], [0, 2, 3], [1], [1]]
    u = np.array([0.5, 0.1, 0.9])
    d = los_until(u, 0.6, 2.0, "random")
    # P_LOS(d) = exp(d ln(0.4) / 2) equals u exactly at the threshold distance
    np.testing.assert_allclose(np.exp(d * np.log(0.4) / 2.0), u)
    np.testing.assert_allclose(los_until(u, 0.6, 2.0, "threshold"), 2 * np.log(0.5) / np.log(0.4))


# ---- the large-scale gains of moving links ----------------------------------------------------
@pytest.mark.parametrize("los_mode", ["random", "threshold"])
def test_moving_large_scale_gain_equals_the_static_formulas(los_mode):
    sc = small(*RD, "deployment.subnetworks=8", f"channel.los_mode={los_mode}")
    setup = engine.draw_setup(sc, 3, [0, 1])
    m = Motion(sc, 3, [0, 1], setup.layouts)
    for _ in range(30):
        m.advance()
    got = m.large()
    ch = sc.channel
    for e in range(2):
        ap, sensor = m.ap[e], m.sensors()[e]
        d = np.maximum(np.linalg.norm(sensor[:, None] - ap[None], axis=-1), ch.min_distance_m)
        los = d < m.los_until[e]
        pl = np.where(los, path_loss_los_db(d, ch.carrier_ghz),
                      path_loss_nlos_db(d, ch.carrier_ghz))
        z_tx = field_at(m.field[e], sensor, ch.shadowing_grid_m, ch.shadowing_correlation_m)
        z_rx = field_at(m.field[e], ap, ch.shadowing_grid_m, ch.shadowing_correlation_m)
        std = np.where(los, ch.shadowing_std_db_los, ch.shadowing_std_db_nlos)
        s = link_shadowing_db(z_tx, z_rx, d, std, ch.shadowing_correlation_m)
        np.testing.assert_allclose(got[e], 10.0 ** (-(pl + s) / 10.0), rtol=1e-11)
        assert 0 < los.sum() < los.size  # both states occur


def test_shadowing_map_has_the_table_i_statistics():
    """Unit variance and correlation exp(-d / 10 m) at 5, 10, 20 m, within 4 standard errors
    over 1500 maps (a 0.5 m grid keeps the test fast; the estimator is the known-mean
    correlation, its standard error from the spread of the per-map estimates)."""
    rng = np.random.default_rng(11)
    maps = np.stack([shadowing_map((20.0, 20.0), 0.5, 10.0, rng) for _ in range(1500)])
    ms = (maps ** 2).mean(axis=(1, 2))
    assert abs(ms.mean() - 1.0) < 4 * ms.std() / np.sqrt(len(ms))
    for dist in (5.0, 10.0, 20.0):
        k = int(dist / 0.5)
        per = (maps[:, :-k, :] * maps[:, k:, :]).mean(axis=(1, 2))
        se = per.std() / np.sqrt(len(per))
        assert abs(per.mean() - np.exp(-dist / 10.0)) < 4 * se, dist
    # off the grid the interpolation keeps unit variance (the normalisation by sqrt(w'Cw))
    pts = rng.uniform(0, 20, (1500, 50, 2))
    z = np.stack([field_at(maps[i], pts[i], 0.5, 10.0) for i in range(1500)])
    assert abs((z ** 2).mean() - 1.0) < 0.03
    # node values are returned exactly at the nodes
    np.testing.assert_allclose(field_at(maps[0], np.array([[1.0, 1.5]]), 0.5, 10.0),
                               maps[0][2, 3])


@pytest.mark.parametrize("area, grid", [((20.0, 20.0), 0.1), ((31.0, 12.5), 0.25)])
def test_shadowing_map_is_the_circulant_embedding_formula(area, grid):
    """The map is Re FFT2(sqrt(lambda+ / M) (xi_0 + i xi_1)) / sigma cut to the hall, the
    embedding written as one call (the committed moving results were drawn with it): the
    same bits, though the map makes the second FFT pass only over the rows the hall keeps."""
    from scipy import fft

    from cosim.shadow_map import _amplitudes, grid_shape

    shape = grid_shape(area, grid)
    amplitude, norm = _amplitudes(shape, grid, 10.0)
    for seed in (3, 4):
        xi = np.random.default_rng(seed).standard_normal((2, *amplitude.shape))
        want = (fft.fft2(amplitude * (xi[0] + 1j * xi[1])).real / norm)[:shape[0], :shape[1]]
        got = shadowing_map(area, grid, 10.0, np.random.default_rng(seed))
        assert got.shape == shape and got.flags.c_contiguous
        np.testing.assert_array_equal(got, want)


def test_link_shadowing_is_reciprocal():
    rng = np.random.default_rng(2)
    f = shadowing_map((20.0, 20.0), 0.1, 10.0, rng)
    a, b = np.array([[3.0, 4.0]]), np.array([[12.5, 7.25]])
    d = np.linalg.norm(a - b, axis=-1)
    za, zb = field_at(f, a, 0.1, 10.0), field_at(f, b, 0.1, 10.0)
    s_ab = link_shadowing_db(za, zb, d, 7.2, 10.0)
    s_ba = link_shadowing_db(zb, za, d, 7.2, 10.0)
    np.testing.assert_array_equal(s_ab, s_ba)


# ---- fading of moving links and whole runs --------------------------------------------------
def test_moving_fading_correlation_is_akki_haber():
    x = 2 * math.pi * 3.0 * 6e9 / 299_792_458.0 * 1e-3  # 2 pi v fc / c T
    assert mobile_correlation(3.0, 6.0, 1e-3) == pytest.approx(j0(x) ** 2, rel=1e-14)
    assert mobile_correlation(3.0, 6.0, 1e-3) == pytest.approx(0.930714, abs=1e-6)


def test_a_moving_run_moves_the_channel_and_is_batch_independent():
    sc = small(*RD, "horizon_steps=120")
    one = engine.simulate(sc, "fixed", episodes=3, seed=5, batch_size=1, trace=True)
    three = engine.simulate(sc, "fixed", episodes=3, seed=5, batch_size=3, trace=True)
    np.testing.assert_array_equal(one.mean_lqr, three.mean_lqr)
    np.testing.assert_array_equal(one.trace.sinr_db, three.trace.sinr_db)
    still = engine.simulate(small("horizon_steps=120"), "fixed", episodes=3, seed=5, trace=True)
    # the same factory at t = 0 (same deployment stream), a different channel over time
    np.testing.assert_array_equal(one.ap, still.ap)
    assert not np.allclose(one.trace.sinr_db[:, 60:], still.trace.sinr_db[:, 60:],
                           equal_nan=True)


def test_static_mobility_changes_no_identity():
    base = small()
    assert "mobility" not in base.model_dict()["deployment"]
    assert "shadowing_grid_m" not in base.model_dict()["channel"]
    assert "mobility" in small(*RD).model_dict()["deployment"]


BAD = {
    "deployment.mobility.speed_mps": ["deployment.mobility.model=random_direction",
                                      "deployment.mobility.speed_mps=-1"],
    "deployment.mobility.update_ms": [*RD, "deployment.mobility.update_ms=0"],
    "deployment.mobility.model": ["deployment.mobility.model=teleport"],
    "deployment.mobility.waypoints[1]": [
        *LINE[:2], "deployment.mobility.waypoints=[[4,10],[30,10]]", LINE[3]],
    "deployment.mobility.waypoint_edges": [*LINE[:3], "deployment.mobility.waypoint_edges=[]"],
    "deployment.mobility.waypoint_edges ": [
        *LINE[:2], "deployment.mobility.waypoints=[[4,10],[16,10],[10,4]]", LINE[3]],
}


@pytest.mark.parametrize("key", list(BAD))
def test_bad_mobility_is_refused_naming_the_key(key):
    with pytest.raises(ScenarioError) as err:
        small(*BAD[key])
    assert err.value.key == key.strip()


def test_trajectory_plot_draws_the_engines_positions(tmp_path):
    from viz.plots import plot_trajectories

    sc = small(*RD, "horizon_steps=100")
    data = plot_trajectories(sc, 1, 100, tmp_path / "t.png")
    res = engine.simulate(sc, "fixed", episodes=1, seed=sc.seed, first_episode=1, trace=True)
    np.testing.assert_array_equal(data["track"][:10], res.ap_track[0])  # t = 0, 10, ..., 90
    assert data["track"].shape == (11, 6, 2)  # and the position at 100 ms
    assert (tmp_path / "t.png").stat().st_size > 10_000


@pytest.mark.parametrize("scenario", ["moving-n30", "aisles-n30"])
def test_committed_moving_scenarios_load_and_move(scenario):
    from cosim.scenario import load_scenario
    from tests.conftest import ROOT

    sc = load_scenario(ROOT / "scenarios" / f"{scenario}.yaml")
    assert sc.deployment.mobility.moving
    assert sc.model_dict()["deployment"]["mobility"]["speed_mps"] > 0


def test_trajectories_of_a_static_scenario_are_refused(capsys):
    from cosim.cli import main
    from tests.conftest import N30

    assert main(["plot", "--trajectories", str(N30)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "static" in err[0]
