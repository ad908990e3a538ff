"""Rewriting a scenario file of cosim 0.1 in the current form (``cosim migrate FILE``).

The shims of [`cosim.scenario.compat`][cosim.scenario.compat] say what to change (rename a key,
remove one, add one); [`migrate_text`][cosim.scenario.migrate.migrate_text] makes those changes in
the file's text, line by line, so its comments, order and layout stay as they were. Where that is
not possible (a section written in flow style ``{...}``, a section left empty, a quoted key) the
whole document is written out again by PyYAML, without its comments, and
[`Migration.comments_kept`][cosim.scenario.migrate.Migration] says so. Either way the result is
checked: it reads back as exactly the translated data (no value changed), it is a valid
scenario, and no shim applies to it any more.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import yaml

from cosim import yamlfile
from cosim.scenario import compat
from cosim.scenario.compat import Edit
from cosim.scenario.loading import _deepcopy, scenario_from_dict
from cosim.scenario.sections import ScenarioError
from cosim.schema import FieldError


@dataclass(frozen=True)
class Migration:
    """A scenario file in the current form: its ``text``, the ``edits`` made (none: the file
    was current already) and whether its comments were kept (``comments_kept``)."""

    text: str
    edits: tuple[Edit, ...]
    comments_kept: bool


def migrate_text(text: str, source: str) -> Migration:
    r"""The scenario file ``text`` (read from ``source``, named in errors) in the current form.

    Raises
    ------
    ScenarioError
        ``text`` is not valid YAML, not a scenario, holds a value no current file can express
        (``radio.tti_ms: 2``) or is not a valid scenario once migrated.

    Examples
    --------
    >>> from cosim.scenario import migrate_text
    >>> current = open("scenarios/n30.yaml").read()
    >>> old = current.replace("radio:\n", "radio:\n  tti_ms: 1  # the TTI\n")
    >>> m = migrate_text(old, "old.yaml")
    >>> [e.describe() for e in m.edits], m.comments_kept
    (['radio.tti_ms removed (the TTI is the fixed 1 ms)'], True)
    >>> m.text == current
    True
    """
    data = yamlfile.parse_yaml(text, source, "scenario", ScenarioError)
    if not isinstance(data, dict):
        raise ScenarioError(source, "<top>", "the file must hold a mapping of sections")
    upgraded = _deepcopy(data)
    try:
        edits = compat.upgrade(upgraded, source, warn=False)
    except FieldError as exc:
        raise ScenarioError(source, exc.key, exc.message) from None
    scenario_from_dict(upgraded, source)  # a valid scenario, read without any shim
    if not edits:
        return Migration(text, (), True)
    new = _edited(text, edits)
    if new is not None and _sections(_read_back(new)) == _sections(upgraded):
        return Migration(new, tuple(edits), True)
    dumped = yaml.safe_dump(upgraded, sort_keys=False, allow_unicode=True)
    if _read_back(dumped) != upgraded:  # pragma: no cover - PyYAML writes what it reads
        raise ScenarioError(source, "<file>", "cannot be written back unchanged; migrate it by "
                            "hand (docs/scenario.md#migrating-old-files)")
    return Migration(dumped, tuple(edits), False)


def migrate_file(path: str | os.PathLike[str]) -> Migration:
    """[`migrate_text`][cosim.scenario.migrate.migrate_text] of the file at ``path``, read with the
    limits of every cosim YAML file ([`cosim.yamlfile`][cosim.yamlfile])."""
    return migrate_text(yamlfile.read_text(path, "scenario", ScenarioError), str(path))


def _sections(data: Any) -> Any:
    """``data`` with its empty sections as ``{}`` (a section whose only key was removed reads
    back as null; the loader takes both as "all defaults")."""
    if not isinstance(data, dict):
        return data
    return {k: {} if v is None else v for k, v in data.items()}


def _read_back(text: str) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:  # pragma: no cover - an edit that broke the document: not used
        return None


def _child(node: Any, key: str) -> tuple[Any, Any] | None:
    """The (key node, value node) of ``key`` in the block mapping ``node``, or None."""
    if not isinstance(node, yaml.MappingNode) or node.flow_style:
        return None
    for k, v in node.value:
        if isinstance(k, yaml.ScalarNode) and k.value == key:
            return k, v
    return None


def _line_start(text: str, index: int) -> int | None:
    """Where the line of ``index`` starts, if only blanks stand before ``index`` on it."""
    start = text.rfind("\n", 0, index) + 1
    return start if not text[start:index].strip() else None


def _scalar(value: Any) -> str:
    return yaml.safe_dump(value, default_flow_style=True).removesuffix("\n...\n").strip()


def _edited(text: str, edits: list[Edit]) -> str | None:
    """``text`` with ``edits`` made in place, or None where they cannot be made line by line."""
    root = yaml.compose(text, Loader=yaml.SafeLoader)
    changes: list[tuple[int, int, str]] = []  # (start, end, replacement) in the text
    for edit in edits:
        section = _child(root, edit.section)
        if section is None:
            return None
        found = _child(section[1], edit.beside if edit.action == "add" else edit.key)
        if found is None:
            return None
        key, value = found
        start = _line_start(text, key.start_mark.index)
        if edit.action == "rename":
            if key.style is not None:  # a quoted key
                return None
            changes.append((key.start_mark.index, key.end_mark.index, str(edit.value)))
        elif edit.action == "add":  # a line of its own before the key it belongs with
            if start is None:
                return None
            line = " " * key.start_mark.column + f"{edit.key}: {_scalar(edit.value)}\n"
            changes.append((start, start, line))
        else:  # remove the key's line (a scalar on the same line, then at most a comment)
            if start is None or not isinstance(value, yaml.ScalarNode) or \
                    value.end_mark.line != key.start_mark.line:
                return None
            end = text.find("\n", value.end_mark.index)
            end = len(text) if end < 0 else end + 1
            rest = text[value.end_mark.index:end].strip()
            if rest and not rest.startswith("#"):
                return None
            changes.append((start, end, ""))
    for start, end, replacement in sorted(changes, reverse=True):
        text = text[:start] + replacement + text[end:]
    return text
