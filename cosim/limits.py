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

import math
from typing import Any

from cosim import sizing  # the medium a scenario uses (its names stay out of this module)

MAX_FILE_BYTES = 1_000_000
"""A cosim YAML file is a page or two; anything bigger than this is refused unread."""

MAX_NODES = 100_000
"""Values (after expanding YAML aliases) one document may hold: refuses alias bombs."""

SCENARIO: dict[str, int] = {
    "episodes": 10_000_000,
    "horizon_steps": 100_000_000,
    "deployment.subnetworks": 20_000,
    "deployment.placement_attempts": 10_000_000,
    "traffic.buffer_packets": 100_000,
    "traffic.period_ms": 1_000_000,
    "traffic.packet_bytes": 1_000_000_000,
    "metrics.histogram_bins": 1_000_000,
}
"""Upper bounds of the sizes that set a simulation's time and memory (far above any real
study, low enough that a hostile file is refused at once instead of exhausting the machine)."""

MAX_WORK = 1e13
"""Upper bound of link-steps, plant-steps (episodes x horizon_steps x subnetworks) x the links
each receiver sums (N on the dense medium, k + 1 on the sparse one; the paper's N = 35
evaluation is 2.5e9): beyond it a run would take years, so it is refused."""

MAX_BATCH_BYTES = 4_000_000_000
"""Upper bound of the memory one batch (the episodes simulated together) may take, in bytes, as
[`batch_bytes`][cosim.limits.batch_bytes] estimates it from the medium the scenario uses: 4 GB,
a sixth of a 24 GB machine. The default batch of 100 episodes at N = 35 takes about 10 MB."""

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


PLANT_BYTES = 1_500
"""Bytes per plant of a batch besides its links: the packed state rows, the buffer ring and
the noise chunks of a 4-state cart-pole with 4 packets (an upper estimate)."""


def batch_bytes(scenario: Any, episodes: int) -> int:
    """Bytes a batch of ``episodes`` takes, estimated from the medium the scenario uses
    ([`cosim.sizing.medium_choice`][cosim.sizing.medium_choice]; a
    [`Scenario`][cosim.scenario.whole.Scenario], or an int N: the dense
    medium on one band with a static channel).

    Per link (N per receiver dense, k + 1 sparse), as ``cosim/engine.py`` and
    ``cosim/fading.py`` (``ChannelState``) allocate them: the large-scale gain, the static gain
    (moving: the copy updated in place) and the channel's gain for each of K sub-bands (8 bytes
    each); the index of a kept link (sparse); with fading over time
    [`fading_bytes`][cosim.limits.fading_bytes]; moving, the N x N LOS distances (dense) or the
    kept links' gains and LOS distances (sparse) and the new large-scale gain of an update.
    Per plant [`PLANT_BYTES`][cosim.limits.PLANT_BYTES]. Per episode of moving subnetworks the
    shadowing map over the hall (``cosim/mobility.py``: one [nx, ny] field of 8-byte numbers
    per episode, kept all episode): about 10 MB at N = 1,000. And the largest array of one
    episode's set-up (the dense channel: about six N x N temporaries and the 2N x 2N
    shadowing covariance; the sparse one: a block of LOS draws, and the covariance or the FFT
    map of the shadowing field; moving: the torus of the map's FFT).

    Parameters
    ----------
    scenario : Scenario or int
        The scenario, or N for the dense medium on one band with a static channel.
    episodes : int
        The episodes simulated together.

    Returns
    -------
    int
        The estimate in bytes (an upper one: ``tests/test_limits_memory.py`` holds it within
        a factor of the measured resident memory of real runs).
    """
    if isinstance(scenario, int):
        n = scenario
        return episodes * n * (n * 8 * 3 + PLANT_BYTES) + _dense_setup_bytes(n)
    from cosim.shadow_map import grid_shape

    n, k, cfg = scenario.deployment.subnetworks, scenario.radio.subbands, scenario.channel
    moving = scenario.deployment.mobility.moving
    sparse = sizing.medium_choice(scenario)[0] == "sparse"
    links = sizing.slots(scenario) if sparse else n
    per_link = 8 * (1 + 2 * k) + (8 if sparse else 0) + fading_bytes(scenario)
    if moving:  # cosim/mobility.py los_until [E, N, N]; cosim/moving_lists.py _large, _los
        per_link += 8 + (16 if sparse else 8)
    nx, ny = grid_shape(scenario.deployment.area_m, cfg.shadowing_grid_m)
    per_episode = n * (links * per_link + PLANT_BYTES) + (8 * nx * ny if moving else 0)
    if moving:  # no static channel drawn: each episode's map is drawn on its torus instead
        # (its transient copy while the maps are stacked comes after the torus is freed)
        setup = _torus_bytes(scenario) + (8 * n * links if sparse else _dense_setup_bytes(n))
    elif not sparse:
        setup = _dense_setup_bytes(n)
    elif n <= sizing.CHOLESKY_MAX:
        setup = 8 * (sizing.BLOCK_ROWS * n + 2 * (2 * n) ** 2)
    else:  # the shadowing map: its torus of complex numbers and the normals behind them
        setup = 8 * sizing.BLOCK_ROWS * n + _torus_bytes(scenario)
    return episodes * per_episode + setup


def fading_bytes(scenario: Any) -> int:
    """Bytes per link that fading over time adds (``cosim/fading.py``, ``ChannelState``), for
    each of K sub-bands: AR(1) with counter draws (``counter``, ``box_muller``) its state
    h(t-1) as one [2, E, L] array of 8-byte numbers updated in place (16) and two gain
    buffers used in turn (16); with the
    numpy stream h as two arrays (16), the buffers (16) and a chunk of ``FADING_CHUNK``
    complex innovations per link (16 each, twice while the episodes' chunks are stacked);
    block fading |h|^2 of the block (8, or the stream's chunk of ``FADING_CHUNK``) and the
    gain it makes (8); none when the channel is static (moving: a copy of the gain per
    update, 8).

    Parameters
    ----------
    scenario : Scenario
        The scenario (its ``channel``, ``radio.subbands`` and ``deployment.mobility``).

    Returns
    -------
    int
        Bytes per link, all K sub-bands together.
    """
    from cosim.rng import FADING_CHUNK

    cfg, k = scenario.channel, scenario.radio.subbands
    moving = scenario.deployment.mobility.moving
    model = cfg.fading_model if cfg.fading == "rayleigh" else "static"
    if moving and model == "static" and cfg.fading == "rayleigh":
        model = "ar1"  # a moving link fades (ChannelState: AR(1) at the speed's correlation)
    stream = cfg.fading_generator == "stream"
    if model == "ar1":
        return k * (16 + 16 + (2 * 16 * FADING_CHUNK if stream else 0))
    if model == "block":
        return k * ((2 * 8 * FADING_CHUNK if stream else 16) + 8)
    return 8 * k if moving else 0


def _torus_bytes(scenario: Any) -> int:
    """The shadowing map's draw (``cosim/shadow_map.py``, ``shadowing_map``): on a torus of
    next_fast_len(side + 4 d_c / grid) nodes per side, the normals (16 bytes a node), the
    complex spectrum (16) and its first FFT pass (16)."""
    from scipy import fft

    from cosim.shadow_map import grid_shape

    cfg = scenario.channel
    pad = math.ceil(4 * cfg.shadowing_correlation_m / cfg.shadowing_grid_m)
    nx, ny = grid_shape(scenario.deployment.area_m, cfg.shadowing_grid_m)
    return 16 * 3 * fft.next_fast_len(nx + pad) * fft.next_fast_len(ny + pad)


def _dense_setup_bytes(n: int) -> int:
    """One dense episode's set-up: about six N x N temporaries and the 2N x 2N covariance of
    the shadowing field with its Cholesky factor."""
    return 8 * (6 * n * n + 2 * (2 * n) ** 2)


def check_batch(flag: str, batch: int, episodes: int, scenario: Any) -> None:
    """Refuse a batch (episodes simulated together: ``min(batch, episodes)``) that would take
    more than [`MAX_BATCH_BYTES`][cosim.limits.MAX_BATCH_BYTES]
    ([`batch_bytes`][cosim.limits.batch_bytes]), with one line saying how much it needs and how
    many episodes would fit ([`LimitError`][cosim.errors.LimitError], exit code 2)."""
    from cosim.errors import LimitError

    held = min(batch, episodes)
    need = batch_bytes(scenario, held)
    if need > MAX_BATCH_BYTES:
        fixed = batch_bytes(scenario, 0)
        most = max(0, int((MAX_BATCH_BYTES - fixed) // (batch_bytes(scenario, 1) - fixed)))
        n = scenario if isinstance(scenario, int) else scenario.deployment.subnetworks
        fits = f"at most {most} episodes at once" if most else "not even one episode fits"
        raise LimitError(flag, str(held),
                         f"a batch of {held} episodes at N = {n} needs about {need / 1e9:.3g} GB, "
                         f"beyond cosim's limit of {MAX_BATCH_BYTES / 1e9:g} GB ({fits})")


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
    medium = sizing.medium_choice(scenario)[0]
    links = sizing.slots(scenario) if medium == "sparse" else n
    work = float(scenario.episodes) * scenario.horizon_steps * n * links
    if work > MAX_WORK:
        raise LimitError(scenario.source, "episodes", f"episodes x horizon_steps x "
                         f"subnetworks x links per receiver ({medium} medium) = {work:.3g} is "
                         f"beyond cosim's limit of {MAX_WORK:.0e} (years of computing)")
