"""Every size limit of cosim, declared once: what a command, a file or a flag may ask for.

The idea: a hostile or careless input (``--episodes 10**12``, a 2 GB "scenario", a grid of a
million points, a 300-character name) is refused at once, in one line, before any memory is
taken or any file is written, instead of exhausting the machine or ending in a traceback.
Each limit is far above any real study of the paper's model, so no honest use meets it.
The modules that enforce them import them from here (the scenario's
[`SCENARIO`][cosim.limits.SCENARIO] and [`MAX_WORK`][cosim.limits.MAX_WORK], checked here by
[`check_scenario`][cosim.limits.check_scenario], the YAML reader's
[`MAX_FILE_BYTES`][cosim.limits.MAX_FILE_BYTES] and [`MAX_NODES`][cosim.limits.MAX_NODES], the path
checks' [`MAX_NAME_CHARS`][cosim.limits.MAX_NAME_CHARS], ...).

Each limit below says what it refuses; ``docs/robustness.md`` tabulates them (the table is
generated from this module: ``python -m tools.docs_tables``).
"""

from __future__ import annotations

from typing import Any

MAX_FILE_BYTES = 1_000_000
"""A cosim YAML file is a page or two; anything bigger than this is refused unread."""

MAX_NODES = 100_000
"""Values (after expanding YAML aliases) one document may hold: refuses alias bombs."""

SCENARIO: dict[str, int] = {
    "episodes": 10_000_000,
    "horizon_steps": 100_000_000,
    "deployment.subnetworks": 2_000,
    "deployment.placement_attempts": 10_000_000,
    "traffic.buffer_packets": 100_000,
    "traffic.period_ms": 1_000_000,
    "traffic.packet_bytes": 1_000_000_000,
    "metrics.histogram_bins": 1_000_000,
}
"""Upper bounds of the sizes that set a simulation's time and memory (far above any real
study, low enough that a hostile file is refused at once instead of exhausting the machine)."""

MAX_WORK = 1e13
"""Upper bound of episodes x horizon_steps x subnetworks^2 (the paper's N = 35 evaluation is
2.5e9): beyond it a run would take years, so it is refused."""

MAX_BATCH_LINKS = 20_000_000
"""Upper bound of (episodes simulated together) x subnetworks^2: the per-batch arrays (gains,
interference) hold that many numbers each, so this keeps one batch within a few hundred MB.
The default batch of 100 episodes at N = 35 is 122 500."""

MAX_SNAPSHOTS = 1_000_000
"""Deployments ``cosim rates`` may draw (it keeps one rate per link of each)."""

MAX_SWEEP_TASKS = 100_000
"""Tasks one sweep runs unless ``--max-tasks`` says more (points x schemes x chunks of
``task_episodes``): about 2.5 million episodes at 25 per task."""

MAX_TRIALS = 1_000_000
"""Trials one ``cosim tune`` study may be asked for."""

MAX_EI_CANDIDATES = 100_000
"""EI candidates one TPE step may draw per parameter (``tune --ei-candidates``; the paper's
is 24): each is evaluated under both densities at every trial."""

MAX_NAME_CHARS = 100
"""Characters of a name that becomes part of a file name (scenario ``name``, ``--study``):
with cosim's prefixes and suffixes (``tune-``, ``-<date>-<time>-<hex>``, ``.lock``) the
file name stays far below the 255 bytes a file system allows."""

MAX_PATH_CHARS = 4_000
"""Characters of a whole path given on the command line or derived from one."""

MAX_COMPONENT_BYTES = 255
"""Bytes of one component of a path (the NAME_MAX of Linux and macOS file systems)."""

MAX_TIMEOUT_S = 30 * 86_400.0
"""Longest ``--timeout`` (seconds) a command accepts: 30 days."""


def check_at_most(flag: str, value: float, limit: float, what: str = "") -> None:
    """Refuse ``value`` > ``limit`` for ``flag`` with one line (a
    [`LimitError`][cosim.errors.LimitError], exit code 2)."""
    from cosim.errors import LimitError

    if value > limit:
        extra = f" ({what})" if what else ""
        shown = str(value) if isinstance(value, int) else f"{value:g}"
        top = str(limit) if isinstance(limit, int) else f"{limit:g}"
        raise LimitError(flag, shown, f"is beyond cosim's limit of {top}{extra}")


def check_batch(flag: str, batch: int, episodes: int, subnetworks: int) -> None:
    """Refuse a batch (episodes simulated together: ``min(batch, episodes)``) whose
    per-batch arrays would exceed [`MAX_BATCH_LINKS`][cosim.limits.MAX_BATCH_LINKS] numbers (one
    line, exit code 2)."""
    from cosim.errors import LimitError

    held = min(batch, episodes) * subnetworks * subnetworks
    if held > MAX_BATCH_LINKS:
        most = max(1, MAX_BATCH_LINKS // (subnetworks * subnetworks))
        raise LimitError(flag, str(min(batch, episodes)),
                         f"episodes at once x subnetworks^2 = {held:g} is beyond cosim's limit "
                         f"of {MAX_BATCH_LINKS:g} (at N = {subnetworks}: at most {most})")


def check_scenario(scenario: Any) -> None:
    """Refuse a scenario (a [`Scenario`][cosim.scenario.whole.Scenario]) whose sizes are beyond
    [`SCENARIO`][cosim.limits.SCENARIO] or whose work is beyond
    [`MAX_WORK`][cosim.limits.MAX_WORK]: a [`LimitError`][cosim.errors.LimitError] naming its file
    and the key (one line, exit code 2)."""
    from cosim.errors import LimitError

    for key, top in SCENARIO.items():
        obj: Any = scenario
        for part in key.split("."):
            obj = getattr(obj, part)
        if obj > top:
            raise LimitError(scenario.source, key, f"{obj} is beyond cosim's limit of {top}")
    n = scenario.deployment.subnetworks
    work = float(scenario.episodes) * scenario.horizon_steps * n * n
    if work > MAX_WORK:
        raise LimitError(scenario.source, "episodes", f"episodes x horizon_steps x "
                         f"subnetworks^2 = {work:.3g} is beyond cosim's limit of "
                         f"{MAX_WORK:.0e} (years of computing)")
