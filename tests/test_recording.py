"""Rerun recordings: round trip of the logged values, the CLI flags, the viewer command."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cosim import simulate
from cosim.cli import main
from cosim.commands.view import viewer_command
from cosim.recording import (
    AOI,
    DENSE,
    RecordingError,
    check_rrd,
    entity_path,
    power_colours,
    power_dbm,
    read_series,
    record,
)
from tests.conftest import N30, ROOT, small

TINY = ["--set", "deployment.subnetworks=4", "--set", "horizon_steps=120", "--no-progress"]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """Two schemes, two episodes each, of a 6-subnetwork 300-step scenario, recorded."""
    sc = small()
    results = [simulate(sc, s, episodes=2, seed=3, trace=True) for s in ("cica", "rr5")]
    path = tmp_path_factory.mktemp("rec") / "small.rrd"
    info = record(path, sc, results)
    return sc, results, path, info


def test_recording_round_trip_equals_trace(recorded):
    sc, results, path, info = recorded
    assert info.recorded == [("cica", 0), ("cica", 1), ("rr5", 0), ("rr5", 1)]
    series = read_series(path)
    steps, n_sub = sc.horizon_steps, sc.deployment.subnetworks
    for res in results:
        tr = res.trace
        for i, ep in enumerate(res.episodes):
            for n in range(n_sub):
                base = entity_path(res.scheme, int(ep), "subnet", n)
                for leaf, field in DENSE.items():
                    t, v = series[f"{base}/{leaf}"]
                    np.testing.assert_array_equal(t, np.arange(steps))  # sim_time in ms
                    np.testing.assert_array_equal(v, getattr(tr, field)[i, :, n])
                tx = tr.power_mw[i, :, n] > 0
                t, v = series[f"{base}/power_dbm"]
                np.testing.assert_array_equal(t, np.flatnonzero(tx))  # silent TTIs: no row
                np.testing.assert_allclose(v, 10 * np.log10(tr.power_mw[i, tx, n]), rtol=0,
                                           atol=1e-12)
                t, v = series[f"{base}/sinr_db"]
                np.testing.assert_array_equal(t, np.flatnonzero(tx))
                np.testing.assert_array_equal(v, tr.sinr_db[i, tx, n])
                for leaf, field in AOI.items():  # the ages of information, every step
                    t, v = series[f"{base}/{leaf}"]
                    np.testing.assert_array_equal(t, np.arange(steps))
                    np.testing.assert_array_equal(v, getattr(tr, field)[i, :, n])
    # every subnet of every recorded episode, 9 quantities each, and nothing else scalar
    assert len(series) == len(info.recorded) * n_sub * (len(DENSE) + 2 + len(AOI))
    assert [k for k in series if "/subnet/" not in k] == []


def test_entity_paths_are_readable():
    assert entity_path("cica", 0, "subnet", 7, "theta") == "/cica/ep0/subnet/07/theta"
    assert entity_path("rr10", 12, "layout") == "/rr10/ep12/layout"


def test_cica_transmits_below_pmax_and_colours_follow_power(recorded):
    sc, results, _, info = recorded
    lo, hi = info.power_range_dbm
    assert hi == sc.radio.p_max_dbm and lo < hi
    dbm = power_dbm(results[0].trace.power_mw)
    assert np.nanmax(dbm) <= hi + 1e-9 and np.nanmin(dbm) >= lo - 1e-9
    # CICA really transmits below Pmax: at healthy plants' costs (eta << eta0 = 56) its power
    # is Pmax expit(k (eta - eta0)), tens of dB down, and each traced power is that curve at
    # the cost the scheme saw (eta(t - 1), delay 0; eta(-1) = x(0)'Q x(0) at t = 0)
    tr = results[0].trace
    sent = tr.power_mw > 0
    assert np.count_nonzero(dbm[sent] < sc.radio.p_max_dbm - 10) > 0.5 * sent.sum()
    seen = np.concatenate([tr.eta[:, :1] * np.nan, tr.eta[:, :-1]], axis=1)
    k, eta0 = 0.12, 56.0  # the scenario file's CICA
    want = 1.0 / (1.0 + np.exp(-k * (seen - eta0)))
    np.testing.assert_allclose(tr.power_mw[:, 1:][sent[:, 1:]], want[:, 1:][sent[:, 1:]],
                               rtol=1e-12)
    series = read_series(recorded[2])
    t, v = series[f"{entity_path('cica', 0, 'subnet', 0)}/power_dbm"]
    np.testing.assert_allclose(v, 10 * np.log10(tr.power_mw[0, t, 0]), atol=1e-12)
    assert v.min() < hi - 10  # the recording holds the low powers too
    c = power_colours(np.array([lo, hi, np.nan]), lo, hi)
    assert c.dtype == np.uint8 and c.shape == (3, 4)
    assert c[0].tolist() != c[1].tolist() and c[2, 0] == c[2, 1] == c[2, 2]  # silent: grey


def test_record_refuses_untraced_results(tmp_path):
    sc = small()
    res = simulate(sc, "fixed", episodes=1, seed=1)
    with pytest.raises(ValueError, match="trace=True"):
        record(tmp_path / "x.rrd", sc, [res])
    assert list(tmp_path.iterdir()) == []


def test_check_rrd_errors(tmp_path, recorded):
    path = recorded[2]
    assert len(check_rrd(path)) == 1
    with pytest.raises(RecordingError, match="no such recording"):
        check_rrd(tmp_path / "missing.rrd")
    bad = tmp_path / "bad.rrd"
    bad.write_text("not a recording\n")
    with pytest.raises(RecordingError, match="not a readable Rerun"):
        check_rrd(bad)
    cut = tmp_path / "cut.rrd"
    cut.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(RecordingError):
        check_rrd(cut)


def test_run_record_flag_writes_recording(tmp_path, capsys):
    out, rrd = tmp_path / "run", tmp_path / "rec.rrd"
    code = main(["run", str(N30), "--episodes", "3", "--schemes", "cica,fixed", "--seed", "5",
                 "--out", str(out), "--record", str(rrd), "--record-episodes", "2", *TINY])
    assert code == 0
    assert "cosim view" in capsys.readouterr().out
    series = read_series(rrd)
    recorded = {tuple(k.split("/")[1:3]) for k in series}
    assert recorded == {(s, f"ep{e}") for s in ("cica", "fixed") for e in (0, 1)}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["recording"] == {"file": str(rrd), "episodes": 2}
    # the recorded episodes are the main run's episodes: same mean LQR cost
    t, eta = series["/cica/ep1/subnet/03/eta"]
    cica = next(r for r in summary["schemes"] if r["scheme"] == "cica")
    assert len(t) == 120 and cica["episodes"] == 3
    import pandas as pd

    df = pd.read_csv(out / "mean_lqr.csv")
    ref = df[(df.scheme == "cica") & (df.episode == 1) & (df.plant == 3)].mean_lqr.item()
    assert eta.mean() == pytest.approx(ref, rel=1e-12)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("flags, message", [
    (["--record-episodes", "2"], "give --record"),
    (["--record", "x.txt"], "should end in .rrd"),
    (["--record", "{tmp}/r.rrd", "--record-episodes", "9"], "more than the 3 episodes"),
])
def test_run_record_flag_errors(tmp_path, capsys, flags, message):
    flags = [f.replace("{tmp}", str(tmp_path)) for f in flags]
    code = main(["run", str(N30), "--episodes", "3", "--schemes", "fixed",
                 "--out", str(tmp_path / "run"), *flags, *TINY])
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "run").exists()


def test_view_errors_are_one_line(tmp_path, capsys, monkeypatch, recorded):
    bad = tmp_path / "bad.rrd"
    bad.write_bytes(b"\x00" * 64)
    for f, message in ((tmp_path / "none.rrd", "no such recording"),
                       (bad, "not a readable Rerun")):
        assert main(["view", str(f)]) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    assert main(["view", str(recorded[2])]) == 2
    err = capsys.readouterr().err
    assert "--web" in err and len(err.strip().splitlines()) == 1
    assert main(["view", str(recorded[2]), "--web", "--dry-run", "--port", "9123"]) == 0
    assert "--serve-web --web-viewer-port 9123" in capsys.readouterr().out
    # a dry run says what would run, display or not
    assert main(["view", str(recorded[2]), "--dry-run"]) == 0
    assert str(recorded[2]) in capsys.readouterr().out


def test_viewer_command_uses_installed_sdk(tmp_path):
    cmd = viewer_command(tmp_path / "a.rrd", web=False, port=9090, grpc_port=9876)
    assert cmd[1:3] == ["-m", "rerun_cli"] and cmd[-1].endswith("a.rrd")
    assert "--serve-web" not in cmd


def test_blueprint_lists_every_subnet():
    from viz.blueprint import default_blueprint, episode_tab

    tab = episode_tab("cica", 0, 3, (20.0, 20.0))
    theta_view = tab.contents[0].contents[0]
    assert theta_view.origin == "/cica/ep0/subnet"
    assert theta_view.contents == [f"$origin/{n:02d}/theta" for n in range(3)]
    default_blueprint([("cica", 0), ("rr5", 0)], 3, (20.0, 20.0))
    with pytest.raises(ValueError):
        default_blueprint([], 3, (20.0, 20.0))


def test_subband_masks_are_recorded_and_colour_the_links(tmp_path):
    """With K = 3 the recording holds each subnetwork's sub-band mask at every step (equal to
    the trace) and the links' colours follow it (one colour per sub-band, white for several)."""
    from cosim.entities import entity_path
    from cosim.palette import SUBBAND_RGBA, subband_colours
    from cosim.recording import read_series, record
    from cosim.scenario import load_scenario

    sc = load_scenario(N30, ["deployment.subnetworks=4", "horizon_steps=30", "radio.subbands=3",
                             "schemes.s.kind=subband", "schemes.s.allocator=random",
                             "schemes.s.update_ms=5"])
    res = simulate(sc, "s", episodes=1, seed=2, trace=True)
    path = tmp_path / "sb.rrd"
    record(path, sc, [res])
    series = read_series(path)
    for n in range(4):
        ms, v = series[entity_path("s", 0, "subnet", n, "subband_mask")]
        np.testing.assert_array_equal(ms, np.arange(30))
        np.testing.assert_array_equal(v, res.trace.subbands[0, :, n])
    colours = subband_colours(np.array([0, 1, 2, 4, 3]))
    np.testing.assert_array_equal(colours[1:4], SUBBAND_RGBA[:3])
    assert (colours[4] == 255).all() and not (colours[0] == colours[1]).all()


def test_moving_subnetworks_are_recorded_where_they_are(tmp_path):
    """With mobility the recording holds the access points' and sensors' positions at every
    update (equal to the run's track) and the links' SINR colours at every step."""
    from cosim.entities import entity_path
    from cosim.recording import power_colours, read_component, record
    from cosim.scenario import load_scenario

    sc = load_scenario(N30, ["deployment.subnetworks=4", "horizon_steps=60",
                             "deployment.mobility.model=random_direction",
                             "deployment.mobility.speed_mps=3"])
    res = simulate(sc, "fixed", episodes=1, seed=2, trace=True)
    assert res.ap_track.shape == (1, 6, 4, 2)  # t = 0, 10, ..., 50
    assert not np.allclose(res.ap_track[0, 0], res.ap_track[0, -1])
    path = tmp_path / "moving.rrd"
    record(path, sc, [res])
    lay = entity_path("fixed", 0, "layout")
    ms, pos = read_component(path, f"{lay}/access_points", "Points2D:positions")
    np.testing.assert_array_equal(ms, np.arange(0, 60, 10))
    np.testing.assert_allclose(np.stack(pos), res.ap_track[0], rtol=0, atol=1e-5)  # float32
    ms, pos = read_component(path, f"{lay}/sensors", "Points2D:positions")
    offset = res.sensor[0] - res.ap[0]
    np.testing.assert_allclose(np.stack(pos)[3], res.ap_track[0, 3] + offset, atol=1e-5)
    ms, col = read_component(path, f"{lay}/links", "LineStrips2D:colors")
    np.testing.assert_array_equal(ms, np.arange(60))
    sinr = res.trace.sinr_db[0]
    t = int(np.argmax(~np.isnan(sinr[:, 0])))  # plant 0's first transmission
    want = power_colours(sinr[t, 0], -10.0, 40.0)
    got = np.asarray(col[t][0], dtype=np.uint32)
    packed = (int(want[0]) << 24) | (int(want[1]) << 16) | (int(want[2]) << 8) | int(want[3])
    assert int(got) == packed


def test_classes_are_labelled_and_summarised_in_the_recording(tmp_path):
    """With subnetwork classes each access point's label carries its class's name, and the
    episode's table has a class column and each class's mean and max of the mean LQR cost,
    read back from the .rrd."""
    from cosim.entities import entity_path
    from cosim.recording import _reader, record
    from cosim.scenario import load_scenario

    sc = load_scenario(ROOT / "scenarios" / "two-classes-n30.yaml",
                       ["deployment.subnetworks=6", "horizon_steps=40"])
    res = simulate(sc, "fixed", episodes=1, seed=2, trace=True)
    path = tmp_path / "classes.rrd"
    record(path, sc, [res])
    names = [res.class_names[c] for c in res.classes[0]]
    assert set(names) == {"short_pole", "long_pole"}

    def static(entity: str, column: str) -> list:
        for chunk in _reader(path).stream().filter(content=entity):
            batch = chunk.to_record_batch()
            if column in batch.schema.names:
                return batch.column(batch.schema.names.index(column)).to_pylist()[0]
        raise AssertionError(f"{entity} has no {column}")

    labels = static(entity_path("fixed", 0, "layout") + "/access_points", "Points2D:labels")
    assert labels == [f"{n:02d} {name}" for n, name in enumerate(names)]
    (text,) = static(entity_path("fixed", 0, "mean_lqr"), "TextDocument:text")
    for name in ("short_pole", "long_pole"):
        mine = np.array([c == name for c in names])
        m = res.mean_lqr[0][mine]
        assert f"| {name} | {int(mine.sum())} | {m.mean():.4g} | {m.max():.4g} |" in text


def test_a_large_hall_is_recorded_as_one_map_coloured_by_cost(tmp_path, monkeypatch):
    """Above HALL_SUBNETWORKS the recording holds no plot per plant: the access points' colours
    every MAP_EVERY_MS ms are each plant's running mean cost on the log scale, and the hall's
    fallen share per ms ends at the run's fallen share; read back from the .rrd."""
    from cosim.entities import entity_path
    from cosim.hall_recording import (
        HALL_SUBNETWORKS,
        MAP_EVERY_MS,
        cost_colours,
        running_mean_cost,
    )
    from cosim.recording import read_component, read_series, record, record_schemes
    from cosim.scenario import load_scenario

    n = HALL_SUBNETWORKS + 20
    sc = load_scenario(N30, [f"deployment.subnetworks={n}", "deployment.area_m=[45, 45]",
                             "horizon_steps=60"])
    res = simulate(sc, "fixed", episodes=1, seed=4, trace=True)
    path = tmp_path / "hall.rrd"
    record(path, sc, [res])
    assert not read_series(path, entity_path("fixed", 0, "subnet"))  # no plot per plant
    lay = entity_path("fixed", 0, "layout")
    ms, col = read_component(path, f"{lay}/access_points", "Points2D:colors")
    np.testing.assert_array_equal(ms, np.arange(0, 60, MAP_EVERY_MS))
    running = running_mean_cost(res.trace.eta[0])
    for row, t in enumerate(ms):
        want = cost_colours(running[t], sc.metrics.fallen_cost).astype(np.uint32)
        packed = (want[:, 0] << 24) | (want[:, 1] << 16) | (want[:, 2] << 8) | want[:, 3]
        np.testing.assert_array_equal(np.asarray(col[row], dtype=np.uint32), packed)
    assert len(set(np.asarray(col[-1], dtype=np.uint32).tolist())) > 1  # costs differ
    series = read_series(path, entity_path("fixed", 0, "hall"))
    t, fallen = series[entity_path("fixed", 0, "hall") + "/fallen_share"]
    np.testing.assert_array_equal(t, np.arange(60))
    assert fallen[-1] == pytest.approx(np.mean(res.mean_lqr[0] > sc.metrics.fallen_cost))
    # the thin trace a hall is recorded from: the same costs and powers, nothing else kept,
    # and the same map
    thin = simulate(sc, "fixed", episodes=1, seed=4, trace="thin").trace
    assert thin.thin and not res.trace.thin
    np.testing.assert_array_equal(thin.eta, res.trace.eta)
    np.testing.assert_array_equal(thin.power_mw, res.trace.power_mw)
    assert thin.states.shape == (1, 0, 4, n) and thin.sinr_db.shape == (1, 0, n)
    assert thin.aoi_controller_ms.size == 0
    path_thin = tmp_path / "hall-thin.rrd"
    import cosim.engine

    asked = []

    def spy(*args, **kwargs):
        asked.append(kwargs["trace"])
        return simulate(*args, **kwargs)

    monkeypatch.setattr(cosim.engine, "simulate", spy)
    record_schemes(path_thin, sc, ["fixed"], episodes=1, seed=4, batch_size=1, show=False)
    ms_thin, col_thin = read_component(path_thin, f"{lay}/access_points", "Points2D:colors")
    assert asked == ["thin"]  # a hall keeps no more than its map needs
    np.testing.assert_array_equal(ms_thin, ms)
    for a, b in zip(col_thin, col, strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    with pytest.raises(ValueError, match="trace must be False, True or 'thin'"):
        simulate(sc, "fixed", episodes=1, trace="full")
