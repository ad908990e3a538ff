"""The documentation's tables, generated from the code so that they cannot go stale.

A generated block in a page sits between two comments::

    <!-- generated: limits (python -m tools.docs_tables) -->
    ...
    <!-- end generated: limits -->

and this tool rewrites what is between them:

- ``scheme-kinds`` (docs/scenario.md): the built-in scheme kinds of the registry
  (``cosim.registry``, filled by ``cosim.schemes``), each with its ``PARAMS`` and defaults, the
  built-in allocators and power policies of the ``subband`` kind;
- ``limits`` (docs/robustness.md): every limit of ``cosim.limits`` with its value;
- ``cli-help`` (docs/cli.md): ``cosim --help`` and every sub-command's ``--help``.

The words the code does not hold (what a scheme is, what a limit refuses) are in
``SCHEME_WORDS`` and ``LIMIT_WORDS`` below; a kind or a limit missing there gets the
first sentence of its docstring. ``tests/test_docs.py`` fails when a committed table differs
from the generated one.

    python -m tools.docs_tables           # rewrite the blocks
    python -m tools.docs_tables --check   # exit 1 if a block is stale
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import os
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
LIMITS_MODULE = "cosim.limits"
HELP_COLUMNS = 100

BLOCK = re.compile(r"(?P<open><!-- generated: (?P<name>[\w-]+) \(python -m tools\.docs_tables\)"
                   r" -->\n)(?P<body>.*?)(?P<close><!-- end generated: (?P=name) -->)", re.S)
"""A generated block of a page: its opening comment, its body, its closing comment."""

SCHEME_WORDS = {
    "no_interference": "every sensor at Pmax, noise only: the bound",
    "fixed": "the same power for every sensor with data",
    "round_robin": "I sub-slots per TTI, each owned by one subnetwork",
    "cica": "the CICA curve, eq. (8) ([tuning](tuning.md))",
    "mpr": "max product rate ([parameters](mpr.md#parameters))",
    "subband": "with `radio.subbands` >= 2: an allocator plus a power policy "
               "([sub-bands](subbands.md))",
}
"""Kind -> what the scheme does, in the words of docs/scenario.md."""

CHOICES = {
    ("cica", "cost_source"): ("plant", "controller"),
    ("mpr", "solver"): ("compiled", "numpy"),
}
"""(kind, parameter) -> the values a text parameter takes (its check is a function)."""

SCHEME_NOTES = {"subband": "and a plugin allocator's or power's own"}
"""Kind -> what follows its parameters."""

LIMIT_WORDS = {
    "MAX_FILE_BYTES": "a YAML file (scenario, sweep spec, chosen.yaml) over 1 MB",
    "MAX_NODES": "YAML values once aliases are expanded",
    "SCENARIO": "a scenario's sizes (`cosim.scenario.LIMITS`)",
    "MAX_WORK": "episodes x steps x N x links per receiver of one run",
    "MAX_BATCH_BYTES": "bytes of one batch, estimated from its medium (`bench --episodes`, "
                       "`--batch`)",
    "MAX_SNAPSHOTS": "`rates --episodes`",
    "MAX_SWEEP_TASKS": "tasks of one sweep unless `--max-tasks`",
    "MAX_TRIALS": "`tune --trials`",
    "MAX_EI_CANDIDATES": "EI candidates per parameter of one TPE step (`tune --ei-candidates`)",
    "MAX_NAME_CHARS": "a name that becomes part of a path",
    "MAX_PATH_CHARS": "a path",
    "MAX_COMPONENT_BYTES": "one component of a path",
    "MAX_TIMEOUT_S": "a `--timeout` (finite, > 0)",
}
"""Limit -> what it refuses, in the words of docs/robustness.md."""


def number(value: float) -> str:
    """A limit's value as the docs write it: ``100 000``, ``4000``, ``2e7``, ``1e13``.

    Examples
    --------
    >>> [number(v) for v in (255, 4000, 100_000, 1_000_000, 20_000_000, 1e13, 0.5)]
    ['255', '4000', '100 000', '1 000 000', '2e7', '1e13', '0.5']
    """
    if isinstance(value, float) and not value.is_integer():
        return f"{value:g}"
    whole = int(value)
    if whole >= 10_000_000:
        mantissa, exponent = f"{whole:.0e}".split("e")
        if float(mantissa) * 10 ** int(exponent) == whole:
            return f"{mantissa}e{int(exponent)}"
    return f"{whole:,}".replace(",", " ") if whole >= 10_000 else str(whole)


def _default(value: Any, why: str) -> str:
    """A parameter's default as YAML writes it, with the range its check states."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, float):
        text = f"{value:g}"
    else:
        text = str(value)
    span = re.search(r"\bin (\d+\.\.\d+)$", why or "")
    return f"{text}; {span.group(1)}" if span else text


def _first_sentence(doc: str | None) -> str:
    text = " ".join((doc or "").split())
    return re.split(r"(?<=[.:])\s", text, maxsplit=1)[0].rstrip(".:") if text else ""


def _table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    lines = [" ".join(["|"] + [f"{h} |" if h else "|" for h in header]), "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def scheme_kinds() -> str:
    """The kinds table of docs/scenario.md: each built-in kind, its parameters (defaults)."""
    from cosim import registry, schemes  # noqa: F401  (importing cosim.schemes fills the table)

    listed = {("subband", "allocator"): "allocator", ("subband", "power"): "power"}
    rows = []
    for kind, cls in registry.builtins("scheme").items():
        params = []
        for name, spec in getattr(cls, "PARAMS", {}).items():
            default = spec[1]
            if (kind, name) in listed:
                names = list(registry.builtins(listed[kind, name]))
                shown = ", ".join(f"`{n}`" for n in names) + ", or a plugin's"
            elif (kind, name) in CHOICES:
                shown = " or ".join(f"`{c}`" for c in CHOICES[kind, name])
            else:
                shown = _default(default, spec[3] if len(spec) > 3 else "")
            params.append(f"`{name}` ({shown})")
        params += [SCHEME_NOTES[kind]] if kind in SCHEME_NOTES else []
        text = ", ".join(params) if params else "none"
        words = SCHEME_WORDS.get(kind) or _first_sentence(cls.__doc__)
        rows.append((f"`{kind}`", text, words))
    rows.append(("an entry point or `package.module:Class`", "the plugin's own `PARAMS`",
                 "a scheme from another package ([extending cosim](extending.md))"))
    return _table(("kind", "parameters (default)", ""), rows)


def _attribute_docs(path: Path) -> dict[str, str]:
    """Module-level name -> its attribute docstring (the string right after it)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out: dict[str, str] = {}
    body = tree.body
    for node, after in zip(body, body[1:], strict=False):
        target = node.targets[0] if isinstance(node, ast.Assign) else \
            node.target if isinstance(node, ast.AnnAssign) else None
        if (isinstance(target, ast.Name) and isinstance(after, ast.Expr)
                and isinstance(after.value, ast.Constant) and isinstance(after.value.value, str)):
            out[target.id] = after.value.value
    return out


def limits() -> str:
    """The limits table of docs/robustness.md: every upper-case name of the limits module."""
    import importlib

    module = importlib.import_module(LIMITS_MODULE)
    docs = _attribute_docs(Path(module.__file__ or ""))
    rows = []
    for name, value in vars(module).items():
        if not name.isupper() or name.startswith("_"):
            continue
        if isinstance(value, dict):
            shown = ", ".join(f"{number(value[k])} {k.rsplit('.', 1)[-1].replace('_', ' ')}"
                              for k in ("deployment.subnetworks", "episodes") if k in value)
            shown = f"e.g. {shown}" if shown else "see the module"
        elif name.endswith("_S") and float(value) % 86_400 == 0:
            shown = f"{number(float(value) / 86_400)} days"
        else:
            shown = number(value)
        words = LIMIT_WORDS.get(name) or _first_sentence(docs.get(name))
        rows.append((f"`{name}`", shown, words))
    return _table(("limit", "value", "refuses"), rows)


def cli_help() -> str:
    """``cosim --help`` and each sub-command's ``--help``, at a terminal of 100 columns."""
    import argparse as _argparse

    from cosim.cli import build_parser

    with _columns(HELP_COLUMNS):
        parser = build_parser()
        sub = next(a for a in parser._actions if isinstance(a, _argparse._SubParsersAction))
        parts = [f"## `cosim` {{#cosim}}\n\n```\n{parser.format_help().rstrip()}\n```\n"]
        for name, command in sub.choices.items():
            parts.append(f"## `cosim {name}` {{#{name}}}\n\n"
                         f"```\n{command.format_help().rstrip()}\n```\n")
    return "\n".join(parts)


@contextlib.contextmanager
def _columns(columns: int):
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(columns)
    try:
        yield
    finally:
        if old is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = old


GENERATORS: dict[str, tuple[str, Callable[[], str]]] = {
    "scheme-kinds": ("docs/scenario.md", scheme_kinds),
    "limits": ("docs/robustness.md", limits),
    "cli-help": ("docs/cli.md", cli_help),
}
"""Block name -> (the page it is in, the function that writes it)."""


def render(text: str, made: dict[str, str]) -> str:
    """``text`` with the body of each generated block replaced by ``made[name]``.

    Examples
    --------
    >>> page = ("a\\n<!-- generated: t (python -m tools.docs_tables) -->\\nold\\n"
    ...         "<!-- end generated: t -->\\nb\\n")
    >>> print(render(page, {"t": "new\\n"}), end="")
    a
    <!-- generated: t (python -m tools.docs_tables) -->
    new
    <!-- end generated: t -->
    b
    """
    def body(m: re.Match[str]) -> str:
        name = m.group("name")
        if name not in made:
            return m.group(0)
        return m.group("open") + made[name] + m.group("close")

    return BLOCK.sub(body, text)


def stale_pages() -> dict[Path, tuple[str, str]]:
    """Page -> (committed text, generated text), for each page whose blocks are stale.

    Raises
    ------
    LookupError
        A page has lost the block it is meant to hold.
    """
    pages: dict[str, dict[str, str]] = {}
    for name, (page, make) in GENERATORS.items():
        pages.setdefault(page, {})[name] = make()
    out: dict[Path, tuple[str, str]] = {}
    for page, made in pages.items():
        path = ROOT / page
        text = path.read_text(encoding="utf-8")
        present = {m.group("name") for m in BLOCK.finditer(text)}
        missing = set(made) - present
        if missing:
            raise LookupError(f"{page} has no generated block {', '.join(sorted(missing))}")
        new = render(text, made)
        if new != text:
            out[path] = (text, new)
    return out


def main(argv: list[str] | None = None) -> int:
    """Rewrite the stale blocks (or with ``--check`` list them and exit 1)."""
    parser = argparse.ArgumentParser(prog="python -m tools.docs_tables",
                                     description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="change nothing; exit 1 if stale")
    args = parser.parse_args(argv)
    stale = stale_pages()
    for path, (_, new) in stale.items():
        print(f"{path.relative_to(ROOT)}: {'stale' if args.check else 'rewritten'}")
        if not args.check:
            path.write_text(new, encoding="utf-8")
    return 1 if args.check and stale else 0


if __name__ == "__main__":
    sys.exit(main())
