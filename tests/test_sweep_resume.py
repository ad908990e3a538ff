"""A sweep's store is tied to the resolved model, not to the files' text: inert edits resume
with nothing computed, a real change is refused in one line naming it, stores of the old
identity resume (and are upgraded); a task that fails on its worker is one line."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest
import yaml

from cosim.cli import main
from cosim.sweep.execute import run_sweep
from cosim.sweep.plan import make_plan
from cosim.sweep.spec import load_spec, spec_from_dict
from cosim.sweep.store import STORE_NAME
from tests.conftest import N30, ROOT

NOWHERE = ["--scheduler", "tcp://127.0.0.1:1", "--timeout", "1"]  # resume must need no cluster


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as c:
        yield c


def _setup(tmp_path: Path, **spec_changes) -> tuple[Path, Path]:
    scen = tmp_path / "s.yaml"
    scen.write_text(N30.read_text())
    spec = {"scenario": str(scen), "schemes": ["fixed", "paper"], "episodes": 2,
            "task_episodes": 1, "set": {"deployment.subnetworks": 3, "horizon_steps": 50},
            "grid": {"traffic.packet_bytes": [64, 128]},
            "policies": {"paper": {"k": 0.2, "eta0": 40}}, **spec_changes}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path, scen


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new, 1))


INERT = [  # (old, new) in the scenario file: none changes a value the engine sees
    ("name: n30\n", "# an inert comment\nname: n30   # and another\n"),
    ("  doppler_hz: 0 ", "  # doppler_hz removed (= its default) "),
    ("  control_delay_ms: 0 ", "  # control_delay_ms removed "),
    ("  fading_model: static ", "  # fading_model removed "),
    ("  mpr: {p_min_dbm: -40}", "  # mpr is not run by the sweep: removed"),
    ("  rr5: {kind: round_robin, subslots: 5}", "  rr5: {kind: round_robin, subslots: 7}"),
    ("  no_interference: {}\n", ""),
    ("shadowing_correlation_m: 10 ", "shadowing_correlation_m: 10.0 "),
]


def _resume(spec: Path, out: Path, capsys) -> str:
    assert main(["sweep", str(spec), "--out", str(out), *NOWHERE, "--no-progress"]) == 0, \
        capsys.readouterr().err
    return capsys.readouterr().out


def test_inert_edits_resume_and_real_changes_are_refused(tmp_path, cluster, capsys):
    spec, scen = _setup(tmp_path)
    out = tmp_path / "out"
    first = run_sweep(make_plan(load_spec(spec)), out, scheduler=cluster.scheduler_address,
                      progress=False, log=lambda s: None)
    assert first.computed == 8
    for old, new in INERT:
        _edit(scen, old, new)
        assert "computed 0 of 8 tasks" in _resume(spec, out, capsys), (old, new)
    # every section, key and scheme in reverse order (and the comments gone)
    text = scen.read_text()
    data = yaml.safe_load(text)
    rev = {k: dict(reversed(list(v.items()))) if isinstance(v, dict) else v
           for k, v in reversed(list(data.items()))}
    scen.write_text(yaml.safe_dump(rev, sort_keys=False))
    assert "computed 0 of 8 tasks" in _resume(spec, out, capsys)
    scen.write_text(text)
    # inert edits of the spec: a value equal to the scenario's, keys reordered
    spec_data = yaml.safe_load(spec.read_text())
    spec_data["seed"] = 2024
    spec_data["set"] = {"radio.temperature_k": 290, **spec_data["set"]}
    spec.write_text(yaml.safe_dump(dict(reversed(list(spec_data.items()))), sort_keys=False))
    assert "computed 0 of 8 tasks" in _resume(spec, out, capsys)
    pd_before = (out / "results.csv").read_text()
    # real changes: refused in one line that names the value, nothing stored changes
    for old, new, named in [
            ("carrier_ghz: 6 ", "carrier_ghz: 7 ", "channel.carrier_ghz 6.0 -> 7.0"),
            ("fixed: {power_mw: 1.0}", "fixed: {power_mw: 0.5}", "runs.fixed.power_mw 1.0 -> 0.5")]:
        _edit(scen, old, new)
        assert main(["sweep", str(spec), "--out", str(out), *NOWHERE, "--no-progress"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "holds a sweep of another spec" in err, err
        assert named in err and "point 0 (traffic.packet_bytes=64)" in err, err
        _edit(scen, new, old)
    assert "computed 0 of 8 tasks" in _resume(spec, out, capsys)
    assert (out / "results.csv").read_text().splitlines()[0] == pd_before.splitlines()[0]


def test_identity_ignores_inert_edits_of_trainings_and_sees_real_ones(tmp_path):
    learned = {"train": {"set": {"deployment.subnetworks": 4}}, "trials": 2, "episodes": 1}
    spec, scen = _setup(tmp_path, schemes=["fixed", "paper", "learned", "again"],
                        policies={"paper": {"k": 0.2, "eta0": 40}, "learned": learned,
                                  "again": {"train": "cell", "trials": 1}})
    sha = make_plan(load_spec(spec)).sha
    for old, new in INERT:
        _edit(scen, old, new)
    _edit(scen, "cica: {k: 0.12, eta0: 56", "cica: {k: 0.3, eta0: 9")  # learned over: inert
    assert make_plan(load_spec(spec)).sha == sha
    _edit(scen, "cost_source: plant", "cost_source: controller")  # the base of every policy
    assert make_plan(load_spec(spec)).sha != sha
    data = yaml.safe_load(spec.read_text())
    data["policies"]["learned"]["trials"] = 3
    other = spec_from_dict(data, path=str(spec))
    assert make_plan(other).sha != make_plan(load_spec(spec)).sha


# SHA-256s that the code before the model identity (commit 5df2de6) gave these plans: stores
# made with it remember them
LEGACY = {
    "ar1-densities.yaml": "5f6593383ae405a579034136caa8f2ee73b5639e0e68d5ac35ddb949afc0103a",
    "buffer-length.yaml": "589190a8dbaa4adbfeecda26d7ca45862c4f65f8fc3b9d1576c7fe2b0010d008",
    "fading-coherence.yaml": "63cac5eccb2f323557b6381518d7e5cdb06e56000ae781b2ecf7a4292762d36c",
    "load-halving.yaml": "760b805be98ad4f1ec80c9ecff633873db0c5b6b94bf2c487085969fd7afc755",
    "noise-calibration.yaml": "ea688bbd826b840f7c184aa62f8a07eee9b9576cdc15bb9878547b799e846e59",
    "policy-sensitivity.yaml": "10730d6910c9e2f9ca25773bf6cffb1438a8263a20eacec5a82374cb0ae71d54",
    "rr-update-period.yaml": "6d90a1ef0e41af1d4d055532b88164f7cc98ba16e4e9f624200f2c026b651284",
    "table2.yaml": "b7fff7210453f8de02fd45f4d14914ea47a982f936ce768f7a71261e5633fcc5",
    "what-moves-table2.yaml": "1fc3f15fd4d5eb1978c4a1147c8f6da2658622b416f90dfbbf275a0f77074c3b",
}
SMALL = {"scenario": "scenarios/n30.yaml", "schemes": ["fixed", "cica", "paper"], "episodes": 2,
         "task_episodes": 1, "set": {"deployment.subnetworks": 3, "horizon_steps": 50},
         "grid": {"traffic.packet_bytes": [64, 128]},
         "policies": {"paper": {"k": 0.2, "eta0": 40}}}
SMALL_LEGACY = "50b673577ad6969f35b428acb86028a522f499b2122a5d6aa89fcf9c9d4fc376"
LEARNED_LEGACY = "ab93f45a670f4d439f18999362bfb619c7bb4f581f2342eaed8d30bb35bf30d6"
CELLS_LEGACY = "1d141871e209c75fff830d5de2f2710faca296885e5eb9f0b3a94a5f7975e7f2"


@pytest.mark.parametrize("name", sorted(LEGACY))
def test_legacy_identity_of_committed_specs(name, monkeypatch):
    monkeypatch.chdir(ROOT)
    assert make_plan(load_spec(Path("sweeps") / name)).legacy_sha() == LEGACY[name]


def test_legacy_identity_of_policies_and_cells(monkeypatch):
    monkeypatch.chdir(ROOT)
    learned = {**SMALL, "schemes": ["fixed", "paper", "learned"], "policies": {
        **SMALL["policies"], "learned": {"train": {"set": {"deployment.subnetworks": 4}},
                                         "trials": 2, "episodes": 1, "startup_trials": 2}}}
    cells = {"scenario": ["scenarios/n25.yaml", "scenarios/n30.yaml"], "schemes": ["fixed"],
             "episodes": 1, "set": {"horizon_steps": 20},
             "cells": {"a": {}, "b": {"schemes": ["relearned", "cica"],
                                      "grid": {"traffic.buffer_packets": [1, 2]}}},
             "policies": {"relearned": {"train": "cell", "trials": 1, "episodes": 1,
                                        "k_range": [0.01, 0.5]}}}
    for data, path, sha in [(SMALL, "base.yaml", SMALL_LEGACY),
                            (learned, "learned.yaml", LEARNED_LEGACY),
                            (cells, "cells.yaml", CELLS_LEGACY)]:
        assert make_plan(spec_from_dict(data, path=path)).legacy_sha() == sha, path


def test_store_of_the_old_identity_resumes_and_is_upgraded(tmp_path, cluster, monkeypatch,
                                                           capsys):
    monkeypatch.chdir(ROOT)
    spec = tmp_path / "base.yaml"
    spec.write_text(yaml.safe_dump(SMALL, sort_keys=False))
    out = tmp_path / "out"
    plan = make_plan(load_spec(spec))
    assert plan.legacy_sha() == SMALL_LEGACY
    run_sweep(plan, out, scheduler=cluster.scheduler_address, progress=False, log=lambda s: None)
    with sqlite3.connect(out / STORE_NAME) as db:  # as the old code left it
        db.execute("UPDATE meta SET value = ? WHERE key = 'sha256'", (SMALL_LEGACY,))
        db.execute("DELETE FROM meta WHERE key = 'identity'")
    assert "computed 0 of 12 tasks" in _resume(spec, out, capsys)
    with sqlite3.connect(out / STORE_NAME) as db:
        meta = dict(db.execute("SELECT key, value FROM meta"))
    assert meta["sha256"] == plan.sha and json.loads(meta["identity"])["version"] == 2


def test_failed_task_is_one_line_and_leaves_nothing(tmp_path, cluster, capsys):
    spec, _ = _setup(tmp_path, schemes=["fixed"], policies={})
    out = tmp_path / "out"
    # a plant without an LQR solution: refused when the spec's points are validated (it
    # used to pass validation and fail on the worker), before any task or file
    assert main(["sweep", str(spec), "--out", str(out), "--scheduler", cluster.scheduler_address,
                 "--set", "plant.B_c=[[0], [0], [0], [0]]", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("cosim: error: "), err
    assert "sweep.yaml: --set plant.B_c" in err and "not stabilisable" in err
    assert not out.exists()


def test_progress_in_a_log_is_a_line_per_ten_percent(tmp_path, cluster, capsys):
    spec, _ = _setup(tmp_path, schemes=["fixed"], policies={}, episodes=5)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--scheduler",
                 cluster.scheduler_address]) == 0
    lines = capsys.readouterr().err.splitlines()  # stderr is not a terminal here: a log
    assert len(lines) == 10 and lines[-1].startswith("cosim: sweep: 100% (10/10 task, ")
    assert all(ln.startswith(f"cosim: sweep: {10 * (i + 1)}% ") for i, ln in enumerate(lines))
