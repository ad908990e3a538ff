"""Overrides: ``section.key=value`` strings (the CLI's ``--set``) applied to a file's plain data
before it is checked, so an override is checked like the file itself.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from cosim import yamlfile
from cosim.schema import FieldError, check
from cosim.yamlfile import InputError


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``section.key=value`` and read the value as a YAML scalar or list."""
    if "=" not in text:
        raise FieldError(text, "an override must look like section.key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise FieldError(text, "an override must look like section.key=value")
    try:
        value = yamlfile.parse_yaml(raw, "--set", "value") if raw.strip() else ""
    except InputError as exc:
        raise FieldError(key, f"cannot read value {raw!r}: {exc.message}") from None
    return key, value


def _apply_override(data: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    node = data
    for part in parts[:-1]:
        nxt = node.get(part)
        if nxt is None:
            nxt = node[part] = {}
        check(isinstance(nxt, dict), key, f"{part!r} is not a section")
        node = nxt
    node[parts[-1]] = value


def apply_overrides(data: dict[str, Any], overrides: Sequence[str]) -> None:
    """Apply each ``section.key=value`` of ``overrides`` to ``data`` in place, in order."""
    for text in overrides:
        _apply_override(data, *parse_override(text))
