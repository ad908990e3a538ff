"""The documentation stays current: no raw Sphinx role in a docstring (and the strict build's
hook fails on one), cross-references that resolve the way Python names do, every page in the
navigation and linked from its index, every public module on an API page, and the generated
tables equal to what the code says today."""

from __future__ import annotations

import logging
import re
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml

from tools import docs_tables
from tools.docstring_refs import (
    LINE_LENGTH,
    PACKAGES,
    ROOT,
    Resolver,
    raw_roles,
    rewrap,
    rewrite_source,
    source_files,
)

DOCS = ROOT / "docs"


def _hook():
    import importlib.util
    import sys

    path = ROOT / "tools" / "docs_hooks.py"
    spec = importlib.util.spec_from_file_location("docs_hooks", path)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(path.parent))
    try:
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(path.parent))
    return module


@pytest.fixture(scope="module")
def resolver() -> Resolver:
    pytest.importorskip("griffe")  # the docs extra (mkdocstrings-python)
    shown = {"cosim.limits", "cosim.limits.MAX_WORK", "cosim.limits.check_batch",
             "cosim.errors.InputError", "cosim.schemes.base.Scheme", "cosim.engine.simulate",
             "cosim.rl.vector.SubnetworkVecEnv", "cosim.policy.Policy",
             "cosim.policy.Policy.values"}
    return Resolver(shown)


# ---------------------------------------------------------------------------------------------
# raw roles


def test_no_raw_role_in_the_docstrings() -> None:
    found = {str(p.relative_to(ROOT)): raw_roles(p.read_text(encoding="utf-8"))
             for p in source_files()}
    assert {p: r for p, r in found.items() if r} == {}, \
        "raw Sphinx roles: run python -m tools.docstring_refs"


def test_the_strict_build_fails_on_a_raw_role(caplog: pytest.LogCaptureFixture) -> None:
    hook = _hook()
    page = SimpleNamespace(file=SimpleNamespace(src_uri="api/engine.md"))
    with caplog.at_level(logging.WARNING, logger="mkdocs"):
        hook.on_page_content("<p>see :class:<code>~cosim.scenario.Scenario</code></p>",
                             page=page)
    assert [r.name for r in caplog.records] == ["mkdocs.hooks.cosim"]
    assert "api/engine.md" in caplog.text and ":class:" in caplog.text
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="mkdocs"):
        hook.on_page_content('<p>see <a href="#cosim.scenario.Scenario"><code>Scenario</code>'
                             "</a></p>", page=page)
    assert caplog.records == []


def test_the_hook_is_in_the_build() -> None:
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8").replace("!!", ""))
    assert "tools/docs_hooks.py" in config["hooks"]
    assert config["strict"] is True
    plugin = next(p["mkdocstrings"] for p in config["plugins"]
                  if isinstance(p, dict) and "mkdocstrings" in p)
    options = plugin["handlers"]["python"]["options"]
    assert options["docstring_style"] == "numpy"


# ---------------------------------------------------------------------------------------------
# the rewrite


SOURCE = '''"""Limits: :data:`MAX_WORK`, :func:`~cosim.engine.simulate`, :class:`ValueError`."""

# see :func:`check_batch`


def check(value):
    """Refuse ``value`` (:class:`~cosim.errors.InputError`; so is
    :class:`cosim.rl.SubnetworkVecEnv`); ``:func:`kept``` is an example."""
    return f"{value} :func:`not_a_docstring`"


class Holder:
    def values(self):
        """:meth:`values` is shown nowhere, :meth:`cosim.policy.Policy.values` is."""
'''


def test_roles_become_links_or_plain_code(resolver: Resolver) -> None:
    text, changes = rewrite_source(SOURCE, "cosim.limits", resolver)
    assert "[`MAX_WORK`][cosim.limits.MAX_WORK]" in text  # a module attribute, by its name
    assert "[`simulate`][cosim.engine.simulate]" in text  # ~: the last part is shown
    assert "``ValueError``" in text  # not on the pages: plain code
    assert "# see ``check_batch``" in text  # a comment: plain code
    assert "[`InputError`][cosim.errors.InputError]" in text
    # a name cosim.rl exports lazily: the one object of that name under cosim.rl
    assert "[`cosim.rl.SubnetworkVecEnv`][cosim.rl.vector.SubnetworkVecEnv]" in text
    assert "``:func:`kept```" in text  # inside a literal: left as written
    assert '":func:`not_a_docstring`"' not in text and "``not_a_docstring``" in text
    assert "``values`` is shown nowhere" in text
    assert "[`cosim.policy.Policy.values`][cosim.policy.Policy.values]" in text
    assert raw_roles(text) == []  # the example in the literal is not a reference
    assert len(changes) == 9
    compile(text, "<rewritten>", "exec")
    assert max(len(line) for line in text.splitlines()) <= LINE_LENGTH


def test_an_imported_name_links_to_its_definition(resolver: Resolver) -> None:
    text, _ = rewrite_source('"""A :class:`Scheme`."""\n', "cosim.schemes", resolver)
    assert text == '"""A [`Scheme`][cosim.schemes.base.Scheme]."""\n'


def test_the_rewrite_is_idempotent(resolver: Resolver) -> None:
    once, _ = rewrite_source(SOURCE, "cosim.limits", resolver)
    twice, changes = rewrite_source(once, "cosim.limits", resolver)
    assert twice == once and changes == []


def test_a_link_whose_target_left_the_pages_becomes_plain_code(resolver: Resolver) -> None:
    source = '"""See [`gone`][cosim.limits.GONE] and [`MAX_WORK`][cosim.limits.MAX_WORK]."""\n'
    text, changes = rewrite_source(source, "cosim.limits", resolver)
    assert text == '"""See ``gone`` and [`MAX_WORK`][cosim.limits.MAX_WORK]."""\n'
    assert [c.new for c in changes] == ["``gone``"]


def test_a_rewrite_that_grows_a_line_rewraps_its_paragraph() -> None:
    long = "    " + "word " * 18 + "[`InputError`][cosim.errors.InputError] and more words here."
    text = '"""Title.\n\n' + long + '\n    next line.\n"""\n'
    out = rewrap(text, [3])
    assert max(len(line) for line in out.splitlines()) <= LINE_LENGTH
    assert out.split() == text.split()  # the same words in the same order
    assert "[`InputError`][cosim.errors.InputError]" in out.splitlines()[3]
    last = '    words ' * 9 + '[`InputError`][cosim.errors.InputError]."""\ncode = 1\n'
    assert rewrap(last, [1]).endswith('\n    [`InputError`][cosim.errors.InputError]."""\n'
                                      'code = 1\n')


# ---------------------------------------------------------------------------------------------
# pages


def _nav_pages(nav: object) -> list[str]:
    if isinstance(nav, str):
        return [nav]
    if isinstance(nav, dict):
        return [p for value in nav.values() for p in _nav_pages(value)]
    if isinstance(nav, list):
        return [p for item in nav for p in _nav_pages(item)]
    return []


def test_every_page_is_in_the_navigation_and_linked_from_its_index() -> None:
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8").replace("!!", ""))
    nav = set(_nav_pages(config["nav"]))
    pages = {str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md")}
    assert pages - nav == set(), "pages missing from the nav of mkdocs.yml"
    assert nav - pages == set(), "the nav names pages that do not exist"
    for index in ("index.md", "api/index.md"):
        folder = (DOCS / index).parent
        text = (DOCS / index).read_text(encoding="utf-8")
        linked = {str((folder / m).resolve().relative_to(DOCS.resolve()))
                  for m in re.findall(r"\]\(([\w./-]+\.md)(?:#[\w-]+)?\)", text)}
        here = {str(p.relative_to(DOCS)) for p in folder.glob("*.md")} - {index}
        assert here - linked == set(), f"pages not linked from {index}"


def test_every_public_module_is_on_a_page() -> None:
    shown = {m for p in DOCS.rglob("*.md")
             for m in re.findall(r"^::: ([\w.]+)", p.read_text(encoding="utf-8"), re.M)}
    modules = set()
    for path in source_files():
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        if len(parts) > 1 and not any(p.startswith("_") for p in parts):
            modules.add(".".join(parts))
    assert modules - shown == set(), "modules on no API page (docs/api/*.md: ::: module)"
    assert {m.split(".")[0] for m in shown} <= set(PACKAGES)
    gone = {m for m in shown if not (ROOT / m.replace(".", "/")).with_suffix(".py").is_file()
            and not (ROOT / m.replace(".", "/") / "__init__.py").is_file()}
    assert gone == set(), "pages name modules that no longer exist"


# ---------------------------------------------------------------------------------------------
# generated tables


def test_the_generated_tables_are_current() -> None:
    stale = docs_tables.stale_pages()
    assert [str(p.relative_to(ROOT)) for p in stale] == [], "run python -m tools.docs_tables"


def test_the_tables_say_what_the_code_says(monkeypatch: pytest.MonkeyPatch) -> None:
    from cosim import limits, schemes

    kinds = docs_tables.scheme_kinds()
    assert [f"`{k}`" for k in schemes.SCHEME_KINDS] == \
        re.findall(r"^\| (`\w+`) \|", kinds, re.M)
    assert "`subslots` (5; 1..100)" in kinds and "`cost_source` (`plant` or `controller`)" in kinds
    monkeypatch.setattr(limits, "MAX_TRIALS", 7)
    assert "| `MAX_TRIALS` | 7 | `tune --trials` |" in docs_tables.limits()
    assert "## `cosim sweep` {#sweep}" in docs_tables.cli_help()


def test_a_stale_table_is_found(monkeypatch: pytest.MonkeyPatch) -> None:
    from cosim import limits

    monkeypatch.setattr(limits, "MAX_TRIALS", 7)
    stale = docs_tables.stale_pages()
    assert list(stale) == [ROOT / "docs" / "robustness.md"]
    committed, generated = stale[ROOT / "docs" / "robustness.md"]
    assert "| `MAX_TRIALS` | 7 |" in generated and "| `MAX_TRIALS` | 7 |" not in committed


def test_the_strict_build_fails_on_a_stale_table(monkeypatch: pytest.MonkeyPatch,
                                                 caplog: pytest.LogCaptureFixture) -> None:
    from cosim import limits

    hook = _hook()
    with caplog.at_level(logging.WARNING, logger="mkdocs"):
        hook.on_pre_build(config=None)
    assert caplog.records == []
    monkeypatch.setattr(limits, "MAX_TRIALS", 7)
    with caplog.at_level(logging.WARNING, logger="mkdocs"):
        hook.on_pre_build(config=None)
    assert [r.getMessage() for r in caplog.records] == [
        "docs/robustness.md: a generated table is stale; run python -m tools.docs_tables"]


def test_a_page_that_lost_its_block_is_an_error(monkeypatch: pytest.MonkeyPatch,
                                                tmp_path: Path) -> None:
    page = tmp_path / "docs" / "robustness.md"
    page.parent.mkdir()
    page.write_text("# no table here\n", encoding="utf-8")
    monkeypatch.setattr(docs_tables, "ROOT", tmp_path)
    monkeypatch.setattr(docs_tables, "GENERATORS",
                        {"limits": ("docs/robustness.md", docs_tables.limits)})
    with pytest.raises(LookupError, match="limits"):
        docs_tables.stale_pages()
