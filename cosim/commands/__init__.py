"""Sub-commands of the ``cosim`` CLI; each module offers ``add_parser(sub, name)``."""

from __future__ import annotations

import importlib

from cosim.errors import UsageError  # noqa: F401 - the commands raise it from here

_NAMES = ["run", "bench", "bench_rl", "tune", "tune_report", "view", "plot", "rates", "sweep",
          "migrate"]
COMMANDS = {name.replace("_", "-"): importlib.import_module(f"cosim.commands.{name}")
            for name in _NAMES}
