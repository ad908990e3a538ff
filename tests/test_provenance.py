"""What a result was made with: recorded in summary.json, compared by ``cosim run --compare``,
and the constraints file that reinstalls the committed results' libraries."""

from __future__ import annotations

import json
import re
from importlib import metadata

import numpy as np
import pytest
import scipy

from cosim.cli import main
from cosim.provenance import PACKAGES, differences, made_with
from tests.conftest import N30, ROOT

TINY = ["--set", "deployment.subnetworks=4", "--set", "horizon_steps=60", "--no-progress",
        "--episodes", "2", "--schemes", "fixed,cica"]


def test_made_with_names_this_installation():
    m = made_with()
    assert m["packages"]["numpy"] == np.__version__ and m["packages"]["scipy"] == scipy.__version__
    assert set(m["packages"]) == set(PACKAGES)
    # scipy's LAPACK solves the DARE behind the LQR gain: its BLAS kernel is what matters
    assert re.fullmatch(r"\S+ \S+ \S+", m["blas"]["scipy"])
    assert json.loads(json.dumps(m)) == m


def test_differences_name_each_changed_library():
    m = made_with()
    other = {**m, "python": "3.9.0", "packages": {**m["packages"], "numpy": "1.0"},
             "blas": {**m["blas"], "scipy": "openblas 0.1 Prescott"}}
    assert differences(m, m) == []
    assert differences(other, m) == [
        "python 3.9.0 -> " + m["python"], f"numpy 1.0 -> {m['packages']['numpy']}",
        f"scipy openblas 0.1 Prescott -> {m['blas']['scipy']}"]


def test_run_records_what_it_was_made_with_and_compares(tmp_path, capsys):
    first = tmp_path / "first"
    assert main(["run", str(N30), "--out", str(first), *TINY]) == 0
    summary = json.loads((first / "summary.json").read_text())
    assert summary["made_with"] == made_with()
    capsys.readouterr()
    # the same libraries: each scheme beside the compared run, the same numbers, no note
    assert main(["run", str(N30), "--out", str(tmp_path / "again"), "--compare", str(first),
                 *TINY]) == 0
    text = capsys.readouterr().out
    fixed = next(r for r in summary["schemes"] if r["scheme"] == "fixed")
    line = next(ln for ln in text.splitlines() if ln.strip().startswith("fixed:"))
    assert f"p99 {fixed['p99_mean_lqr']:.4g} (there {fixed['p99_mean_lqr']:.4g})" in line
    assert "note:" not in text
    # made elsewhere: one line names what differs
    summary["made_with"]["packages"]["numba"] = "0.1"
    (first / "summary.json").write_text(json.dumps(summary))
    assert main(["run", str(N30), "--out", str(tmp_path / "third"), "--compare", str(first),
                 *TINY]) == 0
    notes = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("note:")]
    assert len(notes) == 1 and f"numba 0.1 -> {metadata.version('numba')}" in notes[0]
    assert "Monte Carlo error" in notes[0]


def test_compare_with_an_unreadable_run_is_one_line_and_exit_2(tmp_path, capsys):
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "summary.json").write_text("[1, 2]")
    for target, words in ((tmp_path / "none", "cannot read"), (tmp_path / "bad", "no schemes")):
        assert main(["run", str(N30), "--out", str(tmp_path / "o"), "--compare", str(target),
                     *TINY]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "--compare" in err and words in err
        assert not (tmp_path / "o").exists()


def test_constraints_pin_every_recorded_package():
    """constraints/results.txt pins the versions the committed results record."""
    pins = dict(line.split("==") for line in (ROOT / "constraints" / "results.txt")
                .read_text().splitlines() if "==" in line and not line.startswith("#"))
    committed = json.loads((ROOT / "results" / "n30" / "summary.json").read_text())["made_with"]
    for name, version in committed["packages"].items():
        if name != "cosim" and version is not None:
            assert pins.get(name) == version, name


@pytest.mark.parametrize("density", ["n25", "n30", "n35"])
def test_committed_table2_records_its_libraries(density):
    m = json.loads((ROOT / "results" / density / "summary.json").read_text())["made_with"]
    assert set(m["packages"]) == set(PACKAGES) and m["blas"]
