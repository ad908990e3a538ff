"""MkDocs hooks of cosim's documentation (``hooks:`` in mkdocs.yml).

A page whose rendered HTML still holds a raw Sphinx role (``:class:`X```, left in a docstring
after ``python -m tools.docstring_refs`` ran, or written since) logs a warning naming the page
and the role, and so does a page whose generated table no longer matches the code
(``python -m tools.docs_tables``), so ``mkdocs build --strict`` (CI) fails on either.
"""

from __future__ import annotations

import logging
from typing import Any

import docs_tables  # this folder is on sys.path while mkdocs loads a hook
from docstring_refs import raw_roles

log = logging.getLogger("mkdocs.hooks.cosim")


def raw_role_problems(html: str, page: str) -> list[str]:
    """One message per raw role in the rendered ``html`` of ``page`` (empty: none).

    Parameters
    ----------
    html : str
        The HTML of one page, as MkDocs rendered it.
    page : str
        The page's source path, to name it in the messages.

    Returns
    -------
    list of str
        ``"<page>: raw Sphinx role ..."`` for each role found.

    Examples
    --------
    >>> raw_role_problems("<p>see :class:<code>~cosim.scenario.Scenario</code></p>", "api/x.md")
    ['api/x.md: raw Sphinx role :class:<code> (run python -m tools.docstring_refs)']
    >>> raw_role_problems('<p>see <a href="#cosim.scenario.Scenario">Scenario</a></p>', "api/x.md")
    []
    """
    return [f"{page}: raw Sphinx role {role} (run python -m tools.docstring_refs)"
            for role in raw_roles(html)]


def on_pre_build(config: Any, **kwargs: Any) -> None:
    """Warn about every page whose generated tables differ from what the code says now."""
    for path in docs_tables.stale_pages():
        log.warning(f"{path.relative_to(docs_tables.ROOT)}: a generated table is stale; run "
                    "python -m tools.docs_tables")


def on_page_content(html: str, page: Any, **kwargs: Any) -> str:
    """Warn about every raw role on the page (``--strict`` turns the warning into a failure)."""
    for problem in raw_role_problems(html, page.file.src_uri):
        log.warning(problem)
    return html
