"""Schemes, allocators and power policies from outside the package: the example plugin
distribution (examples/cosim-mylab, installed as a real distribution) found by entry point and
by import path, the same Table II row as the built-in it re-implements in run, sweep and tune;
the measured feedback against the reference model; every bad plugin in one line."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim import Allocation, Scheme, SchemeSpec, load_scenario, simulate
from cosim.cli import main
from cosim.registry import PluginError, known, resolve
from tests.conftest import N30, ROOT, small
from tests.plugins.recorder import Recorder
from tests.reference.model import simulate_reference

EXAMPLE = ROOT / "examples" / "cosim-mylab"
MINE = ["--set", "schemes.mine.kind=numpy_cica", "--set", "schemes.path.kind=mylab.power:NumpyCica",
        "--set", "schemes.compiled.kind=numba_cica"]


@pytest.fixture(scope="session")
def mylab(tmp_path_factory):
    """The example plugin as an installed distribution: the one in this environment (CI
    installs it), or else installed here with pip into a folder on sys.path (and on the
    PYTHONPATH of the processes the tests start)."""
    try:
        metadata.distribution("cosim-mylab")
        yield None
        return
    except metadata.PackageNotFoundError:
        pass
    target = tmp_path_factory.mktemp("site")
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                    "--target", str(target), str(EXAMPLE)], check=True)
    sys.path.insert(0, str(target))
    old = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(target), old]))
    yield target
    sys.path.remove(str(target))
    if old is None:
        os.environ.pop("PYTHONPATH")
    else:
        os.environ["PYTHONPATH"] = old


def _rows(out: Path) -> dict[str, dict]:
    return {r["scheme"]: r for r in json.loads((out / "summary.json").read_text())["schemes"]}


def test_entry_points_are_found_and_listed(mylab):
    assert resolve("scheme", "numpy_cica").route.startswith("entry point of cosim-mylab")
    assert resolve("allocator", "sinr_switch").target.__name__ == "SinrSwitch"
    assert resolve("power", "age").target.__name__ == "AgePower"
    assert resolve("scheme", "cica").route == "built-in"
    assert "installed plugins: numba_cica, numpy_cica" in known("scheme")


def test_a_plugin_gives_the_builtin_row_in_run(mylab, tmp_path):
    """By entry point, by import path, and compiled with numba: CICA's Table II row (the same
    fallen share, the p99 within 1 %; here every per-plant cost is the same)."""
    out = tmp_path / "run"
    assert main(["run", str(N30), "--episodes", "20", "--schemes", "cica,mine,path,compiled",
                 "--out", str(out), "--no-progress", *MINE]) == 0
    rows = _rows(out)
    for name in ("mine", "path", "compiled"):
        assert rows[name]["fallen_share"] == rows["cica"]["fallen_share"]
        assert rows[name]["p99_mean_lqr"] == pytest.approx(rows["cica"]["p99_mean_lqr"],
                                                           rel=0.01)
    import pandas as pd

    df = pd.read_csv(out / "mean_lqr.csv")
    assert (df[df.scheme == "mine"].mean_lqr.to_numpy() ==
            df[df.scheme == "cica"].mean_lqr.to_numpy()).all()
    assert rows["mine"]["kind"] == "numpy_cica"


def test_simulate_takes_a_class_an_instance_and_a_spec(mylab):
    from mylab.power import NumpyCica

    sc = small()
    want = simulate(sc, "cica", episodes=2).mean_lqr
    for scheme in (NumpyCica, NumpyCica("x", {"k": 0.12, "eta0": 56.0}),
                   SchemeSpec("y", "mylab.power:NumpyCica", {})):
        np.testing.assert_array_equal(simulate(sc, scheme, episodes=2).mean_lqr, want)
    got = simulate(sc, NumpyCica("x", {"k": 0.12, "eta0": 56.0}), episodes=4, jobs=2,
                   batch_size=2).mean_lqr  # workers make their own from the import path
    np.testing.assert_array_equal(got, simulate(sc, "cica", episodes=4).mean_lqr)


def test_a_plugin_in_sweep_on_dask_workers(mylab, tmp_path):
    spec = {"scenario": str(N30), "schemes": ["cica", "mine", "paper_k"], "episodes": 3,
            "seed": 7, "task_episodes": 2,
            "set": {"horizon_steps": 80, "schemes.mine.kind": "numpy_cica",
                    "schemes.mine.k": 0.5},
            "policies": {"paper_k": {"scheme": "mine", "kind": "numpy_cica", "k": 0.12,
                                     "eta0": 56}},
            "grid": {"deployment.subnetworks": [4, 8]}}
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(spec))
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "2", "--no-progress"]) == 0
    import pandas as pd

    df = pd.read_csv(out / "results.csv")
    for n in (4, 8):
        rows = df[df["deployment.subnetworks"] == n].set_index("scheme")
        # the plugin's fixed policy in the sweep (its k of 0.12) is CICA; its own k = 0.5 not
        assert rows.loc["paper_k", "p99_mean_lqr"] == rows.loc["cica", "p99_mean_lqr"]
        assert rows.loc["paper_k", "k"] == 0.12 and rows.loc["mine", "k"] == 0.5
        assert rows.loc["mine", "p99_mean_lqr"] != rows.loc["cica", "p99_mean_lqr"]


def test_a_plugin_policy_is_tuned(mylab, tmp_path, capsys):
    """``cosim tune --scheme mine`` tunes the plugin's declared policy (k, eta0)."""
    out = tmp_path / "study"
    assert main(["tune", str(N30), "--scheme", "mine", "--trials", "3", "--sampler-seed", "3",
                 "--out", str(out), "--set", "schemes.mine.kind=numpy_cica",
                 "--set", "deployment.subnetworks=3", "--set", "horizon_steps=40",
                 "--episodes", "2", "--startup-trials", "2", "--no-progress", "--jobs", "1",
                 "--validation-episodes", "2"]) == 0
    chosen = yaml.safe_load((out / "chosen.yaml").read_text())
    assert chosen["complete_trials"] == 3 and "schemes.mine.k=" in chosen["cosim_run"]
    capsys.readouterr()
    assert main(["tune-report", str(out)]) == 0
    assert "trial " in capsys.readouterr().out
    # the same study of the built-in CICA draws the same policies and measures the same costs
    import optuna

    ref = tmp_path / "cica"
    assert main(["tune", str(N30), "--scheme", "cica", "--trials", "3", "--sampler-seed", "3",
                 "--out", str(ref), "--set", "deployment.subnetworks=3",
                 "--set", "horizon_steps=40", "--episodes", "2", "--startup-trials", "2",
                 "--no-progress", "--jobs", "1", "--validation-episodes", "2"]) == 0

    def trials(folder):
        study = optuna.load_study(study_name=None, storage=f"sqlite:///{folder / 'study.db'}")
        return sorted((t.number, t.params["k"], t.params["eta0"], tuple(t.values))
                      for t in study.trials)

    assert trials(out) == trials(ref)


def test_a_plugin_is_recorded_and_read_back(mylab, tmp_path):
    """``--record``: the plugin's episodes in the Rerun recording are its run's episodes."""
    from cosim.recording import read_series

    out, rrd = tmp_path / "run", tmp_path / "rec.rrd"
    assert main(["run", str(N30), "--episodes", "2", "--schemes", "mine", "--out", str(out),
                 "--record", str(rrd), "--set", "schemes.mine.kind=numpy_cica",
                 "--set", "deployment.subnetworks=4", "--set", "horizon_steps=120",
                 "--no-progress"]) == 0
    t, eta = read_series(rrd)["/mine/ep0/subnet/02/eta"]
    import pandas as pd

    df = pd.read_csv(out / "mean_lqr.csv")
    assert len(t) == 120 and eta.mean() == pytest.approx(
        df[(df.episode == 0) & (df.plant == 2)].mean_lqr.item(), rel=1e-12)


def test_plugin_allocator_and_power_on_subbands(mylab):
    """A plugin allocator (sub-band switching on the measured SINR) and power policy (on the
    age of information) in a subband scheme, their parameters validated beside its own."""
    sc = load_scenario(N30, ["deployment.subnetworks=6", "horizon_steps=200",
                             "radio.subbands=3", "schemes.sw.kind=subband",
                             "schemes.sw.allocator=sinr_switch", "schemes.sw.power=age",
                             "schemes.sw.threshold_db=5", "schemes.sw.full_at_ms=2"])
    res = simulate(sc, "sw", episodes=2, seed=1, trace=True)
    bands = res.trace.subbands
    assert set(np.unique(bands[bands > 0])) <= {1, 2, 4}
    assert len(np.unique(bands[bands > 0])) > 1  # the switching moved some
    powers = res.trace.power_mw[res.trace.power_mw > 0]
    assert powers.max() <= 1.0 and powers.min() < 1.0  # age-scaled, at most Pmax


BAD = [
    ("schemes.mine.kind=nosuch.module:X", "schemes.mine.kind", "cannot import 'nosuch.module'"),
    ("schemes.mine.kind=tests.plugins.faulty:Missing", "schemes.mine.kind",
     "has no attribute 'Missing'"),
    ("schemes.mine.kind=tests.plugins.faulty:NotAScheme", "schemes.mine.kind",
     "is not a cosim.schemes.base.Scheme subclass"),
    ("schemes.mine.kind=no_such_plugin", "schemes.mine.kind", "unknown scheme kind"),
    ("schemes.mine.kind=numpy_cica&schemes.mine.k=-1", "schemes.mine.k", "must be > 0"),
    ("schemes.mine.kind=numpy_cica&schemes.mine.alpha=1", "schemes.mine.alpha",
     "unknown parameter for NumpyCica"),
    ("schemes.mine.kind=subband&schemes.mine.allocator=nope&radio.subbands=2",
     "schemes.mine.allocator", "unknown allocator 'nope'"),
    ("schemes.mine.kind=subband&schemes.mine.power=age&schemes.mine.full_at_ms=0"
     "&radio.subbands=2", "schemes.mine.full_at_ms", "must be > 0 ms"),
]


@pytest.mark.parametrize("overrides,key,words", BAD)
def test_a_bad_plugin_is_one_line_and_exit_2(mylab, tmp_path, capsys, overrides, key, words):
    sets = [a for o in overrides.split("&") for a in ("--set", o)]
    out = tmp_path / "run"
    assert main(["run", str(N30), "--episodes", "1", "--schemes", "mine", "--out", str(out),
                 "--no-progress", *sets]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"n30.yaml: {key}: " in err and words in err, err
    assert not out.exists()


RUNTIME = [
    ("Raises", None, "failed at t = 3 ms: ZeroDivisionError: division by zero (at "),
    ("Returns", "shape", "Allocation.power_mw must be an array of shape (1, 6)"),
    ("Returns", "nan", "NaN or infinite"),
    ("Returns", "negative", "negative power"),
    ("Returns", "above_pmax", "above the radio's Pmax of 1 mW"),
    ("Returns", "subband", "a mask outside 1 .. 3"),
    ("Returns", "none", "allocate returned NoneType, not an Allocation"),
]


@pytest.mark.parametrize("cls,what,words,jobs", [(*case, "1") for case in RUNTIME] +
                         [(*case, "2") for case in RUNTIME[:2]])
def test_a_plugin_failing_while_it_runs_is_one_line_and_exit_1(tmp_path, capsys, cls, what,
                                                               words, jobs):
    """Found at its first TTI (or where it raises), named with the plugin's file:line, exit 1,
    no run folder; the same from a worker process (--jobs 2: the failure crosses the process
    boundary whole)."""
    sets = ["--set", f"schemes.bad.kind=tests.plugins.faulty:{cls}",
            "--set", "deployment.subnetworks=6", "--set", "horizon_steps=20"]
    if what is not None:
        sets += ["--set", f"schemes.bad.what={what}"]
    if what == "subband":
        sets += ["--set", "radio.subbands=2", "--set", "schemes.bad2.kind=fixed"]
    out = tmp_path / "run"
    assert main(["run", str(N30), "--episodes", "2", "--batch", "1", "--jobs", jobs,
                 "--schemes", "bad", "--out", str(out), "--no-progress", *sets]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "scheme 'bad'" in err and words in err, err
    if cls == "Raises":
        assert "tests/plugins/faulty.py:" in err and "in divide" in err
    log = tmp_path / "run.failed.log"  # the whole traceback, beside the run not made
    assert f"traceback: {log})" in err and "Traceback" in log.read_text()
    assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def _feedback_case(*overrides: str):
    sc = small("deployment.subnetworks=4", "horizon_steps=120", "traffic.buffer_packets=2",
               *overrides)
    spec = SchemeSpec("rec", "tests.plugins.recorder:Recorder", {"power_mw": 1.0})
    simulate(sc, spec, episodes=2, seed=5, batch_size=2)
    seen = {k: np.stack(v, axis=1) for k, v in Recorder.last.seen.items()}  # [E, t, N]
    ref = simulate_reference(sc, "fixed", {"power_mw": 1.0}, 5, 2)
    return seen, ref


@pytest.mark.parametrize("case", [
    # interference and queues that fill and drop (big packets), and idle queues (small ones)
    ("traffic.packet_bytes=20000", "traffic.period_ms=1"),
    ("traffic.packet_bytes=16", "traffic.period_ms=5"),
    ("deployment.subnetworks=1",), ("deployment.subnetworks=3",),
    # short packets: some are not decoded and stay at the head
    ("radio.link_model=finite_blocklength", "deployment.subnetworks=8",
     "deployment.area_m=[10, 10]", "traffic.packet_bytes=400")])
def test_feedback_fields_against_the_reference_model(case):
    """What the view says before TTI t is what the reference model knows then: the SINR of
    each link's last transmission, the packets delivered in TTI t - 1, the age of the
    newest delivered sample, the queue (packets and bits)."""
    seen, ref = _feedback_case(*case)
    np.testing.assert_array_equal(seen["queue_packets"], ref.queue_packets)
    np.testing.assert_allclose(seen["queue_bits"], ref.queue_bits, rtol=1e-12, atol=1e-6)
    np.testing.assert_array_equal(seen["delivered"], ref.delivered_before)
    np.testing.assert_array_equal(seen["lost"], ref.lost_before)
    np.testing.assert_array_equal(seen["age_ms"], ref.age_ms)
    last = np.full(ref.sinr_db.shape, np.nan)  # the SINR of the last transmission before t
    for t in range(1, last.shape[1]):
        prev = ref.sinr_db[:, t - 1]
        last[:, t] = np.where(np.isnan(prev), last[:, t - 1], prev)
    np.testing.assert_allclose(seen["sinr_db"], last, rtol=1e-9, atol=1e-9)
    assert np.isnan(seen["sinr_db"][:, 0]).all()
    if case[0] == "traffic.packet_bytes=20000":  # the case is what it claims
        assert ref.sums["dropped"] > 0 and (ref.queue_packets == 2).any()
    if case[0] == "radio.link_model=finite_blocklength":
        assert ref.lost_before.any() and ref.delivered_before.any()
    else:
        assert not ref.lost_before.any()
    if case[0] == "traffic.packet_bytes=16":
        assert (ref.queue_packets == 0).any() and ref.sums["dropped"] == 0


def test_a_scheme_without_feedback_declared_is_told_so():
    class Reads(Scheme):
        def allocate(self, view):
            view.delivered  # noqa: B018 - reading is the point
            return Allocation(np.ones(view.nonempty.shape), view.nonempty)

    from cosim.errors import SchemeFailure

    with pytest.raises(SchemeFailure, match="must set FEEDBACK = True"):
        simulate(small(), Reads("reads", {}), episodes=1)


def test_registry_errors_are_one_line():
    for name, words in (("a:b:c", "is not an import path"), ("", "must be a name"),
                        ("tests.plugins.faulty:NotAScheme", "it is NotAScheme")):
        with pytest.raises(PluginError, match=words):
            resolve("scheme", name)


@pytest.mark.parametrize("scheme", ["sisa", "least_interfered", "sw"])
def test_rl_agents_choose_powers_while_an_allocator_chooses_sub_bands(mylab, scheme):
    """``subbands_from``: the agents' powers with a scheme's allocator (built-in, sensing, or
    the plugin's SINR switch): agents at the scheme's 1 mW give simulate's run of it."""
    pytest.importorskip("gymnasium")
    from cosim.rl import SubnetworkVecEnv

    sc = load_scenario(ROOT / "scenarios" / "subbands-n30.yaml",
                       ["horizon_steps=300", "schemes.sw.kind=subband",
                        "schemes.sw.allocator=sinr_switch", "schemes.sw.threshold_db=5"])
    e, seed = 2, 3
    env = SubnetworkVecEnv(sc, episodes=e, terminate_on_fall=False, subbands_from=scheme)
    env.reset(seed=seed)
    rewards = [env.step(np.ones((env.num_envs, 1)))[1] for _ in range(300)]
    want = simulate(sc, scheme, episodes=e, seed=seed).mean_lqr.ravel()
    np.testing.assert_allclose(-np.mean(rewards, axis=0), want, rtol=1e-9, atol=1e-9)
    every = simulate(sc, "fixed", episodes=e, seed=seed).mean_lqr.ravel()
    assert np.abs(every - want).max() > 1e-3  # the allocator matters: the test can fail
    with pytest.raises(ValueError, match="needs a kind: subband scheme"):
        SubnetworkVecEnv(sc, episodes=1, subbands_from="cica")


def test_a_plugin_failing_in_a_sweep_is_one_line_and_exit_1(tmp_path, capsys):
    """On a Dask worker: one line naming the task and the scheme, exit 1, the tasks that
    finished stay stored (the same command resumes once the plugin is fixed)."""
    spec = {"scenario": str(N30), "schemes": ["cica", "bad"], "episodes": 2, "seed": 7,
            "task_episodes": 1, "set": {"horizon_steps": 20,
                                        "schemes.bad.kind": "tests.plugins.faulty:Raises"},
            "grid": {"deployment.subnetworks": [4]}}
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(spec))
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get(
        "PYTHONPATH")]))}
    proc = subprocess.run([sys.executable, "-m", "cosim.cli", "sweep", str(path), "--out",
                           str(out), "--workers", "1", "--no-progress"], env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 1, proc.stderr
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and "task p0/bad/" in err[0] and "ZeroDivisionError" in err[0]
    import sqlite3

    with sqlite3.connect(out / "store.sqlite") as db:
        kept = {k for (k,) in db.execute("SELECT key FROM tasks")}
    assert all(k.startswith("p0/cica/") for k in kept)  # whatever finished first stays
    assert not (out / "results.csv").exists()


def test_an_entry_point_that_fails_to_load_is_one_line(tmp_path, monkeypatch, capsys):
    """A distribution whose entry point's module raises on import: the scenario naming it
    gets one line naming the distribution, the group and the error, exit 2."""
    site = tmp_path / "site"
    (site / "brokenlab").mkdir(parents=True)
    (site / "brokenlab" / "__init__.py").write_text("raise RuntimeError('half-installed')\n")
    info = site / "brokenlab-0.3.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: brokenlab\nVersion: 0.3\n")
    (info / "entry_points.txt").write_text("[cosim.schemes]\nbroken = brokenlab:Scheme\n")
    monkeypatch.syspath_prepend(str(site))
    assert main(["run", str(N30), "--episodes", "1", "--schemes", "b", "--out",
                 str(tmp_path / "run"), "--no-progress", "--set", "schemes.b.kind=broken"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "schemes.b.kind: the entry point 'broken' of " \
        "brokenlab 0.3 (group cosim.schemes, brokenlab:Scheme) does not load: RuntimeError: " \
        "half-installed" in err, err
