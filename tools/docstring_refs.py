"""Rewrite the Sphinx roles of cosim's docstrings as mkdocs-autorefs cross-references.

``:class:`~cosim.scenario.Scenario``` becomes ``[`Scenario`][cosim.scenario.Scenario]``, which
mkdocstrings renders as a link to the object's entry on the API pages; a role whose target is
not on those pages (a private helper, ``ValueError``, ``pathlib.Path``) becomes plain code
(````Scenario````), and a role in a comment becomes plain code too. A name is resolved the
way Python (and Sphinx) would: in the class or function that holds the docstring, then in
its module (imports included), then as a full dotted path.

What is on the API pages is read from the inventory a documentation build writes
(``objects.inv``): by default the script builds the site once (about 20 s); ``--inventory``
reuses one. Links written earlier whose target left the pages (a rename on another branch)
become plain code as well, so ``mkdocs build --strict`` passes after every run.

The rewrite is idempotent: a second run changes nothing. Lines that grow past the line
length are re-wrapped within their paragraph.

    python -m tools.docstring_refs            # rewrite cosim/ and viz/
    python -m tools.docstring_refs --check    # exit 1 if anything would change
"""

from __future__ import annotations

import argparse
import io
import re
import sys
import tempfile
import tokenize
import zlib
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("cosim", "viz")
LINE_LENGTH = 100

ROLE_NAMES = ("class", "func", "mod", "data", "meth", "attr", "exc", "obj", "const")
RAW_ROLE = re.compile(r":(?:py:)?(?P<role>" + "|".join(ROLE_NAMES) + r"):`(?P<body>[^`]+)`")
"""A Sphinx cross-reference role as written in a docstring (``:func:`simulate```)."""

LINK = re.compile(r"\[`(?P<title>[^`\]]+)`\]\[(?P<target>(?:" + "|".join(PACKAGES)
                  + r")(?:\.\w+)*)\]")
"""A cross-reference this script writes (``[`title`][cosim.x.y]``)."""

RENDERED_ROLE = re.compile(r":(?:py:)?(?:" + "|".join(ROLE_NAMES) + r"):<code>")
"""A raw role as it shows in rendered HTML (the role's backticks became ``<code>``)."""


_LITERAL = re.compile(r"``(?!`).+?``|<code>.*?</code>|<pre>.*?</pre>", re.S)
"""A literal (````x````, or in HTML ``<code>``): a role written inside one is an example,
not a reference."""


def _in_literal(text: str) -> list[tuple[int, int]]:
    return [m.span() for m in _LITERAL.finditer(text)]


def _roles(text: str, pattern: re.Pattern[str] = RAW_ROLE) -> list[re.Match[str]]:
    """The matches of ``pattern`` (a role) in ``text`` that are not inside a literal."""
    literals = _in_literal(text)
    return [m for m in pattern.finditer(text)
            if not any(b <= m.start() < e for b, e in literals)]


def raw_roles(text: str) -> list[str]:
    """The raw Sphinx roles left in ``text``, a docstring or a rendered page.

    Parameters
    ----------
    text : str
        Source text (``:func:`x```) or HTML rendered from it (``:func:<code>x</code>``).

    Returns
    -------
    list of str
        Each raw role found, in order; empty when the text has none.

    Examples
    --------
    >>> raw_roles("See :class:`~cosim.scenario.Scenario` and [`simulate`][cosim.engine.simulate].")
    [':class:`~cosim.scenario.Scenario`']
    >>> raw_roles("<p>:func:<code>simulate</code></p>")
    [':func:<code>']
    >>> raw_roles("``plain`` code and [`Scenario`][cosim.scenario.Scenario]")
    []
    >>> raw_roles("a role as an example: ``:class:`Scenario``` or <code>:func:`simulate`</code>")
    []
    """
    return [m.group(0) for m in _roles(text)] + \
        [m.group(0) for m in RENDERED_ROLE.finditer(text)]


# ---------------------------------------------------------------------------------------------
# what the API pages show


def read_inventory(path: Path) -> set[str]:
    """The identifiers of a Sphinx inventory (``objects.inv``, version 2) as mkdocstrings
    writes it: every object on the API pages, under its own path and its aliases'."""
    data = path.read_bytes()
    pos = 0
    for _ in range(4):  # four header lines, then the zlib-compressed body
        pos = data.index(b"\n", pos) + 1
    body = zlib.decompress(data[pos:]).decode()
    return {line.split(" ", 1)[0] for line in body.splitlines() if line.strip()}


def build_inventory() -> set[str]:
    """Build the documentation site once (not strict: raw roles may still be there) and read
    its inventory."""
    import logging

    from mkdocs.commands.build import build
    from mkdocs.config import load_config

    logging.getLogger("mkdocs").setLevel(logging.ERROR)
    with tempfile.TemporaryDirectory() as site:
        config = load_config(str(ROOT / "mkdocs.yml"), site_dir=site, strict=False)
        try:
            build(config)
        except Exception as exc:  # e.g. a page's "::: module" names a module that is gone
            raise SystemExit(f"the documentation does not build ({type(exc).__name__}: {exc});"
                             " fix the pages (docs/api/*.md) first") from exc
        return read_inventory(Path(site) / "objects.inv")


# ---------------------------------------------------------------------------------------------
# resolving a role's target


@dataclass
class Resolver:
    """Names resolved against cosim's and viz's objects (griffe, statically: no import)."""

    shown: set[str]

    def __post_init__(self) -> None:
        import griffe

        self.packages = {
            name: griffe.load(name, search_paths=[str(ROOT)], resolve_aliases=True,
                              resolve_external=False)
            for name in PACKAGES
        }

    def scope(self, module: str, qualname: str):
        """The griffe object ``qualname`` of ``module`` (the module itself when empty)."""
        top, _, rest = module.partition(".")
        obj = self.packages[top]
        for part in [p for p in rest.split(".") if p] + [p for p in qualname.split(".") if p]:
            try:
                obj = obj.members[part]
            except KeyError:
                break
        return obj

    def _get(self, path: str):
        top, _, rest = path.partition(".")
        if top not in self.packages:
            return None
        try:
            return self.packages[top][rest] if rest else self.packages[top]
        except Exception:  # no such object, or an alias of something outside the packages
            return None

    def candidates(self, target: str, module: str, qualname: str) -> list[str]:
        """Full paths ``target`` may mean from where it is written, most likely first."""
        import griffe

        target = target.lstrip(".")
        head, _, tail = target.partition(".")
        found: list[str] = []
        scope = self.scope(module, qualname)
        while scope is not None:  # the class of a method, then the module, then its parents
            if head in scope.members:
                try:
                    found.append(scope.resolve(head))
                except griffe.NameResolutionError:
                    member = scope.members[head]
                    found.append(member.target_path if member.is_alias else member.path)
            scope = scope.parent
        found.append(head)  # a full dotted path
        paths = [f"{p}.{tail}" if tail else p for p in found]
        out: list[str] = []
        for path in paths:  # each path, then the object it is an alias of
            out.append(path)
            obj = self._get(path)
            if obj is not None and obj.is_alias:
                try:
                    out.append(obj.final_target.path)
                except Exception:  # an alias of something outside cosim: no page
                    pass
        return out

    def link_target(self, target: str, module: str, qualname: str) -> str | None:
        """The identifier ``target`` links to on the API pages, or None (not shown there)."""
        for path in self.candidates(target, module, qualname):
            obj = self._get(path)
            canonical = None
            if obj is not None and not obj.is_alias:
                canonical = obj.path
            for identifier in (canonical, path):
                if identifier and identifier in self.shown:
                    return identifier
        target = target.lstrip(".")
        return self._lazy(target) or self._lazy(f"{module}.{target}")

    def _lazy(self, target: str) -> str | None:
        """The one shown object ``target`` (``package.Name``) stands for when ``package``
        exports ``Name`` lazily (a module ``__getattr__``, invisible to static analysis): the
        single object of that name defined under ``package``."""
        package, _, name = target.rpartition(".")
        if not package or self._get(package) is None or self._get(target) is not None:
            return None
        found = [i for i in self.shown if i.startswith(package + ".") and i.endswith("." + name)
                 and (obj := self._get(i)) is not None and not obj.is_alias
                 and obj.parent is not None and obj.parent.is_module]
        return found[0] if len(found) == 1 else None


# ---------------------------------------------------------------------------------------------
# rewriting one file


def _scopes(source: str) -> list[tuple[int, int, str]]:
    """(first line, last line, qualname) of every class and function of ``source``."""
    import ast

    out: list[tuple[int, int, str]] = []

    def walk(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                name = f"{prefix}{child.name}"
                out.append((child.lineno, child.end_lineno or child.lineno, name))
                walk(child, name + ".")
            else:
                walk(child, prefix)

    walk(ast.parse(source), "")
    return out


def _qualname(scopes: list[tuple[int, int, str]], line: int) -> str:
    inner = ""
    for first, last, name in scopes:  # the innermost scope holding the line
        if first <= line <= last and len(name) >= len(inner):
            inner = name
    return inner


def _title_target(body: str) -> tuple[str, str, bool]:
    """(title, target, may link) of a role's body: ``~a.b`` -> (``b``, ``a.b``),
    ``text <a.b>`` -> (``text``, ``a.b``), ``!a.b``: never a link."""
    explicit = re.fullmatch(r"(?s)(.*?)\s*<([^<>]+)>", body)
    if explicit:
        return " ".join(explicit.group(1).split()), "".join(explicit.group(2).split()), True
    body = "".join(body.split())  # a target broken over two lines
    link = not body.startswith("!")
    body = body.lstrip("!")
    if body.startswith("~"):
        target = body[1:]
        return target.rsplit(".", 1)[-1], target, link
    return body.lstrip("."), body, link


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


@dataclass
class Change:
    """One rewrite: where, what it was, what it became."""

    path: Path
    line: int
    old: str
    new: str


def _string_and_comment_spans(source: str) -> list[tuple[int, int, str]]:
    """(start offset, end offset, kind) of the docstrings (``DOC``: a string that is a
    statement of its own), other strings (``STRING``) and comments (``COMMENT``)."""
    import ast

    docstrings = {(node.value.lineno, node.value.col_offset) for node in ast.walk(ast.parse(source))
                  if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)
                  and isinstance(node.value.value, str)}
    starts = [0]
    for line in source.splitlines(keepends=True):
        starts.append(starts[-1] + len(line))
    spans: list[tuple[int, int, str]] = []
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        kind = tokenize.tok_name[tok.type]
        if kind in ("STRING", "COMMENT", "FSTRING_MIDDLE"):
            if kind != "COMMENT":
                kind = "DOC" if tok.start in docstrings else "STRING"
            begin = starts[tok.start[0] - 1] + tok.start[1]
            end = starts[tok.end[0] - 1] + tok.end[1]
            spans.append((begin, end, kind))
    return spans


def rewrite_source(source: str, module: str, resolver: Resolver,
                   path: Path | None = None) -> tuple[str, list[Change]]:
    """``source`` with every raw role and every stale link rewritten, and what changed.

    Parameters
    ----------
    source : str
        The text of one Python module.
    module : str
        Its dotted name (``cosim.engine``): where relative names are resolved.
    resolver : Resolver
        The objects of the packages and the identifiers the API pages show.
    path : pathlib.Path, optional
        The file, only to name it in the changes.

    Returns
    -------
    tuple of (str, list of Change)
        The new text (equal to ``source`` when nothing changed) and one entry per rewrite.
    """
    scopes = _scopes(source)
    spans = _string_and_comment_spans(source)
    changes: list[Change] = []
    pieces: list[str] = []
    where = path or Path(module)
    last = 0
    out_line = 1  # the line of the output the next piece starts on
    touched: set[int] = set()

    def line_of(offset: int) -> int:
        return source.count("\n", 0, offset) + 1

    found = []  # in the strings and comments only, not in code
    for begin, stop, kind in spans:
        piece = source[begin:stop]
        found += [(begin + m.start(), begin + m.end(), "role", m, kind) for m in _roles(piece)]
        found += [(begin + m.start(), begin + m.end(), "link", m, kind)
                  for m in _roles(piece, LINK)]
    for start, end, what, match, kind in sorted(found, key=lambda f: f[0]):
        line = line_of(start)
        qualname = _qualname(scopes, line)
        if what == "role":
            title, target, may_link = _title_target(match.group("body"))
            identifier = resolver.link_target(target, module, qualname) \
                if may_link and kind == "DOC" else None
            new = f"[`{title}`][{identifier}]" if identifier else f"``{title}``"
        else:
            if match.group("target") in resolver.shown:
                continue
            new = f"``{match.group('title')}``"
        pieces.append(source[last:start])
        out_line += pieces[-1].count("\n")
        touched.add(out_line)
        pieces.append(new)
        last = end
        changes.append(Change(where, line, match.group(0), new))
    pieces.append(source[last:])
    text = "".join(pieces)
    if changes:
        text = rewrap(text, touched)
    return text, changes


# ---------------------------------------------------------------------------------------------
# keeping lines within the line length

_WORD = re.compile(r"\[`[^`]*`\]\[[^\]]*\]\S*|\S+")
_ITEM = re.compile(r"(\s*)((?:[-*+]|\d+[.)]) +)?")
_NOT_CONTINUATION = re.compile(
    r"(?:[-*+] |\d+[.)] |>>>|\.\.\.|[=\-~^]{3,}\s*$|\||\"\"\"|'''|$)")


def rewrap(text: str, touched: Iterable[int], width: int = LINE_LENGTH) -> str:
    """Carry the words of the ``touched`` lines (1-based) beyond ``width`` over to the next
    line of their paragraph (to a new line when the paragraph ends there)."""
    lines = text.split("\n")
    todo = sorted(set(touched))
    while todo:
        i = todo.pop(0) - 1
        if i >= len(lines) or len(lines[i]) <= width:
            continue
        line = lines[i]
        item = _ITEM.match(line)
        indent = item.group(1) if item else ""
        prefix = indent + " " * len(item.group(2) or "") if item else indent
        cut = None
        for m in _WORD.finditer(line):
            if m.end() > width:
                break
            cut = m.end()
        if cut is None or cut <= len(indent):
            continue  # one word longer than the line: nothing to carry
        head, rest = line[:cut].rstrip(), line[cut:].strip()
        if not rest:
            continue
        nxt = lines[i + 1] if i + 1 < len(lines) else None
        if line.rstrip().endswith(('"""', "'''")):
            nxt = None  # the last line of its string: what follows is code
        lines[i] = head
        if (nxt is not None and _indent(nxt) == prefix
                and not _NOT_CONTINUATION.match(nxt[len(prefix):])):
            lines[i + 1] = prefix + rest + " " + nxt[len(prefix):]
        else:
            lines.insert(i + 1, prefix + rest)
            todo = [t + 1 for t in todo]
        todo = sorted(set(todo) | {i + 2})
    return "\n".join(lines)


def _indent(line: str) -> str:
    return line[: len(line) - len(line.lstrip())]


# ---------------------------------------------------------------------------------------------


def source_files(roots: Iterable[str] = PACKAGES) -> list[Path]:
    """The Python files of ``roots`` (folders under the repository), sorted."""
    return sorted(p for root in roots for p in (ROOT / root).rglob("*.py"))


def main(argv: list[str] | None = None) -> int:
    """Rewrite (or with ``--check`` only report) the roles and stale links of the packages."""
    parser = argparse.ArgumentParser(prog="python -m tools.docstring_refs",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true",
                        help="change nothing; exit 1 if a file would change")
    parser.add_argument("--inventory", type=Path,
                        help="an objects.inv of a build of these docs (default: build one)")
    args = parser.parse_args(argv)
    shown = read_inventory(args.inventory) if args.inventory else build_inventory()
    resolver = Resolver(shown)
    total: list[Change] = []
    for path in source_files():
        source = path.read_text(encoding="utf-8")
        text, changes = rewrite_source(source, _module_name(path), resolver, path)
        total += changes
        if changes and not args.check:
            path.write_text(text, encoding="utf-8")
    for change in total:
        print(f"{change.path.relative_to(ROOT)}:{change.line}: {change.old} -> {change.new}")
    links = sum(c.new.startswith("[") for c in total)
    verb = "would rewrite" if args.check else "rewrote"
    print(f"{verb} {len(total)} references ({links} links, {len(total) - links} plain code)",
          file=sys.stderr)
    return 1 if args.check and total else 0


if __name__ == "__main__":
    raise SystemExit(main())
