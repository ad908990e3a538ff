"""The Examples sections of the public API's docstrings run, and print what they say.

Each module below is run through ``doctest`` from the repository's root (the examples read
``scenarios/n30.yaml``) with short horizons, so the whole file takes seconds once the
kernels are compiled. A module listed here must keep at least one example.
"""

from __future__ import annotations

import doctest
import importlib
import io
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

MODULES = (
    "cosim.scenario",
    "cosim.scenario.sections",
    "cosim.scenario.whole",
    "cosim.scenario.loading",
    "cosim.scenario.migrate",
    "cosim.engine",
    "cosim.results",
    "cosim.schemes.base",
    "cosim.policy",
    "cosim.registry",
    "cosim.errors",
    "cosim.rl.vector",
    "cosim.rl.single",
    "cosim.rl.parallel",
    "cosim.rl.registration",
    "tools.docstring_refs",
    "tools.docs_tables",
    "tools.docs_hooks",
)
"""The modules whose docstrings' examples are run."""

FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _import(name: str):
    if name == "tools.docs_hooks":  # a hook imports its sibling the way mkdocs loads it
        sys.path.insert(0, str(ROOT / "tools"))
        try:
            return importlib.import_module(name)
        finally:
            sys.path.remove(str(ROOT / "tools"))
    return importlib.import_module(name)


def run_examples(module) -> tuple[doctest.TestResults, str]:
    """Run every example of ``module``'s docstrings; (results, the failures' report)."""
    out = io.StringIO()
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    for test in doctest.DocTestFinder().find(module, module.__name__):
        runner.run(test, out=out.write)
    return runner.summarize(verbose=False), out.getvalue()


@pytest.mark.parametrize("name", MODULES)
def test_examples(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    if name.startswith("cosim.rl"):
        pytest.importorskip("gymnasium")
        if name == "cosim.rl.parallel":
            pytest.importorskip("pettingzoo")
    if name.startswith("tools.doc"):
        pytest.importorskip("griffe")  # the docs extra
    monkeypatch.chdir(ROOT)
    results, report = run_examples(_import(name))
    assert results.attempted > 0, f"{name} has no examples left"
    assert results.failed == 0, report


def test_a_wrong_example_fails() -> None:
    module = type(sys)("wrong_example")
    module.__doc__ = ">>> 1 + 1\n3\n"
    results, report = run_examples(module)
    assert results == (1, 1) and "Expected:\n    3\nGot:\n    2" in report
