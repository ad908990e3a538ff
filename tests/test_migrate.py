"""Old scenario files: every compatibility shim reads its cosim 0.1 example as the same scenario,
and ``cosim migrate`` rewrites such a file in the current form (same scenario, no warning)."""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path

import pytest
import yaml

from cosim.cli import main
from cosim.scenario import ScenarioError, load_scenario, migrate_text
from cosim.scenario.compat import REMOVED_IN, SHIMS, upgrade

ROOT = Path(__file__).resolve().parents[1]
N30 = ROOT / "scenarios" / "n30.yaml"


def _base() -> dict:
    """n30's top-level keys and schemes; every section left to its defaults."""
    data = yaml.safe_load(N30.read_text())
    return {k: data[k] for k in ("name", "episodes", "horizon_steps", "seed", "schemes")}


def _same(a, b) -> bool:
    return a == dataclasses.replace(b, source=a.source)


def _load_quietly(path: Path):
    """Load ``path`` with every warning an error: a migrated file needs no shim."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return load_scenario(path)


@pytest.mark.parametrize("shim", SHIMS, ids=[s.name for s in SHIMS])
def test_each_shims_old_example_migrates_to_the_same_scenario(shim, tmp_path):
    old = tmp_path / "old.yaml"
    old.write_text(yaml.safe_dump({**_base(), **shim.example}, sort_keys=False))
    assert shim.find(yaml.safe_load(old.read_text())), "the example is one the shim translates"
    with pytest.warns(DeprecationWarning, match=f"read until cosim {REMOVED_IN}.*cosim migrate"):
        before = load_scenario(old)
    migration = migrate_text(old.read_text(), str(old))
    assert migration.edits and migration.comments_kept
    new = tmp_path / "new.yaml"
    new.write_text(migration.text)
    after = _load_quietly(new)
    assert _same(before, after)
    for section, keys in shim.example.items():  # the old keys are gone or translated
        migrated = yaml.safe_load(new.read_text())[section] or {}
        for key in keys:
            assert key not in migrated or shim.name == "fading_model"
    assert migrate_text(new.read_text(), str(new)).edits == ()  # current: nothing to do


def test_a_commented_file_keeps_its_comments_and_values(tmp_path):
    """n30.yaml written the 0.1 way (two shims at once): the migration is n30.yaml again,
    byte for byte, its comments included."""
    current = N30.read_text()
    plant = next(x for x in current.splitlines(keepends=True) if x.startswith("plant:"))
    old_text = (current.replace("fallen_cost:", "diverged_cost:")
                .replace("radio:\n", "radio:\n  tti_ms: 1             # the TTI\n")
                .replace(plant, plant + "  sampling_ms: 1\n"))
    old = tmp_path / "old.yaml"
    old.write_text(old_text)
    with pytest.warns(DeprecationWarning):
        before = load_scenario(old)
    migration = migrate_text(old_text, str(old))
    assert [e.describe() for e in migration.edits] == [
        "radio.tti_ms removed (the TTI is the fixed 1 ms)",
        "plant.sampling_ms removed (the plant step is the fixed 1 ms)",
        "metrics.diverged_cost -> metrics.fallen_cost"]
    assert migration.comments_kept
    assert migration.text == current
    new = tmp_path / "new.yaml"
    new.write_text(migration.text)
    assert _same(before, _load_quietly(new)) and _same(before, load_scenario(N30))


def test_a_block_fading_time_without_a_model_becomes_fading_model_block(tmp_path):
    text = N30.read_text()
    line = next(x for x in text.splitlines(keepends=True) if x.startswith("  fading_model:"))
    old_text = text.replace(line, "").replace("fading_coherence_ms: 0 ", "fading_coherence_ms: 5 ")
    migration = migrate_text(old_text, "old.yaml")
    assert migration.comments_kept
    assert "  fading_model: block\n  fading_coherence_ms: 5 " in migration.text
    new = tmp_path / "new.yaml"
    new.write_text(migration.text)
    assert _load_quietly(new).channel.fading_model == "block"


def test_a_flow_style_section_is_written_out_again_without_comments(tmp_path):
    old = tmp_path / "old.yaml"
    old.write_text("# my study\n" + yaml.safe_dump(_base(), sort_keys=False)
                   + "radio: {tti_ms: 1, bandwidth_hz: 2.0e+6}\n")
    with pytest.warns(DeprecationWarning):
        before = load_scenario(old)
    migration = migrate_text(old.read_text(), str(old))
    assert not migration.comments_kept and "# my study" not in migration.text
    new = tmp_path / "new.yaml"
    new.write_text(migration.text)
    after = _load_quietly(new)
    assert _same(before, after) and after.radio.bandwidth_hz == 2.0e6


def test_values_no_current_file_can_express_are_refused():
    data = {**_base(), "radio": {"tti_ms": 2}}
    with pytest.raises(ScenarioError, match=r"radio\.tti_ms: the TTI is the fixed 1 ms"):
        migrate_text(yaml.safe_dump(data), "old.yaml")
    with pytest.raises(Exception, match="old name"):
        upgrade({"metrics": {"diverged_cost": 1.0, "fallen_cost": 2.0}}, "x", warn=False)


# ---- the command ------------------------------------------------------------------------
def _old_file(tmp_path: Path) -> Path:
    old = tmp_path / "old.yaml"
    old.write_text(N30.read_text().replace("fallen_cost:", "diverged_cost:"))
    return old


def test_migrate_prints_the_file_and_notes_the_changes(tmp_path, capsys):
    old = _old_file(tmp_path)
    assert main(["migrate", str(old)]) == 0
    out, err = capsys.readouterr()
    assert out == N30.read_text()
    assert err == (f"cosim: {old}: metrics.diverged_cost -> metrics.fallen_cost; "
                   "comments kept\n")
    assert "diverged_cost" in old.read_text()  # untouched without --in-place


def test_migrate_writes_a_new_file_or_in_place(tmp_path, capsys):
    old = _old_file(tmp_path)
    out = tmp_path / "new.yaml"
    assert main(["migrate", str(old), "-o", str(out)]) == 0
    assert out.read_text() == N30.read_text() and capsys.readouterr().out == ""
    assert main(["migrate", str(old), "-o", str(out)]) == 2  # never over an existing file
    assert "already exists" in capsys.readouterr().err
    assert main(["migrate", str(old), "--in-place"]) == 0
    assert old.read_text() == N30.read_text()
    assert main(["migrate", str(old), "--in-place"]) == 0
    assert "already in the current form" in capsys.readouterr().err


@pytest.mark.parametrize("text,words", [
    ("radio:\n  tti_ms: 2\n", "radio.tti_ms: the TTI is the fixed 1 ms"),
    ("name: [unclosed\n", "not valid YAML"),
    ("- a list\n", "<top>: the file must hold a mapping of sections"),
])
def test_migrate_refuses_a_bad_file_in_one_line(tmp_path, capsys, text, words):
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    out = tmp_path / "out.yaml"
    assert main(["migrate", str(bad), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("cosim: error: ") and words in err, err
    assert not out.exists() and bad.read_text() == text


def test_a_command_on_an_old_file_says_once_how_to_migrate_it(tmp_path, capsys):
    text = N30.read_text()
    line = next(x for x in text.splitlines(keepends=True) if x.startswith("  fading_model:"))
    old = tmp_path / "old.yaml"
    old.write_text(text.replace(line, "").replace("fading_coherence_ms: 0 ",
                                                  "fading_coherence_ms: 5 ")
                   .replace("fallen_cost:", "diverged_cost:"))
    assert main(["rates", str(old), "--episodes", "1", "--schemes", "fixed",
                 "--set", "deployment.subnetworks=3"]) == 0
    err = capsys.readouterr().err
    assert err == (f"cosim: note: {old} is written the old way (channel.fading_coherence_ms "
                   "without channel.fading_model; metrics.diverged_cost), read only until "
                   f"cosim {REMOVED_IN}; `cosim migrate {old} --in-place` rewrites it\n")
