"""The results table of a sweep: one row per (point, scheme), built from the store.

A row's tasks are merged in episode order with [`cosim.results.merge`][cosim.results.merge] and
summarised with [`summary`][cosim.results.SimulationResult.summary], so its fields are exactly those
of ``cosim run`` (the Table II row: ``p99_mean_lqr``, ``median_mean_lqr``, ``mean_mean_lqr``,
``fallen_share``, ``failure_rate``, ``mean_sinr_db``, ``delivered_share``, ``dropped_share``,
``mean_age_ms``, ...). Columns: the axes (``scenario`` and ``cell`` when the spec has
several, then one per grid/zip key, named by its dotted key), ``scheme``, the summary fields,
the policy's values for rows of a scheme with a typed policy
([`cosim.policy.Policy.values`][cosim.policy.Policy.values]: ``k`` and ``eta0`` for CICA rows,
learned or fixed; empty elsewhere), and ``wall_s`` (the summed wall time of the row's tasks).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cosim.atomic import atomic_paths
from cosim.policy import POLICIES, Policy, plugin_policy
from cosim.results import merge
from cosim.sweep.plan import Plan
from cosim.sweep.store import Store, decode_result

RESULTS_PARQUET = "results.parquet"
RESULTS_CSV = "results.csv"

METRICS = ("p99_mean_lqr", "median_mean_lqr", "mean_mean_lqr", "fallen_share",
           "failure_rate", "mean_sinr_db", "delivered_share", "dropped_share", "mean_age_ms")
"""The Table II fields that ``cosim plot`` draws against each axis."""


def _cell_value(v: Any) -> Any:
    """A table cell: scalars as they are, lists and mappings as compact JSON."""
    if isinstance(v, list | tuple | dict):
        return json.dumps(v)
    return v


def row_policy(plan: Plan, scheme: str, point: int, trainings: dict[str, dict[str, Any]],
               training: str | None) -> Policy | None:
    """The typed policy a row runs: learned ones from the store's ``trainings``, else that of
    its scheme when the scheme's kind has one ([`POLICIES`][cosim.policy.POLICIES])."""
    if training is not None:
        return plan.trainings[training].policy.policy_type.of(trainings[training]["policy"])
    spec = plan.points[point].scenario.scheme(scheme)
    ptype = POLICIES.get(spec.kind) or plugin_policy("scheme", spec.kind)
    return None if ptype is None else ptype.of_spec(spec)


def results_table(plan: Plan, store: Store) -> pd.DataFrame:
    """Merge every row's stored tasks into its summary; one DataFrame row per plan row."""
    trainings = store.trainings()
    records = []
    policy_cols: list[str] = []  # the policies' parameters, in order of first appearance
    for row in plan.rows:
        point = plan.points[row.point]
        parts = store.row_parts(row.point, row.scheme)
        expected = sum(t.n for t in plan.tasks if t.point == row.point
                       and t.scheme == row.scheme)
        got = sum(n for _, n, _, _ in parts)
        if got != expected:
            raise ValueError(f"row p{row.point}/{row.scheme}: {got} of {expected} episodes "
                             "stored; run the sweep again to finish it")
        wall = float(sum(w for _, _, w, _ in parts))
        sc = point.scenario
        kind = (plan.trainings[row.training].policy.kind if row.training is not None
                else sc.scheme(row.scheme).kind)
        res = merge(row.scheme, kind, [decode_result(p) for *_, p in parts], sc, wall)
        summary = res.summary()
        summary.pop("scheme")
        summary.pop("elapsed_s")
        rec = {c: _cell_value(point.coords.get(c)) for c in plan.axis_columns}
        rec["scheme"] = row.scheme
        rec.update(summary)
        pol = row_policy(plan, row.scheme, row.point, trainings, row.training)
        if pol is not None:
            values = pol.values()
            policy_cols.extend(n for n in values if n not in policy_cols)
            rec.update(values)
        rec["wall_s"] = wall
        records.append(rec)
    df = pd.DataFrame.from_records(records)
    first = [*plan.axis_columns, "scheme"]
    rest = [c for c in df.columns if c not in first and c not in (*policy_cols, "wall_s")]
    tail = [*policy_cols, "wall_s"]
    df = df[first + rest + tail]
    for c in plan.axis_columns:  # a column of mixed types (e.g. 64 and "64") reads as text
        kinds = {type(v) for v in df[c] if v is not None and not
                 (isinstance(v, float) and np.isnan(v))}
        if len(kinds) > 1 and not kinds <= {int, float}:
            df[c] = df[c].map(lambda v: None if v is None else str(v))
    return df


def write_table(df: pd.DataFrame, directory: Path) -> tuple[Path, Path]:
    """Write ``results.parquet`` and ``results.csv`` into ``directory`` as one set: both to
    temporary names first, then renamed into place together
    ([`atomic_paths`][cosim.atomic.atomic_paths]), so a reader never sees a half-written file and an
    interrupted write leaves the earlier pair."""
    parquet, csv = Path(directory) / RESULTS_PARQUET, Path(directory) / RESULTS_CSV
    with atomic_paths(parquet, csv) as (tmp_parquet, tmp_csv):
        df.to_parquet(tmp_parquet, index=False)
        df.to_csv(tmp_csv, index=False)
    return parquet, csv
