"""A plant from a plugin: the example distribution's DC motor with friction (numpy and
compiled steps, found by entry point) run through the CLI, its interference-free and
interfered costs against the independent reference model's own motor step; its linearisation
and gain; bad plant plugins refused in one line with exit code 2."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from cosim.cli import main
from cosim.engine import simulate
from cosim.plant import build_plant
from cosim.scenario import load_scenario
from tests.conftest import N30
from tests.reference.model import dc_motor_linearised, simulate_reference

SEED, EPISODES = 3, 2


def _motor(tmp_path, dynamics: str, **plant) -> str:
    data = yaml.safe_load(N30.read_text())
    p = data["plant"]
    for key in ("A_c", "B_c"):
        p.pop(key, None)
    p.update(dynamics=dynamics, Q=[[1, 0], [0, 1]], R=[[0.1]], state_bound=100,
             force_bound=24, failure={"omega": 0.5}, wrap_angle=False,
             parameters={"coulomb": 0.02}, **plant)
    data.update(horizon_steps=300, seed=SEED)
    data["deployment"]["subnetworks"] = 8
    data["deployment"]["area_m"] = [10, 10]
    data["traffic"].update(packet_bytes=256, buffer_packets=2)
    path = tmp_path / f"{dynamics}.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


@pytest.mark.parametrize("dynamics", ["dc_motor", "dc_motor_numba"])
def test_a_plugin_plant_through_the_cli_agrees_with_the_reference(tmp_path, dynamics):
    path = _motor(tmp_path, dynamics)
    out = tmp_path / "out"
    assert main(["run", path, "--episodes", str(EPISODES), "--schemes", "no_interference,fixed",
                 "--out", str(out), "--no-progress"]) == 0
    rows = {r["scheme"]: r for r in json.loads((out / "summary.json").read_text())["schemes"]}
    sc = load_scenario(path)
    for kind, params in (("no_interference", {}), ("fixed", {"power_mw": 1.0})):
        ref = simulate_reference(sc, kind, params, SEED, EPISODES)
        want = ref.summary(sc)
        for key in ("mean_mean_lqr", "p99_mean_lqr", "p_omega_exceed"):
            assert rows[kind][key] == pytest.approx(want[key], rel=1e-9, abs=1e-15), key
    # the friction matters: without it the cost differs
    smooth = load_scenario(path, ["plant.parameters={coulomb: 0.0}"])
    got = simulate(smooth, "no_interference", episodes=EPISODES, seed=SEED).mean_lqr.mean()
    assert got != pytest.approx(rows["no_interference"]["mean_mean_lqr"], rel=1e-3)
    # interference bites in the second row: a lower SINR and another cost
    assert rows["fixed"]["mean_sinr_db"] < rows["no_interference"]["mean_sinr_db"] - 10
    assert rows["fixed"]["mean_mean_lqr"] != rows["no_interference"]["mean_mean_lqr"]


def test_the_plugin_plants_linearisation_and_gain(tmp_path):
    sc = load_scenario(_motor(tmp_path, "dc_motor"))
    a_c, b_c = dc_motor_linearised({"coulomb": 0.02})
    np.testing.assert_array_equal(np.array(sc.plant.A_c), a_c)
    np.testing.assert_array_equal(np.array(sc.plant.B_c), b_c)
    model = build_plant(sc.plant, sc.metrics)
    assert model.states == ("omega", "current") and model.K.shape == (1, 2)
    assert np.abs(np.linalg.eigvals(model.A - model.B @ model.K)).max() < 1


@pytest.mark.parametrize("cls, words", [
    ("NoStep", "has no step function"),
    ("NotCompiled", "not a numba function"),
    ("WrongShape", "step must return the next states of shape"),
    ("WrongLinearisation", "B_c must be 2 x 1"),
    ("Nowhere", "has no attribute"),
])
def test_a_bad_plant_plugin_is_one_line_and_exit_2(tmp_path, capsys, cls, words):
    path = _motor(tmp_path, f"tests.plugins.bad_plants:{cls}")
    data = yaml.safe_load(open(path))
    data["plant"].pop("parameters")
    data["plant"]["failure"] = {"a": 1.0}
    open(path, "w").write(yaml.safe_dump(data))
    assert main(["run", path, "--episodes", "1", "--out", str(tmp_path / "o"),
                 "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "plant.dynamics" in err[0] and words in err[0], err


def test_a_good_import_path_plant_runs_and_an_unknown_parameter_is_refused(tmp_path, capsys):
    path = _motor(tmp_path, "tests.plugins.bad_plants:Fine")
    data = yaml.safe_load(open(path))
    data["plant"]["failure"] = {"a": 1.0}
    open(path, "w").write(yaml.safe_dump(data))
    assert main(["run", path, "--episodes", "1", "--out", str(tmp_path / "o"),
                 "--no-progress"]) == 2  # coulomb is the motor's, not this plant's
    assert "no parameter 'coulomb'" in capsys.readouterr().err
    data["plant"].pop("parameters")
    open(path, "w").write(yaml.safe_dump(data))
    assert main(["run", path, "--episodes", "1", "--schemes", "no_interference", "--out",
                 str(tmp_path / "o2"), "--no-progress"]) == 0
