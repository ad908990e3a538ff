"""Writing files so that a reader never sees one half-written: the atomic-write helpers.

[`atomic_path`][cosim.atomic.atomic_path] hands out a temporary sibling of the target; the temporary
replaces the target (``os.replace``, atomic on one file system) only when the block finishes, and is
removed when it fails, so an interrupted write leaves the old file, or none, behind.
[`atomic_paths`][cosim.atomic.atomic_paths] does the same for a set of files that belong together.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def _temporary(path: Path) -> Path:
    """``.<name>.tmp-<pid><suffix>`` beside ``path`` (the suffix is kept, for writers that
    choose a format by it)."""
    return path.with_name(f".{path.name}.tmp-{os.getpid()}{path.suffix}")


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary beside ``path`` to write; it becomes ``path`` only if the block
    succeeds."""
    path = Path(path)
    tmp = _temporary(path)
    try:
        yield tmp
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    os.replace(tmp, path)


@contextmanager
def atomic_paths(*paths: str | Path) -> Iterator[list[Path]]:
    """Several files replaced as one set: a temporary beside each target, in the order
    given; only when the block succeeds are they renamed into place, all of them, with a stop
    (SIGINT, SIGTERM through cosim's handlers) held until the last rename
    ([`cosim.stopping.held`][cosim.stopping.held]).
    A failure or a stop inside the block removes every temporary and leaves every earlier
    file as it was, so a set is not left part old and part new by an interrupted writer (a
    sweep's parquet and csv tables, a study's report files)."""
    from cosim import stopping

    targets = [Path(p) for p in paths]
    tmps = [_temporary(t) for t in targets]
    try:
        yield tmps
        with stopping.held():
            for tmp, target in zip(tmps, targets, strict=True):
                os.replace(tmp, target)
    finally:
        for tmp in tmps:  # after a failure (renamed ones are gone already)
            tmp.unlink(missing_ok=True)
