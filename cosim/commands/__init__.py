"""Sub-commands of the ``cosim`` CLI; each module offers ``add_parser(sub, name)``."""

from __future__ import annotations

import importlib


class UsageError(ValueError):
    """A flag or argument is wrong (printed as one line, exit code 2)."""


_NAMES = ["run", "bench", "tune", "tune_report", "view", "plot", "rates", "sweep"]
COMMANDS = {name.replace("_", "-"): importlib.import_module(f"cosim.commands.{name}")
            for name in _NAMES}
