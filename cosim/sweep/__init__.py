"""``cosim sweep``: parameter studies over scenario overrides, run on Dask distributed.

One job per module:

- [`cosim.sweep.spec`][cosim.sweep.spec]: reads and validates a sweep spec (YAML) into a
  [`SweepSpec`][cosim.sweep.spec.SweepSpec]: scenario file(s), schemes, ``set``, ``grid``
  (cartesian), ``zip`` (axes that vary together), named ``cells`` and ``policies``
  ([`PolicyEntry`][cosim.sweep.spec.PolicyEntry]: a typed policy, fixed, or its search ranges,
  learned);
- [`cosim.sweep.size`][cosim.sweep.size]: counts the plan from the spec's axes alone (announced, and
  refused above ``--max-tasks``, before any point is built);
- [`cosim.sweep.plan`][cosim.sweep.plan]: expands the spec into points (one resolved scenario each),
  rows (point x scheme), training jobs and tasks (row x episode batch);
- [`cosim.sweep.identity`][cosim.sweep.identity]: what a store is for, the resolved model of every
  point and training (inert edits of the files leave it unchanged);
- [`cosim.sweep.store`][cosim.sweep.store]: the SQLite store under the output directory that
  persists each finished task and training as it completes (what makes a sweep resumable);
- [`cosim.sweep.execute`][cosim.sweep.execute]: runs the missing tasks on a Dask cluster (embedded
  ``LocalCluster`` or an existing scheduler) and persists them as they complete;
- [`cosim.sweep.table`][cosim.sweep.table]: merges the stored per-episode results of each row in
  episode order into the results table (Table II fields from ``SimulationResult.summary``).

Importing this package is light (no dask); the submodules load what they need.
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "SweepSpec": "spec", "PolicyEntry": "spec", "load_spec": "spec", "spec_from_dict": "spec",
    "PlanSize": "size", "count_plan": "size",
    "Plan": "plan", "make_plan": "plan", "Identity": "identity",
    "Store": "store",
    "run_sweep": "execute", "SweepOutcome": "execute",
    "results_table": "table", "write_table": "table",
}

__all__ = list(_LAZY)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f"cosim.sweep.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'cosim.sweep' has no attribute {name!r}")
