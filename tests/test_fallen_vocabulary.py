"""One word for a plant whose mean LQR cost exceeds ``metrics.fallen_cost``: it has *fallen*.

The summary field is ``fallen_share`` (Table II's ``fallen``), the scenario key
``metrics.fallen_cost``; delivered and dropped packets are both shares. Inputs saved with the
old names (``metrics.diverged_cost``, ``diverged_share``) are still read, each through its one
compatibility place: the scenario loader and :func:`cosim.results.upgraded_summary`.
"""

from __future__ import annotations

import csv
import json
import warnings
from pathlib import Path

import pandas as pd
import pytest
import yaml

from cosim.cli import main
from cosim.commands.run import comparison_lines, read_compared
from cosim.engine import simulate
from cosim.results import RENAMED_SUMMARY_KEYS, upgraded_summary
from cosim.scenario import ScenarioError, load_scenario
from cosim.table import format_table

ROOT = Path(__file__).resolve().parents[1]
N30 = ROOT / "scenarios" / "n30.yaml"
TINY = ["deployment.subnetworks=4", "horizon_steps=120"]


def _old_scenario(tmp_path: Path, cost: float) -> Path:
    """scenarios/n30.yaml with its fallen threshold under the old key name."""
    data = yaml.safe_load(N30.read_text())
    data["metrics"]["diverged_cost"] = data["metrics"].pop("fallen_cost")
    data["metrics"]["diverged_cost"] = cost
    path = tmp_path / "old.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


# ---- the scenario key ---------------------------------------------------------------------
def test_the_scenario_key_is_fallen_cost():
    sc = load_scenario(N30)
    assert sc.metrics.fallen_cost == 1000.0
    assert sc.to_dict()["metrics"]["fallen_cost"] == 1000.0
    assert "diverged_cost" not in sc.to_dict()["metrics"]
    with pytest.raises(ScenarioError, match=r"metrics\.fallen_cost: must be > 0"):
        load_scenario(N30, overrides=["metrics.fallen_cost=0"])


def test_a_scenario_with_the_old_key_is_read_with_a_deprecation_warning(tmp_path):
    path = _old_scenario(tmp_path, 250.0)
    with pytest.warns(DeprecationWarning, match=r"metrics\.diverged_cost is deprecated .*"
                      r"now metrics\.fallen_cost"):
        old = load_scenario(path, overrides=TINY)
    new = load_scenario(N30, overrides=[*TINY, "metrics.fallen_cost=250"])
    assert old.metrics == new.metrics and old.metrics.fallen_cost == 250.0
    # the same threshold decides who fell
    a, b = (simulate(sc, "fixed", episodes=1, seed=3).summary() for sc in (old, new))
    assert a["fallen_share"] == b["fallen_share"]


def test_the_old_key_counts_as_given_not_as_a_default(tmp_path):
    noted: list[str] = []
    with pytest.warns(DeprecationWarning):
        load_scenario(_old_scenario(tmp_path, 1000.0), on_defaults=lambda _s, k: noted.extend(k))
    assert "metrics.fallen_cost" not in noted


def test_both_names_at_once_are_refused(tmp_path):
    with pytest.raises(ScenarioError, match=r"metrics\.diverged_cost: is the old name of "
                       r"metrics\.fallen_cost; give metrics\.fallen_cost only"):
        load_scenario(N30, overrides=["metrics.diverged_cost=5"])
    with pytest.raises(ScenarioError, match="old name"):
        load_scenario(_old_scenario(tmp_path, 5.0), overrides=["metrics.fallen_cost=5"])


def test_the_committed_runs_scenarios_load_with_the_old_key():
    for density in ("n25", "n30", "n35"):
        with pytest.warns(DeprecationWarning, match="diverged_cost"):
            sc = load_scenario(ROOT / "results" / density / "scenario.yaml")
        assert sc.metrics.fallen_cost == 1000.0


def test_the_model_identity_keeps_the_old_spelling(tmp_path):
    """Studies and sweep stores identify a model by Scenario.model_dict: it spells the
    threshold as before the rename, so they open as the same model."""
    model = load_scenario(N30).model_dict()["metrics"]
    assert model["diverged_cost"] == 1000.0 and "fallen_cost" not in model
    with pytest.warns(DeprecationWarning):
        old = load_scenario(_old_scenario(tmp_path, 1000.0))
    assert old.model_dict() == load_scenario(N30).model_dict()


# ---- the summary field --------------------------------------------------------------------
def test_the_summary_says_fallen_share_and_both_packet_shares():
    sc = load_scenario(N30, overrides=TINY)
    s = simulate(sc, "fixed", episodes=2, seed=5).summary()
    assert "diverged_share" not in s
    assert 0.0 <= s["fallen_share"] <= 1.0
    assert s["delivered_share"] == s["packets_delivered"] / s["packets_generated"]
    assert s["dropped_share"] == s["packets_dropped"] / s["packets_generated"]


def test_table_ii_shows_fallen_and_both_packet_shares():
    row = {"scheme": "fixed", "p99_mean_lqr": 1.0e8, "median_mean_lqr": 2.35,
           "mean_mean_lqr": 7.0e6, "fallen_share": 0.0697, "failure_rate": 0.0686,
           "mean_sinr_db": 0.96, "delivered_share": 0.931, "dropped_share": 0.069}
    head, _, line = format_table([row]).splitlines()
    assert head.split() == ["scheme", "p99", "LQR", "median", "mean", "fallen", "FR",
                            "SINR", "dB", "delivered", "dropped"]
    assert line.split() == ["fixed", "1e+08", "2.35", "7e+06", "6.97%", "6.86e-02", "1.0",
                            "0.931", "0.069"]
    old = {k: v for k, v in row.items() if k != "fallen_share"} | {"diverged_share": 0.0697}
    with pytest.raises(KeyError, match="fallen_share"):  # the old field is not a column
        format_table([old])
    assert format_table([upgraded_summary(old)]) == format_table([row])


def test_a_short_run_flags_the_papers_p99_with_its_episode_count(tmp_path, capsys):
    assert main(["run", str(N30), "--schemes", "no_interference", "--episodes", "1",
                 "--out", str(tmp_path / "r"), "--no-progress"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "paper p99" in lines[1] and "fallen" in lines[1] and "dropped" in lines[1]
    row = lines[3].split()
    assert row[0] == "no_interference" and row[2] == "4.83"  # the paper's N = 30 p99
    assert "(the paper's p99 is over 500 episodes, ours over 1: compare with care)" in lines


# ---- saved results under the old name -----------------------------------------------------
def test_upgraded_summary_renames_only_the_old_fields():
    assert RENAMED_SUMMARY_KEYS == {"diverged_share": "fallen_share"}
    old = {"scheme": "cica", "diverged_share": 0.0135, "p99_mean_lqr": 2.97e7}
    assert upgraded_summary(old) == {"scheme": "cica", "fallen_share": 0.0135,
                                     "p99_mean_lqr": 2.97e7}
    assert upgraded_summary({"fallen_share": 0.5}) == {"fallen_share": 0.5}


def test_compare_reads_a_run_saved_with_the_old_field_name(tmp_path):
    saved = tmp_path / "old-run"
    saved.mkdir()
    (saved / "summary.json").write_text(json.dumps({"schemes": [
        {"scheme": "fixed", "p99_mean_lqr": 1.06e8, "diverged_share": 0.0697}]}))
    compared = read_compared(saved)
    assert compared is not None
    rows = [{"scheme": "fixed", "p99_mean_lqr": 1.05e8, "fallen_share": 0.0650}]
    lines = comparison_lines(rows, compared, saved)
    assert lines[1] == "             fixed: p99 1.05e+08 (there 1.06e+08), fallen 6.50% (6.97%)"


def test_cosim_run_compare_with_an_old_run(tmp_path, capsys):
    first = tmp_path / "first"
    args = ["--episodes", "1", "--schemes", "fixed", "--no-progress",
            *(x for kv in TINY for x in ("--set", kv))]
    assert main(["run", str(N30), "--out", str(first), *args]) == 0
    summary = json.loads((first / "summary.json").read_text())
    fallen = summary["schemes"][0]["fallen_share"]
    for row in summary["schemes"]:  # as a run saved before the rename
        row["diverged_share"] = row.pop("fallen_share")
    (first / "summary.json").write_text(json.dumps(summary))
    capsys.readouterr()
    assert main(["run", str(N30), "--out", str(tmp_path / "again"), "--compare", str(first),
                 *args]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines()
                if ln.strip().startswith("fixed:"))
    assert line.endswith(f"fallen {fallen:.2%} ({fallen:.2%})") and "nan" not in line


def test_a_run_saved_with_the_old_field_name_loads_for_the_plots(tmp_path):
    from viz.plots import load_run

    run = tmp_path / "n30"
    run.mkdir()
    summary = json.loads((ROOT / "results" / "n30" / "summary.json").read_text())
    for row in summary["schemes"]:
        row["diverged_share"] = row.pop("fallen_share")
    (run / "summary.json").write_text(json.dumps(summary))
    (run / "scenario.yaml").write_text((ROOT / "results" / "n30" / "scenario.yaml").read_text())
    with pytest.warns(DeprecationWarning):
        loaded = load_run(run)
    assert loaded.rows["fixed"]["fallen_share"] == 0.06966666666666667
    assert all("diverged_share" not in r for r in loaded.rows.values())


def test_a_sweep_table_with_the_old_column_plots(tmp_path):
    from viz.plots import load_sweep, sweep_data

    pd.DataFrame({"horizon_steps": [100, 200], "scheme": ["fixed", "fixed"],
                  "diverged_share": [0.01, 0.02]}).to_parquet(tmp_path / "results.parquet")
    (tmp_path / "spec.yaml").write_text("name: s\n")
    df, axes = load_sweep(tmp_path)
    assert axes == ["horizon_steps"] and "diverged_share" not in df.columns
    (line,) = sweep_data(df, "horizon_steps", "fallen_share")
    assert list(line["y"]) == [0.01, 0.02]


def test_the_committed_results_use_the_current_names():
    summaries = sorted((ROOT / "results").rglob("summary.json"))
    assert len(summaries) >= 4
    for path in summaries:
        data = json.loads(path.read_text())
        rows = data.get("schemes") or data["rows"]  # a run's, or the RL example's
        assert rows and all("fallen_share" in r and "diverged_share" not in r for r in rows), path
    tables = sorted((ROOT / "results").rglob("*.csv"))
    with_fallen = 0
    for path in tables:
        with path.open(newline="") as fh:
            head = next(csv.reader(fh), [])
        assert "diverged_share" not in head, path
        with_fallen += "fallen_share" in head
    assert with_fallen >= 14  # the sweeps' tables, the RL and the sub-band evaluations


def test_the_docs_and_code_say_fallen():
    """"diverged" named the fallen share and its threshold before; only the compatibility
    places (and the docs' notes on them) still spell the old names."""
    allowed = {ROOT / "cosim" / "scenario" / "compat.py", ROOT / "cosim" / "results.py",
               ROOT / "docs" / "scenario.md", ROOT / "docs" / "usage.md"}
    files = [ROOT / "README.md", *(ROOT / "docs").rglob("*.md"), *(ROOT / "cosim").rglob("*.py"),
             *(ROOT / "viz").rglob("*.py"), *(ROOT / "examples").rglob("*.py"),
             *(ROOT / "scenarios").glob("*.yaml")]
    found = []
    for path in files:
        for n, line in enumerate(path.read_text().splitlines(), 1):
            for word in ("diverged_share", "diverged_cost", "diverged"):
                if word in line and path not in allowed:
                    found.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
                    break
    assert found == []
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the shipped scenarios use the current name
        for path in sorted((ROOT / "scenarios").glob("*.yaml")):
            load_scenario(path)
