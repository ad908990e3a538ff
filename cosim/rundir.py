"""Saving a run: resolved scenario, JSON summary and per-plant costs, written atomically.

Everything goes into a temporary sibling directory that is renamed into place only
when complete, so an interrupted or failed run never leaves a half-written folder.

Run ids are unique: a default run folder is ``<scenario>-<YYYYmmdd-HHMMSS>-<8 hex>``
([`fresh_run_dir`][cosim.rundir.fresh_run_dir] draws again if that folder exists) and
every target folder is claimed up front with an ``O_EXCL`` lock file ``.<name>.lock``
beside it, so concurrent runs never race for one folder (the loser is refused before it
simulates). Temporary folders and locks of processes that no longer exist (a ``kill -9``)
are removed by the next run writing into the same parent folder. ``summary.json`` is strict
JSON: non-finite numbers are written as ``null``.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import secrets
import shutil
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cosim.atomic import atomic_path
from cosim.provenance import made_with
from cosim.results import SimulationResult
from cosim.scenario import Scenario


class OutputError(OSError):
    """An output folder that cannot be created or is taken (its message is one line);
    ``saved_in``: where the run was saved instead, when it was."""

    saved_in: Path | None = None


_STALE = re.compile(r"^\.(?P<name>.+)\.(?:tmp-(?P<pid>\d+)|lock)$")


def run_id(name: str) -> str:
    """A fresh run id: ``<name>-<YYYYmmdd-HHMMSS>-<8 random hex digits>`` (32 random bits:
    50 ids of one second collide with probability ~3e-7)."""
    from datetime import datetime

    return f"{name}-{datetime.now().strftime('%Y%m%d-%H%M%S')}-{secrets.token_hex(4)}"


def fresh_run_dir(parent: Path, name: str, tries: int = 100) -> Path:
    """``parent / run_id(name)`` for an id whose folder does not exist yet (drawn again on
    a collision; [`OutputError`][cosim.rundir.OutputError] after ``tries`` collisions)."""
    for _ in range(tries):
        path = Path(parent) / run_id(name)
        if not path.exists():
            return path
    raise OutputError(f"no free run id under {parent} after {tries} tries")


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def clean_stale(parent: Path) -> list[Path]:
    """Remove ``.<name>.tmp-<pid>`` folders and ``.<name>.lock`` files in ``parent`` whose
    process is gone (killed cosim runs); returns what was removed."""
    removed: list[Path] = []
    try:
        entries = list(Path(parent).iterdir())
    except OSError:
        return removed
    for p in entries:
        m = _STALE.match(p.name)
        if not m:
            continue
        if m["pid"] is not None:
            pid = int(m["pid"])
        else:
            try:
                pid = int(p.read_text().split()[0])
            except (OSError, ValueError, IndexError):
                continue
        if pid == os.getpid() or _pid_alive(pid):
            continue
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)
        removed.append(p)
    return removed


def _lock(final: Path) -> Path:
    """Claim ``final`` with an O_EXCL lock file beside it (holding our pid)."""
    lock = final.parent / f".{final.name}.lock"
    try:
        fd = os.open(lock, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    except FileExistsError:
        raise OutputError(f"{final} is being written by another cosim process") from None
    except OSError as exc:  # no inode left, a read-only place
        raise _fault(f"cannot create {lock}", exc) from None
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(f"{os.getpid()}\n")
    except OSError as exc:  # a full disk: no lock is left behind
        lock.unlink(missing_ok=True)
        raise _fault(f"cannot create {lock}", exc) from None
    return lock


def _fault(message: str, exc: OSError) -> OutputError:
    """An [`OutputError`][cosim.rundir.OutputError] for an OS refusal, keeping its ``errno`` (a full
    disk is a fault of the machine, not of the path: the command reports it as such)."""
    err = OutputError(f"{message}: {exc.strerror or exc}")
    err.errno = exc.errno
    return err


def _mkdirs(path: Path) -> None:
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _fault(f"cannot create {path}", exc) from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write into {path}: permission denied")


@contextmanager
def atomic_dir(final: Path) -> Iterator[Path]:
    """Yield a temporary directory that becomes ``final`` only if the block succeeds.

    ``final`` is claimed on entry (lock file), so a second process asking for the same folder
    fails at once with [`OutputError`][cosim.rundir.OutputError], as does an uncreatable or
    unwritable parent.
    """
    final = Path(final)
    if final.exists():
        raise OutputError(f"{final} already exists; choose a new directory")
    _mkdirs(final.parent)
    clean_stale(final.parent)
    lock = _lock(final)
    try:
        if final.exists():
            raise OutputError(f"{final} already exists; choose a new directory")
        tmp = final.parent / f".{final.name}.tmp-{os.getpid()}"
        shutil.rmtree(tmp, ignore_errors=True)
        try:
            tmp.mkdir()
        except OSError as exc:
            raise _fault(f"cannot create {tmp}", exc) from None
        try:
            yield tmp
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        _move_into_place(tmp, final)
    finally:
        lock.unlink(missing_ok=True)


def _move_into_place(tmp: Path, final: Path) -> None:
    """Rename the finished ``tmp`` to ``final``; if something else took ``final`` meanwhile
    (not a cosim run: those honour the lock), keep the results under a fresh sibling name
    and raise [`OutputError`][cosim.rundir.OutputError] naming it (its ``saved_in``)."""
    if not final.exists():
        try:
            os.rename(tmp, final)
            return
        except OSError:
            pass
    alt = final.parent / run_id(final.name)
    os.rename(tmp, alt)
    err = OutputError(f"{final} was created by something else meanwhile; the run is saved "
                      f"in {alt} instead")
    err.saved_in = alt
    raise err


def strict_json(v: Any) -> Any:
    """``v`` with every non-finite float (NaN, inf) replaced by ``None`` (JSON ``null``)."""
    if isinstance(v, float | np.floating):
        return float(v) if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: strict_json(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [strict_json(x) for x in v]
    if isinstance(v, np.integer):
        return int(v)
    return v


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` as strict JSON (``null`` for non-finite numbers), atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(strict_json(data), indent=1, allow_nan=False))


def aoi_histograms(result: SimulationResult) -> dict[str, list[int]]:
    """The counts of the ages of information (entry a: plant-TTIs of age a ms) at the
    controller and at the actuator, without their trailing zeros (``hist_aoi_controller``,
    ``hist_aoi_actuator``: the CCDFs of ``cosim plot``); none for a result without them."""
    if result.aoi_hist is None:
        return {}
    return {f"hist_aoi_{side}": np.trim_zeros(result.aoi_hist[row], "b").tolist()
            for row, side in enumerate(("controller", "actuator"))}


def write_run(directory: Path, scenario: Scenario, results: Sequence[SimulationResult],
              extra: dict[str, Any] | None = None) -> None:
    """Write ``scenario.yaml``, ``summary.json`` and ``mean_lqr.csv`` into ``directory``.

    ``mean_lqr.csv`` has one row per (scheme, episode, plant): ``pandas.read_csv`` reads it.
    ``summary.json`` holds each scheme's Table II row and the fixed-bin histograms of
    |x| and |theta| behind the CCDFs (bin edges in log10, with under/overflow bins), the
    counts of the ages of information ([`aoi_histograms`][cosim.rundir.aoi_histograms]), and
    what the run was made with ([`cosim.provenance.made_with`][cosim.provenance.made_with]);
    with subnetwork classes a ``classes`` section, scheme -> class -> that class's metrics
    ([`SimulationResult.class_summaries`][cosim.results.SimulationResult.class_summaries]).
    """
    directory = Path(directory)
    (directory / "scenario.yaml").write_text(yaml.safe_dump(scenario.to_dict(), sort_keys=False))
    lo, hi = scenario.metrics.histogram_range_log10
    summary = {
        "scenario": scenario.name,
        "source": scenario.source,
        "subnetworks": scenario.deployment.subnetworks,
        "horizon_steps": scenario.horizon_steps,
        **(extra or {}),
        "made_with": made_with(),
        "histogram_edges_log10": np.linspace(lo, hi, scenario.metrics.histogram_bins + 1).tolist(),
        "schemes": [
            {**r.summary(), **{f"hist_abs_{name}": r.hist[f].tolist()
                               for f, (name, _) in enumerate(r.failure)}, **aoi_histograms(r)}
            for r in results
        ],
    }
    if scenario.deployment.classes:  # each scheme's metrics per subnetwork class
        summary["classes"] = {r.scheme: r.class_summaries() for r in results}
    write_json(directory / "summary.json", summary)
    with open(directory / "mean_lqr.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["scheme", "episode", "plant", "mean_lqr"])
        for r in results:
            for i, ep in enumerate(r.episodes):
                for n, v in enumerate(r.mean_lqr[i]):
                    w.writerow([r.scheme, int(ep), n, repr(float(v))])
