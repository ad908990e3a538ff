"""End-to-end CLI runs and the one-line errors of bad input."""

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from cosim.cli import main
from cosim.engine import simulate
from cosim.scenario import ScenarioError, load_scenario, parse_override
from tests.conftest import N30

TINY = ["--set", "deployment.subnetworks=4", "--set", "horizon_steps=120", "--no-progress"]


def test_run_writes_table_and_run_directory(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", str(N30), "--episodes", "3", "--schemes", "no_interference,fixed,rr5",
                 "--seed", "7", "--out", str(out), *TINY])
    assert code == 0
    text = capsys.readouterr().out
    assert "p99 LQR" in text and "rr5" in text and "paper p99" not in text  # N=4: no paper row
    df = pd.read_csv(out / "mean_lqr.csv")
    assert len(df) == 3 * 3 * 4 and set(df.scheme) == {"no_interference", "fixed", "rr5"}
    summary = json.loads((out / "summary.json").read_text())
    rows = {r["scheme"]: r for r in summary["schemes"]}
    assert rows["fixed"]["p99_mean_lqr"] == pytest.approx(
        df[df.scheme == "fixed"].mean_lqr.quantile(0.99))
    assert sum(rows["rr5"]["hist_abs_theta"]) == 3 * 4 * 120
    resolved = yaml.safe_load((out / "scenario.yaml").read_text())
    assert resolved["deployment"]["subnetworks"] == 4 and resolved["horizon_steps"] == 120
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_console_script_runs(tmp_path):
    out = tmp_path / "r"
    proc = subprocess.run([sys.executable, "-m", "cosim.cli", "run", str(N30), "--episodes", "1",
                           "--schemes", "cica", "--out", str(out), *TINY],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "cica" in proc.stdout and (out / "summary.json").exists()


def write(tmp_path: Path, change) -> Path:
    data = yaml.safe_load(N30.read_text())
    change(data)
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


BAD = [
    (lambda d: d["traffic"].update(colour="red"), "traffic.colour", "unknown key"),
    (lambda d: d["traffic"].update(period_ms=-2), "traffic.period_ms", "positive"),
    (lambda d: d["traffic"].update(period_ms="two"), "traffic.period_ms", "whole number"),
    (lambda d: d["radio"].update(p_max_dbm=90), "radio.p_max_dbm", "sane"),
    (lambda d: d["schemes"].update(magic={}), "schemes.magic.kind", "unknown scheme kind"),
    (lambda d: d["schemes"]["cica"].update(k=-1), "schemes.cica.k", "> 0"),
    (lambda d: d["deployment"].update(subnetworks=500), "deployment.subnetworks",
     "cannot be placed"),
    (lambda d: d.pop("episodes"), "episodes", "required"),
]


@pytest.mark.parametrize("change,key,words", BAD)
def test_bad_scenario_is_one_line_and_exit_2(tmp_path, capsys, change, key, words):
    path = write(tmp_path, change)
    out = tmp_path / "never"
    assert main(["run", str(path), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert str(path) in err and key in err and words in err
    assert not out.exists() and [p.name for p in tmp_path.iterdir()] == ["bad.yaml"]


def test_placement_failure_at_run_time_leaves_nothing(tmp_path, capsys):
    # passes the packing bound but random placement jams: refused at run time, cleanly
    out = tmp_path / "run"
    code = main(["run", str(N30), "--out", str(out), "--episodes", "1", "--no-progress",
                 "--set", "deployment.subnetworks=80",
                 "--set", "deployment.placement_attempts=500"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "deployment.subnetworks" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv,words", [
    (["--schemes", "cica,warp"], "no scheme 'warp'"),
    (["--episodes", "-3"], "must be >= 1"),
    (["--seed", "-1"], "--seed"),
    (["--set", "traffic.period_ms"], "section.key=value"),
    (["--set", "nosuch.key=1"], "nosuch"),
])
def test_bad_flags_exit_2(tmp_path, capsys, argv, words):
    code = main(["run", str(N30), "--out", str(tmp_path / "x"), "--no-progress", *argv])
    assert code == 2 and words in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_missing_and_malformed_files(tmp_path, capsys):
    assert main(["run", str(tmp_path / "none.yaml")]) == 2
    assert "cannot read" in capsys.readouterr().err
    p = tmp_path / "broken.yaml"
    p.write_text("name: [unclosed\n")
    assert main(["run", str(p)]) == 2
    assert "not valid YAML" in capsys.readouterr().err


@settings(max_examples=60, deadline=None)
@given(key=st.from_regex(r"[a-z_]{1,8}(\.[a-z_]{1,8}){0,2}", fullmatch=True),
       value=st.one_of(st.integers(-10**6, 10**6), st.booleans(),
                       st.text(alphabet="abcxyz", min_size=1, max_size=5)))
def test_override_parser_round_trips(key, value):
    k, v = parse_override(f"{key}={yaml.safe_dump(value).splitlines()[0]}")
    assert k == key and v == value


@settings(max_examples=40, deadline=None)
@given(st.integers(-5, 0))
def test_non_positive_periods_are_refused(period):
    with pytest.raises(ScenarioError, match="traffic.period_ms"):
        load_scenario(N30, overrides=[f"traffic.period_ms={period}"])


def test_bench_measures_each_batch_size(capsys):
    code = main(["bench", str(N30), "--schemes", "fixed,rr5", "--episodes", "1,2",
                 "--no-compile", "--set", "deployment.subnetworks=4", "--set", "horizon_steps=50"])
    assert code == 0
    out = capsys.readouterr().out
    rows = [line.split() for line in out.splitlines() if line.split()[:1] in (["fixed"], ["rr5"])]
    assert [(r[0], r[1]) for r in rows] == [(s, n) for s in ("fixed", "rr5") for n in ("1", "2")]
    for r in rows:  # E episodes x 50 steps x 4 plants in "wall s" seconds (2 decimals)
        wall, rate = float(r[2]), float(r[3].replace(",", ""))
        assert rate > 0 and rate * (wall - 0.005) <= int(r[1]) * 200 <= rate * (wall + 0.005)


def test_run_prints_the_numbers_of_a_direct_simulation(tmp_path, capsys):
    """Each printed row of ``cosim run`` is the summary of simulate() with the same scenario
    and seed, in the table's formats (p99, median, mean, fallen, FR, SINR, delivered,
    dropped: both shares of the packets generated)."""
    assert main(["run", str(N30), "--episodes", "2", "--schemes", "fixed,cica", "--seed", "5",
                 "--out", str(tmp_path / "r"), *TINY]) == 0
    lines = capsys.readouterr().out.splitlines()
    rows = {ln.split()[0]: ln.split() for ln in lines if ln.split()[:1] in (["fixed"], ["cica"])}
    sc = load_scenario(N30, ["deployment.subnetworks=4", "horizon_steps=120"])
    for name in ("fixed", "cica"):
        s = simulate(sc, name, episodes=2, seed=5).summary()
        want = [name, f"{s['p99_mean_lqr']:.3g}", f"{s['median_mean_lqr']:.3g}",
                f"{s['mean_mean_lqr']:.3g}", f"{s['fallen_share']:.2%}",
                f"{s['failure_rate']:.2e}", f"{s['mean_sinr_db']:.1f}",
                f"{s['delivered_share']:.3f}", f"{s['dropped_share']:.3f}"]
        assert s["dropped_share"] == s["packets_dropped"] / s["packets_generated"]
        assert rows[name] == want


def test_a_cold_kernel_cache_is_said_once_on_a_terminal(tmp_path, monkeypatch):
    """The first run after an install compiles the kernels for ~10 s: one line on a terminal
    says so (never on a pipe or a file: scripts and tests read stderr)."""
    import io

    from cosim import kernels
    from cosim.commands.common import note_first_compile

    assert kernels.cache_is_cold([tmp_path / "none", tmp_path])
    (tmp_path / "advance-1.py311.nbi").write_bytes(b"")
    assert not kernels.cache_is_cold([tmp_path])

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    for tty, cold, said in ((True, True, 1), (False, True, 0), (True, False, 0)):
        err = Terminal() if tty else io.StringIO()
        monkeypatch.setattr("sys.stderr", err)
        monkeypatch.setattr(kernels, "COLD", cold)
        note_first_compile()
        note_first_compile()  # once per process
        assert err.getvalue().count("compiling the engine's kernels") == said


@pytest.mark.parametrize("good", [True, False])
def test_a_closed_stderr_changes_no_exit_code(tmp_path, good):
    """stderr closed (``2>&-``): a run still saves and exits 0, bad input still exits 2, and
    nothing crashes on the missing stream."""
    import os

    out = tmp_path / "run"
    argv = [sys.executable, "-m", "cosim.cli", "run", str(N30), "--episodes", "1",
            "--schemes", "fixed", "--out", str(out), *TINY]
    if not good:
        argv += ["--set", "traffic.period_ms=0"]
    proc = subprocess.run(argv, stdout=subprocess.PIPE, text=True, timeout=120,
                          preexec_fn=lambda: os.close(2))
    assert proc.returncode == (0 if good else 2)
    assert out.exists() == good
    if good:
        assert "saved to" in proc.stdout
