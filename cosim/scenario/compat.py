"""Every compatibility shim for scenario files written by cosim 0.1, in one place; they end in
cosim 0.3 ([`REMOVED_IN`][cosim.scenario.compat.REMOVED_IN]).

A shim recognises a key of an old file and says how it is written now, as
[`Edit`][cosim.scenario.compat.Edit]s (rename a key, remove it, add one); the loader applies them
before it checks the file ([`upgrade`][cosim.scenario.compat.upgrade]), with a
``DeprecationWarning`` naming the file and the key, and ``cosim migrate FILE`` writes them into
the file itself ([`cosim.scenario.migrate`][cosim.scenario.migrate]), so that file loads without
any shim. No shim changes a value: the old file and its migration are the same
[`Scenario`][cosim.scenario.whole.Scenario].

The shims of scenario files ([`SHIMS`][cosim.scenario.compat.SHIMS], each with an example of the
old form):

- ``fading_model``: ``channel.fading_coherence_ms: k > 0`` without ``channel.fading_model``
  meant block fading (``fading_model: block`` is added);
- ``step_lengths``: ``radio.tti_ms`` and ``plant.sampling_ms`` are gone (both are the fixed 1 ms,
  [`TTI_MS`][cosim.timing.TTI_MS]): 1 is removed, any other value refused;
- ``key_names``: keys under their old names ([`RENAMED_KEYS`][cosim.scenario.compat.RENAMED_KEYS]:
  ``metrics.diverged_cost`` is ``metrics.fallen_cost``).

The compatibility of stored results is not a file shim and stays where the results are read
(listed here so every place is known; each ends with the old results it reads):

- [`cosim.results.upgraded_summary`][cosim.results.upgraded_summary] and
  [`RENAMED_SUMMARY_KEYS`][cosim.results.RENAMED_SUMMARY_KEYS]: summary fields under old names
  (``diverged_share``) in ``summary.json`` of runs and sweep tables, read until cosim 0.3 (by
  ``cosim run --compare``, ``cosim plot`` and ``viz.plots``);
- [`cosim.sweep.identity.legacy_sha`][cosim.sweep.identity.legacy_sha]: the identity of sweep stores
  made before the model identity (recognised and upgraded once, in
  [`cosim.sweep.store.Store.open`][cosim.sweep.store.Store.open]);
- [`Scenario.model_dict`][cosim.scenario.whole.Scenario.model_dict] with
  [`LATER_KEYS`][cosim.scenario.whole.LATER_KEYS] and the old names of
  [`RENAMED_KEYS`][cosim.scenario.compat.RENAMED_KEYS]: the identity of a model as studies and sweep
  stores made before a key existed (or was renamed) saw it;
- ``cosim.tuning``: a ``chosen.yaml`` or a study made before ``--objectives`` (read with the
  paper's objectives) or before validation (reported as not validated);
- ``cosim.sweep.spec``: sweep specs' CICA entries written before scheme kinds existed;
- ``channel.fading_generator: stream`` is not a shim but a model: it reproduces results stored
  before the counter-based generator ([`cosim.fading`][cosim.fading]).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

from cosim.schema import check
from cosim.timing import TTI_MS

REMOVED_IN = "0.3"
"""The cosim version without these shims: files they translate must be migrated before
(``cosim migrate FILE``)."""


class OldKeyWarning(DeprecationWarning):
    """A file read through a shim: ``subject`` names the old key (the message says what it is
    now, that it is read until cosim 0.3 and that ``cosim migrate`` rewrites the file)."""

    def __init__(self, message: str, subject: str) -> None:
        super().__init__(message)
        self.subject = subject


@dataclass(frozen=True)
class Edit:
    """One change of an old file into the current form: in ``section``, ``rename`` ``key`` to
    ``value``, ``remove`` ``key``, or ``add`` ``key: value`` beside the key ``beside``."""

    section: str
    key: str
    action: Literal["rename", "remove", "add"]
    value: Any = None
    beside: str = ""
    why: str = ""

    @property
    def subject(self) -> str:
        """What of the old file the edit is about (``channel.fading_coherence_ms without
        channel.fading_model`` for an added key)."""
        if self.action == "add":
            return f"{self.section}.{self.beside} without {self.section}.{self.key}"
        return f"{self.section}.{self.key}"

    def describe(self) -> str:
        """The edit in a few words (``metrics.diverged_cost -> metrics.fallen_cost``)."""
        where = f"{self.section}.{self.key}"
        if self.action == "rename":
            return f"{where} -> {self.section}.{self.value}"
        if self.action == "remove":
            return f"{where} removed ({self.why})"
        return f"{where}: {self.value} added ({self.why})"

    def apply(self, data: dict[str, Any]) -> None:
        """Make the edit in the plain data of a file."""
        node = data[self.section]
        if self.action == "rename":
            node[self.value] = node.pop(self.key)
        elif self.action == "remove":
            node.pop(self.key)
        else:
            node[self.key] = self.value


def _legacy_fading_model(data: dict[str, Any]) -> list[Edit]:
    """Scenarios saved before ``channel.fading_model`` existed gave block fading by a
    coherence time alone: ``fading_coherence_ms: k > 0`` without a model means ``block``."""
    ch = data.get("channel")
    if isinstance(ch, dict) and "fading_model" not in ch:
        k = ch.get("fading_coherence_ms", 0)
        if isinstance(k, int) and not isinstance(k, bool) and k > 0:
            return [Edit("channel", "fading_model", "add", "block", beside="fading_coherence_ms",
                         why="a coherence time alone meant block fading")]
    return []


_REMOVED_STEP_KEYS = {("radio", "tti_ms"): "the TTI", ("plant", "sampling_ms"): "the plant step"}


def _legacy_step_lengths(data: dict[str, Any]) -> list[Edit]:
    """``radio.tti_ms`` and ``plant.sampling_ms`` are gone (both are the fixed 1 ms,
    [`TTI_MS`][cosim.timing.TTI_MS]). Files saved with them (``results/*/scenario.yaml``) still load
    when the value is 1; any other value is refused with the reason."""
    edits = []
    for (sec, key), what in _REMOVED_STEP_KEYS.items():
        node = data.get(sec)
        if isinstance(node, dict) and key in node:
            v = node[key]
            check(v == TTI_MS and not isinstance(v, bool), f"{sec}.{key}",
                   f"{what} is the fixed 1 ms of the model (numerology 0; the key is gone and "
                   f"only 1 is accepted from old files): a shorter TTI is a scheme's "
                   f"sub-slots, e.g. round_robin subslots")
            edits.append(Edit(sec, key, "remove", why=f"{what} is the fixed 1 ms"))
    return edits


RENAMED_KEYS: dict[tuple[str, str], str] = {("metrics", "fallen_cost"): "diverged_cost"}
"""Scenario keys that had another name before, and that name: (section, key) -> old key.
Files with the old name are read until cosim 0.3 (``_legacy_key_names``), and
[`Scenario.model_dict`][cosim.scenario.whole.Scenario.model_dict] spells the identity of a model
with it, so studies and sweep stores made before the rename are the same model."""


def _legacy_key_names(data: dict[str, Any]) -> list[Edit]:
    """Deprecated, read until cosim 0.3: a key under its old name
    ([`RENAMED_KEYS`][cosim.scenario.compat.RENAMED_KEYS], ``metrics.diverged_cost``, now
    ``metrics.fallen_cost``) is read as the new one; a file (or ``--set``) giving both names is
    refused."""
    edits = []
    for (sec, key), old in RENAMED_KEYS.items():
        node = data.get(sec)
        if not (isinstance(node, dict) and old in node):
            continue
        check(key not in node, f"{sec}.{old}",
              f"is the old name of {sec}.{key}; give {sec}.{key} only")
        edits.append(Edit(sec, old, "rename", key))
    return edits


@dataclass(frozen=True)
class Shim:
    """One translation of old files: ``find(data)`` lists its edits of the file's plain data
    (or refuses a value no current file can express, with a
    [`FieldError`][cosim.schema.FieldError]); ``example`` is a fragment of a cosim 0.1 file it
    translates (the tests migrate each)."""

    name: str
    find: Callable[[dict[str, Any]], list[Edit]]
    example: dict[str, dict[str, Any]]


SHIMS: tuple[Shim, ...] = (
    Shim("fading_model", _legacy_fading_model, {"channel": {"fading_coherence_ms": 10}}),
    Shim("step_lengths", _legacy_step_lengths, {"radio": {"tti_ms": 1},
                                                 "plant": {"sampling_ms": 1}}),
    Shim("key_names", _legacy_key_names, {"metrics": {"diverged_cost": 500.0}}),
)
"""The shims of scenario files, in the order the loader applies them."""


def upgrade(data: dict[str, Any], source: str, warn: bool = True) -> list[Edit]:
    """Translate the old keys of ``data`` (a file's plain data, overrides applied) in place;
    returns the edits made. With ``warn``, each edit is an
    [`OldKeyWarning`][cosim.scenario.compat.OldKeyWarning] (a ``DeprecationWarning``) naming
    ``source`` and the key (read until cosim 0.3; ``cosim migrate FILE`` rewrites an old
    file)."""
    done: list[Edit] = []
    for shim in SHIMS:
        for edit in shim.find(data):
            if warn:
                warnings.warn(OldKeyWarning(
                    f"{source}: {edit.subject} is deprecated (read until cosim {REMOVED_IN}): "
                    f"{_now(edit)}; `cosim migrate FILE` rewrites an old file", edit.subject),
                    stacklevel=4)
            edit.apply(data)
            done.append(edit)
    return done


def _now(edit: Edit) -> str:
    if edit.action == "rename":
        return f"it is now {edit.section}.{edit.value}"
    if edit.action == "remove":
        return f"the key is gone ({edit.why})"
    return f"give {edit.section}.{edit.key}: {edit.value} ({edit.why})"
