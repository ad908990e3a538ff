"""Writing a file so that a reader never sees it half-written: the one atomic-write helper.

:func:`atomic_path` hands out a temporary sibling of the target; the temporary replaces the
target (``os.replace``, atomic on one file system) only when the block finishes, and is
removed when it fails, so an interrupted write leaves the old file, or none, behind.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield ``.<name>.tmp-<pid><suffix>`` beside ``path`` to write; it becomes ``path`` only
    if the block succeeds (the suffix is kept, for writers that choose a format by it)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}{path.suffix}")
    try:
        yield tmp
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    os.replace(tmp, path)
