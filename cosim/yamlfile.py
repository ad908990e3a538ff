"""The one YAML reader of cosim: scenarios, sweep specs, chosen.yaml, ``--set`` values.

Every YAML document cosim reads from a file goes through [`read_yaml`][cosim.yamlfile.read_yaml]
(values given on the command line through [`parse_yaml`][cosim.yamlfile.parse_yaml]), read
defensively, with the same limits and the same one-line errors everywhere:

- a regular file (a FIFO, a device or a folder is refused without blocking);
- at most [`MAX_FILE_BYTES`][cosim.limits.MAX_FILE_BYTES] bytes, read before parsing (a larger file
  is refused unread);
- UTF-8 text (the line of the first bad byte is named);
- no duplicate keys in a mapping (both lines are named: PyYAML alone keeps the last silently);
- at most [`MAX_NODES`][cosim.limits.MAX_NODES] values, counted with aliases expanded ("billion
  laughs");
- YAML's safe schema only (no Python objects), nesting bounded by the recursion limit.

A refusal is an [`InputError`][cosim.errors.InputError] (or the subclass the caller asks for, e.g.
[`ScenarioError`][cosim.scenario.ScenarioError]) naming the file, the place (a line or a key) and
what is wrong, so a command prints one line and exits with code 2.
"""

from __future__ import annotations

import os
import stat
import typing
from collections.abc import Mapping
from typing import Any

import yaml

from cosim.errors import InputError  # noqa: F401 - the error of every refused input
from cosim.limits import MAX_FILE_BYTES, MAX_NODES  # declared once, in cosim/limits.py

__all__ = ["MAX_FILE_BYTES", "MAX_NODES", "InputError", "parse_yaml", "read_text", "read_yaml"]


class _Refused(Exception):
    def __init__(self, key: str, message: str) -> None:
        self.key, self.message = key, message


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader that refuses duplicate keys (naming their lines) and counts the
    nodes it composes, so an alias bomb stops early."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self.nodes = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        self.nodes += 1
        if self.nodes > MAX_NODES:
            raise _Refused("<file>", f"more than {MAX_NODES} values")
        return super().compose_node(parent, index)

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, int] = {}
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                line = key_node.start_mark.line + 1
                if isinstance(key, typing.Hashable) and key in seen:
                    raise _Refused(f"line {line}", f"duplicate key {key!r} (first on line "
                                   f"{seen[key]}); give each key once")
                if isinstance(key, typing.Hashable):
                    seen[key] = line
        return super().construct_mapping(node, deep=deep)


def _count_values(v: Any, budget: list[int]) -> None:
    """Count the values of ``v`` as if aliases were copied; stop past
    [`MAX_NODES`][cosim.limits.MAX_NODES]."""
    budget[0] -= 1
    if budget[0] < 0:
        raise _Refused("<file>", f"more than {MAX_NODES} values once its aliases are expanded")
    if isinstance(v, Mapping):
        for x in v.values():
            _count_values(x, budget)
    elif isinstance(v, list):
        for x in v:
            _count_values(x, budget)


def parse_yaml(text: str, source: str, what: str = "document",
               error: type[InputError] = InputError) -> Any:
    """The YAML document in ``text`` (already decoded), with the limits of
    [`read_yaml`][cosim.yamlfile.read_yaml] but the file size; ``what`` names the kind of document
    in messages ("not a scenario")."""
    loader = None
    try:
        loader = _Loader(text)  # its reader refuses NUL and other non-printable characters
        data = loader.get_single_data()
        _count_values(data, [MAX_NODES])
    except _Refused as exc:
        whole = exc.key == "<file>"  # a limit of the whole document, not of one line
        raise error(source, exc.key, f"{exc.message}; not a {what}" if whole
                    else exc.message) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark else "<file>"
        raise error(source, where, f"not valid YAML: {getattr(exc, 'problem', exc)}") from None
    except RecursionError:
        raise error(source, "<file>", f"nested too deeply; not a {what}") from None
    finally:
        if loader is not None:
            loader.dispose()
    return data


def read_yaml(path: str | os.PathLike[str], what: str = "document",
              error: type[InputError] = InputError) -> Any:
    """The YAML document of the file at ``path``, read defensively (the limits above).
    Raises ``error`` (an [`InputError`][cosim.errors.InputError] subclass) naming the file and the
    line."""
    return parse_yaml(read_text(path, what, error), str(path), what, error)


def read_text(path: str | os.PathLike[str], what: str = "document",
              error: type[InputError] = InputError) -> str:
    """The text of the YAML file at ``path``, unparsed: a regular file of at most
    [`MAX_FILE_BYTES`][cosim.limits.MAX_FILE_BYTES] bytes of UTF-8 (``error`` otherwise)."""
    source = str(path)
    try:  # non-blocking open: a FIFO or a device is refused instead of waiting forever
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise error(source, "<file>", f"cannot read: not a regular file; not a {what}")
            raw = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise error(source, "<file>", f"cannot read: {exc.strerror}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise error(source, "<file>", f"larger than {MAX_FILE_BYTES // 1000} kB; not a {what}")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise error(source, f"line {line}", f"not UTF-8 text (byte "
                    f"0x{raw[exc.start]:02x})") from None
    return text
