"""Progress of a long command, shown where someone can see it and logged where nobody does.

On a terminal (stderr is a TTY) a [`progress`][cosim.progress.progress] is a live tqdm bar.
Elsewhere (stderr redirected to a log file, a CI job, a pipe) redrawing a bar would write every
redraw into the log, so it writes instead at most one line per [`LOG_STEP`][cosim.progress.LOG_STEP]
of the total (and one at the end): ``cosim: <desc>: 30% (3/10 ep, 12 s)``. Both have the same
interface: ``update(amount)`` and ``set_postfix_str(text)``, used as a context manager.
"""

from __future__ import annotations

import sys
from time import monotonic
from typing import IO, Any

LOG_STEP = 0.10
"""A log line every 10 % of the total."""


class LogProgress:
    """Progress as log lines: one per [`LOG_STEP`][cosim.progress.LOG_STEP] of ``total`` (none when
    disabled)."""

    def __init__(self, total: float, desc: str, unit: str, file: IO[str], disable: bool,
                 initial: float = 0.0) -> None:
        self.total, self.desc, self.unit, self.file = float(total), desc.strip(), unit, file
        self.disable = disable
        self.n = float(initial)
        self.postfix = ""
        self._start = monotonic()
        self._logged = self._step_of(self.n)

    def _step_of(self, n: float) -> int:
        return int(n / self.total / LOG_STEP + 1e-9) if self.total > 0 else 0

    def _line(self) -> str:
        share = 100.0 * self.n / self.total if self.total > 0 else 100.0
        extra = f", {self.postfix}" if self.postfix else ""
        return (f"cosim: {self.desc}: {share:.0f}% ({self.n:.4g}/{self.total:.4g} {self.unit}, "
                f"{monotonic() - self._start:.0f} s{extra})")

    def update(self, amount: float = 1.0) -> None:
        """Add ``amount`` done; log a line if a new 10 % step has been reached."""
        self.n += amount
        self.refresh()

    def refresh(self) -> None:
        step = self._step_of(self.n)
        if not self.disable and step > self._logged:
            self._logged = step
            print(self._line(), file=self.file, flush=True)

    def set_postfix_str(self, text: str, refresh: bool = True) -> None:
        self.postfix = text

    def __enter__(self) -> LogProgress:
        return self

    def __exit__(self, *exc: Any) -> None:
        return None


def progress(total: float, desc: str, unit: str, show: bool = True, initial: float = 0.0,
             file: IO[str] | None = None, **bar: Any) -> Any:
    """A progress display of ``total`` ``unit``: a tqdm bar on a terminal, else
    [`LogProgress`][cosim.progress.LogProgress] (one line per 10 %); nothing at all when ``show`` is
    false. ``bar`` holds extra tqdm options (ignored in a log)."""
    out = sys.stderr if file is None else file
    if getattr(out, "isatty", lambda: False)():
        from tqdm import tqdm

        return tqdm(total=total, desc=desc, unit=unit, file=out, disable=not show,
                    initial=initial, dynamic_ncols=True, **bar)
    return LogProgress(total, desc, unit, out, disable=not show, initial=initial)
