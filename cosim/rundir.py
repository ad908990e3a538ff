"""Saving a run: resolved scenario, JSON summary and per-plant costs, written atomically.

Everything goes into a temporary sibling directory that is renamed into place only
when complete, so an interrupted or failed run never leaves a half-written folder.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cosim.results import SimulationResult
from cosim.scenario import Scenario


@contextmanager
def atomic_dir(final: Path) -> Iterator[Path]:
    """Yield a temporary directory that becomes ``final`` only if the block succeeds."""
    final = Path(final)
    if final.exists():
        raise FileExistsError(f"{final} already exists")
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.parent / f".{final.name}.tmp-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    os.replace(tmp, final)


def write_run(directory: Path, scenario: Scenario, results: Sequence[SimulationResult],
              extra: dict[str, Any] | None = None) -> None:
    """Write ``scenario.yaml``, ``summary.json`` and ``mean_lqr.csv`` into ``directory``.

    ``mean_lqr.csv`` has one row per (scheme, episode, plant): ``pandas.read_csv`` reads it.
    ``summary.json`` holds each scheme's Table II row and the fixed-bin histograms of
    |x| and |theta| behind the CCDFs (bin edges in log10, with under/overflow bins).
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
        "histogram_edges_log10": np.linspace(lo, hi, scenario.metrics.histogram_bins + 1).tolist(),
        "schemes": [
            {**r.summary(), "hist_abs_x": r.hist_x.tolist(),
             "hist_abs_theta": r.hist_theta.tolist()}
            for r in results
        ],
    }
    (directory / "summary.json").write_text(json.dumps(summary, indent=1))
    with open(directory / "mean_lqr.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["scheme", "episode", "plant", "mean_lqr"])
        for r in results:
            for i, ep in enumerate(r.episodes):
                for n, v in enumerate(r.mean_lqr[i]):
                    w.writerow([r.scheme, int(ep), n, repr(float(v))])
