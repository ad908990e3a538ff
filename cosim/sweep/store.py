"""The sweep's store: one SQLite file, ``DIR/store.sqlite``, that makes a sweep resumable.

Each finished task (the raw per-episode accumulators of one episode batch, as
[`BatchResult`][cosim.results.BatchResult] arrays) and each finished training (its learned policy)
is inserted in its own transaction as soon as it completes, so a killed sweep loses only the
tasks that were running. The store remembers the SHA-256 of the plan it was made for: the
resolved model of every point and training ([`cosim.sweep.identity`][cosim.sweep.identity]), so an
inert edit of a file (a comment, a removed default) resumes, while a real change is refused once
anything is stored (an empty store simply takes the new plan), naming what differs. A store
made before that identity (it remembers the old SHA) is recognised and upgraded.

A training's policy is stored as its values
([`cosim.policy.Policy.values`][cosim.policy.Policy.values]): CICA's ``k`` and ``eta0`` in their own
columns (the schema of the first stores), any other policy's values in the JSON ``info`` (key
``policy``), the columns then 0. Only the process running ``cosim sweep`` writes to it; workers
return results over Dask.
"""

from __future__ import annotations

import dataclasses
import io
import json
import sqlite3
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from cosim.policy import Policy, policy_type
from cosim.results import BatchResult

STORE_NAME = "store.sqlite"
MADE_WITH = "made_with.json"
"""Beside the results: every installation that computed part of the sweep."""

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS tasks (
    key TEXT PRIMARY KEY, point INTEGER NOT NULL, scheme TEXT NOT NULL,
    first_episode INTEGER NOT NULL, episodes INTEGER NOT NULL, wall_s REAL NOT NULL,
    worker TEXT, finished REAL NOT NULL, payload BLOB NOT NULL);
CREATE TABLE IF NOT EXISTS trainings (
    key TEXT PRIMARY KEY, k REAL NOT NULL, eta0 REAL NOT NULL, info TEXT NOT NULL,
    finished REAL NOT NULL);
"""


class StoreMismatch(ValueError):
    """The store under DIR was made for another spec (or is not a sweep store)."""


def _plain(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_plain(x) for x in v]
    return v


def encode_result(res: BatchResult) -> bytes:
    """The per-episode arrays, histograms, scheme stats and time of a batch as bytes (npz; no
    pickle), independent of the class that produced them."""
    arrays: dict[str, Any] = {}  # Any: np.savez_compressed's keywords are arrays or a flag
    meta: dict[str, Any] = {}
    for f in dataclasses.fields(BatchResult):
        v = getattr(res, f.name)
        if isinstance(v, np.ndarray):
            arrays[f.name] = v
        elif f.name != "trace":
            meta[f.name] = _plain(v)
    buf = io.BytesIO()
    np.savez_compressed(buf, __meta__=np.array(json.dumps(meta)), **arrays)
    return buf.getvalue()


def decode_result(payload: bytes) -> BatchResult:
    """The [`BatchResult`][cosim.results.BatchResult] of
    [`encode_result`][cosim.sweep.store.encode_result] (without a trace)."""
    with np.load(io.BytesIO(payload), allow_pickle=False) as z:
        meta = json.loads(str(z["__meta__"]))
        arrays = {k: z[k] for k in z.files if k != "__meta__"}
    names = {f.name for f in dataclasses.fields(BatchResult)}
    required = {f.name for f in dataclasses.fields(BatchResult)  # later fields may be absent
                if f.default is dataclasses.MISSING}
    fields = {**arrays, **meta, "trace": None}
    missing = required - set(fields)
    if missing:
        raise StoreMismatch(f"a stored task lacks {', '.join(sorted(missing))} (made by another "
                            "cosim version)")
    return BatchResult(**{k: v for k, v in fields.items() if k in names})


class Store:
    """Finished tasks and trainings of one sweep, in ``DIR/store.sqlite``."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.db = sqlite3.connect(self.path, timeout=60)
        self.db.executescript(_SCHEMA)
        self.db.commit()

    @classmethod
    def open(cls, directory: Path, sha: str, spec: dict[str, Any],
             legacy: Callable[[], str] | None = None,
             identity: Mapping[str, Any] | None = None,
             describe: Callable[[dict[str, Any] | None], str | None] | None = None) -> Store:
        """Open (or create) the store of ``directory`` for the plan ``sha``; refuse a store
        made for another plan with a one-line message naming what differs. ``legacy()`` is
        the plan's SHA under the old identity (a store that remembers it is upgraded to
        ``sha``); ``identity`` is what the store keeps to name a difference later, and
        ``describe(stored identity)`` names one now."""
        directory = Path(directory)
        path = directory / STORE_NAME
        if directory.exists() and not path.exists() and any(directory.iterdir()):
            raise StoreMismatch(f"{directory} exists and is not a sweep directory (no "
                                f"{STORE_NAME}); give a new --out")
        directory.mkdir(parents=True, exist_ok=True)
        store = cls(path)
        stored = store.meta("sha256")
        if stored is None or (stored != sha and store.empty()) or (
                stored != sha and legacy is not None and stored == legacy()):
            # new, nothing computed yet (e.g. a failed start), or made by the old identity
            if stored is None:
                store.set_meta("created", time.strftime("%Y-%m-%d %H:%M:%S"))
            store.set_meta("sha256", sha)
            store.set_meta("spec", json.dumps(spec))
            if identity is not None:
                store.set_meta("identity", json.dumps(identity))
        elif stored != sha:
            old = json.loads(store.meta("spec") or "{}")
            diff = [k for k in sorted(set(old) | set(spec)) if old.get(k) != spec.get(k)]
            kept = store.meta("identity")
            model = describe(json.loads(kept) if kept else None) if describe else None
            what = "; ".join(
                ([f"its spec differs in {', '.join(diff)}"] if diff else []) +
                ([model] if model else []) or
                ["a scenario file it uses (or the cosim version) changed"])
            store.close()
            raise StoreMismatch(f"{directory} holds a sweep of another spec ({what}); give a "
                                f"new --out, or delete {directory} to start over")
        return store

    def empty(self) -> bool:
        """Whether no task and no training is stored yet."""
        return (self.db.execute("SELECT COUNT(*) FROM tasks").fetchone()[0] == 0 and
                self.db.execute("SELECT COUNT(*) FROM trainings").fetchone()[0] == 0)

    def close(self) -> None:
        self.db.close()

    def meta(self, key: str) -> str | None:
        row = self.db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return None if row is None else row[0]

    def set_meta(self, key: str, value: str) -> None:
        with self.db:
            self.db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, value))

    def made_with(self) -> list[dict[str, Any]]:
        """Every distinct installation that computed part of this store
        ([`cosim.provenance.made_with`][cosim.provenance.made_with] of the client and of each Dask
        worker)."""
        return json.loads(self.meta("made_with") or "[]")

    def add_made_with(self, records: list[dict[str, Any]]) -> None:
        """Remember ``records`` beside those already kept (each distinct one once)."""
        kept = self.made_with()
        kept += [r for i, r in enumerate(records) if r not in kept and r not in records[:i]]
        self.set_meta("made_with", json.dumps(kept))

    # ---- tasks ---------------------------------------------------------------------------
    def done_tasks(self) -> set[str]:
        return {r[0] for r in self.db.execute("SELECT key FROM tasks")}

    def put_task(self, key: str, point: int, scheme: str, first: int, n: int, wall_s: float,
                 worker: str, payload: bytes) -> None:
        """Persist one finished task (one transaction: all of it or nothing)."""
        with self.db:
            self.db.execute("INSERT OR REPLACE INTO tasks VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                            (key, point, scheme, first, n, wall_s, worker, time.time(),
                             payload))

    def delete_task(self, key: str) -> None:
        with self.db:
            self.db.execute("DELETE FROM tasks WHERE key = ?", (key,))

    def row_parts(self, point: int, scheme: str) -> list[tuple[int, int, float, bytes]]:
        """(first episode, episodes, wall seconds, payload) of a row's tasks, in episode order."""
        return list(self.db.execute(
            "SELECT first_episode, episodes, wall_s, payload FROM tasks WHERE point = ? AND "
            "scheme = ? ORDER BY first_episode", (point, scheme)))

    # ---- trainings -----------------------------------------------------------------------
    def trainings(self) -> dict[str, dict[str, Any]]:
        """Training key -> what [`put_training`][cosim.sweep.store.Store.put_training] stored: the
        policy's values under ``policy`` (name -> value), the training's facts (trial, p99, ...)
        beside them, or ``failed`` (why it could not run)."""
        out = {}
        for key, k, eta0, info in self.db.execute("SELECT key, k, eta0, info FROM trainings"):
            d = json.loads(info)
            if "failed" not in d and "policy" not in d:  # CICA's values in their columns
                d["policy"] = {"k": k, "eta0": eta0}
            out[key] = d
        return out

    def policy(self, key: str, kind: str) -> Policy:
        """The learned policy of training ``key``, typed (its scheme kind ``kind``)."""
        return policy_type(kind).of(self.trainings()[key]["policy"])

    def put_training(self, key: str, result: Mapping[str, Any]) -> None:
        """Persist a finished training: ``result["policy"]`` (a typed policy or its values)
        and the training's facts. CICA's values go into the ``k``, ``eta0`` columns."""
        info = dict(result)
        pol = info.pop("policy", None)
        values = pol.values() if isinstance(pol, Policy) else dict(pol or {})
        if set(values) == {"k", "eta0"}:
            k, eta0 = float(values["k"]), float(values["eta0"])
        else:
            k = eta0 = 0.0
            if values:
                info["policy"] = {n: float(v) for n, v in values.items()}
        with self.db:
            self.db.execute("INSERT OR REPLACE INTO trainings VALUES (?, ?, ?, ?, ?)",
                            (key, k, eta0, json.dumps(_plain(info)), time.time()))
