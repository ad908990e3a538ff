"""The plan's size is counted from the spec's axes (equal to the built plan's), announced at
once and refused above --max-tasks with nothing written; --check is a dry run."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from cosim.cli import main
from cosim.sweep.plan import make_plan
from cosim.sweep.size import count_plan
from cosim.sweep.spec import load_spec, spec_from_dict
from tests.conftest import N30, ROOT


def _sizes(plan) -> tuple[int, ...]:
    sc = [p.scenario for p in plan.points]
    return (len(plan.points), len(plan.rows), len(plan.tasks), sum(t.n for t in plan.tasks),
            sum(t.n * sc[t.point].horizon_steps * sc[t.point].deployment.subnetworks
                for t in plan.tasks), len(plan.trainings))


def _counted(spec) -> tuple[int, ...]:
    c = count_plan(spec)
    return c.points, c.rows, c.tasks, c.episodes, c.plant_steps, c.trainings


@pytest.mark.parametrize("smoke", [False, True])
@pytest.mark.parametrize("path", sorted((ROOT / "sweeps").glob("*.yaml")), ids=lambda p: p.name)
def test_count_equals_the_plan_on_committed_specs(path, smoke, monkeypatch):
    monkeypatch.chdir(ROOT)
    spec = load_spec(path.relative_to(ROOT), smoke=smoke)
    assert _counted(spec) == _sizes(make_plan(spec))


SPECS = [
    {"schemes": ["fixed", "cica"], "set": {"horizon_steps": 30}, "task_episodes": 3,
     "zip": {"episodes": [4, 7], "deployment.subnetworks": [3, 5]},
     "grid": {"horizon_steps": {"values": [20, 40], "schemes": ["cica"]}}},
    {"scenario": [str(N30), str(ROOT / "scenarios" / "n25.yaml")], "schemes": ["fixed"],
     "episodes": 5, "task_episodes": 2, "set": {"horizon_steps": 10},
     "cells": {"a": {"grid": {"traffic.packet_bytes": [64, 128, 256]}},
               "b": {"schemes": ["learned", "rr5"], "episodes": 3,
                     "set": {"deployment": {"subnetworks": 4, "radius_m": 2}},
                     "grid": {"seed": [1, 2]}}},
     "policies": {"learned": {"train": "cell", "trials": 1}}},
]


@pytest.mark.parametrize("extra", [(), ("episodes=3",), ("deployment.subnetworks=6",)])
@pytest.mark.parametrize("i", range(len(SPECS)))
def test_count_equals_the_plan_with_axes_on_sizes(i, extra, tmp_path):
    data = {"scenario": str(N30), **SPECS[i]}
    spec = spec_from_dict(data, path=str(tmp_path / "s.yaml"), extra=extra)
    assert _counted(spec) == _sizes(make_plan(spec))


def _write(tmp_path: Path, **changes) -> Path:
    data = {"scenario": str(N30), "schemes": ["fixed", "cica"], "episodes": 2,
            "set": {"deployment.subnetworks": 3, "horizon_steps": 50}, **changes}
    p = tmp_path / "big.yaml"
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


def test_million_point_grid_is_announced_and_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the default --out would be runs/sweep-big here
    spec = _write(tmp_path, grid={"traffic.packet_bytes": list(range(1, 1001)),
                                  "traffic.buffer_packets": list(range(1, 1001))})
    for flags in ([], ["--check"], ["--out", str(tmp_path / "o")]):
        assert main(["sweep", str(spec), *flags, "--no-progress"]) == 2
        out, err = capsys.readouterr()
        assert out == ("big: 1000000 points, 2 schemes, 2000000 rows, 2000000 tasks (4000000 "
                       "episodes, 6e+08 plant-steps)\n")
        assert err == ("cosim: error: --max-tasks: the plan has 2000000 tasks, more than "
                       "100000; shrink the grid, or raise the limit with --max-tasks 2000000\n")
        assert sorted(p.name for p in tmp_path.iterdir()) == ["big.yaml"]
    assert main(["sweep", str(spec), "--check", "--max-tasks", "0"]) == 2
    assert "--max-tasks: must be" in capsys.readouterr().err


def test_check_is_a_dry_run(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    spec = _write(tmp_path, grid={"traffic.packet_bytes": [64, 128]}, task_episodes=1,
                  policies={"learned": {"train": "cell", "trials": 2}},
                  schemes=["fixed", "learned"])
    assert main(["sweep", str(spec), "--check"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out == ["big: 2 points, 2 schemes, 4 rows, 8 tasks (8 episodes, 1.2e+03 plant-steps), "
                   "2 trainings", "big: every point and training validates; nothing written "
                   "(--check)"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.yaml"]
    # the limit counts tasks; a plan at the limit runs (here: is checked)
    assert main(["sweep", str(spec), "--check", "--max-tasks", "8"]) == 0
    assert main(["sweep", str(spec), "--check", "--max-tasks", "7"]) == 2
    capsys.readouterr()
    # --check validates every point, after the size: the second value here is refused
    bad = _write(tmp_path, grid={"traffic.packet_bytes": [64, -1]})
    assert main(["sweep", str(bad), "--check"]) == 2
    out, err = capsys.readouterr()
    assert out.startswith("big: 2 points")
    assert "big.yaml: grid.traffic.packet_bytes: must be >= 1" in err and err.count("\n") == 1
    # a size that is not a whole number is reported as the plan reports it
    bad = _write(tmp_path, grid={"episodes": [2, 0]})
    assert main(["sweep", str(bad), "--check"]) == 2
    assert "big.yaml: grid.episodes: must be >= 1" in capsys.readouterr().err


def test_help_names_the_limit(capsys):
    assert main(["sweep", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "--max-tasks N refuse a plan of more than N tasks (default 100000)" in text
    assert "--check dry run" in text
