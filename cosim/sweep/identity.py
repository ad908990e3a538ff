"""What a sweep's store is for: the resolved model of every point and training.

A stored task is the result of simulating one scheme at one point, and that result depends on
the values the engine sees there, nothing else: the point's resolved scenario (every section,
defaults filled in, validated) less its name, the scheme entry each of its rows runs (a
learned row: its base scheme and the key of the training that sets its policy), and the
episode batching (``task_episodes``). A training depends on its resolved scenario (less the
evaluation episodes and seed and the parameters it learns), the tuned scheme, the budget, the
seeds and the search ranges. The store's identity is the SHA-256 of these models, point by
point, in plan order (stored tasks are keyed by point index).

So an inert edit of a file leaves it unchanged: a comment, a key removed that equals its
default, reordered keys, a scheme of the scenario that the sweep does not run, a spec value
equal to the scenario's, a renamed cell or a moved file. A real change (a value the engine
sees) changes it, and [`Identity`][cosim.sweep.identity.Identity] keeps enough (each point's digest,
the first point's and every training's model) for [`cosim.sweep.store`][cosim.sweep.store] to name
what changed.

Stores made before this identity remember [`legacy_sha`][cosim.sweep.identity.legacy_sha] (the
resolved spec's text plus every point's whole scenario); they are recognised and upgraded once.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import Any

from cosim.scenario import LATER_KEYS, Scenario

IDENTITY_VERSION = 2
"""Version of the identity recipe (1: [`legacy_sha`][cosim.sweep.identity.legacy_sha]). The
functions here take a plan ([`cosim.sweep.plan.Plan`][cosim.sweep.plan.Plan]) and its trainings as
arguments; this module imports no plan, so the plan can ask it for its identity."""

LEGACY_SCHEMA_VERSION = 1
"""The schema number the old SHA hashed (``SCHEMA_VERSION`` of the plan before the model
identity)."""

DIGEST_CHARS = 16
"""Hex characters of each point's digest kept in the store (for naming what changed)."""


@dataclass(frozen=True)
class Identity:
    """A plan's identity: ``sha`` (what a store is opened for), the digest of each point's
    model, the first point's model and each training's model (to name a difference)."""

    sha: str
    points: tuple[str, ...]
    first: dict[str, Any]
    trainings: dict[str, dict[str, Any]]

    def summary(self) -> dict[str, Any]:
        """What the store keeps of it (JSON-able; a few bytes per point)."""
        return {"version": IDENTITY_VERSION, "points": [d[:DIGEST_CHARS] for d in self.points],
                "first": self.first, "trainings": self.trainings}


def _digest(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()


def _without_schemes(sc: Scenario) -> tuple[dict[str, Any], dict[str, Any]]:
    d = sc.model_dict()
    d.pop("name", None)
    return d, d.pop("schemes")


def training_model(t: Any) -> dict[str, Any]:
    """What a training's result depends on (see the module docstring)."""
    p = t.policy
    d, schemes = _without_schemes(t.scenario)
    for key in ("episodes", "seed"):  # evaluation only: training uses its own
        d.pop(key, None)
    base = {k: v for k, v in schemes[p.scheme].items() if k not in p.policy_type.names()}
    return {**d, "tuned": {"scheme": p.scheme, **base}, "kind": p.kind, "trials": p.trials,
            "episodes_per_trial": p.episodes, "train_seed": t.train_seed,
            "ranges": {n: list(r) for n, r in p.ranges.items()},
            "startup_trials": p.startup_trials, "ei_candidates": p.ei_candidates,
            "sampler_seed": p.sampler_seed}


def plan_identity(plan: Any) -> Identity:
    """The identity of ``plan`` (see the module docstring)."""
    runs: dict[int, dict[str, Any]] = {}
    for r in plan.rows:
        runs.setdefault(r.point, {})[r.scheme] = r.training
    points, first = [], {}
    for p in plan.points:
        d, schemes = _without_schemes(p.scenario)
        rows = {}
        for scheme, training in sorted(runs.get(p.index, {}).items()):
            if training is None:
                rows[scheme] = schemes[scheme]
            else:
                pol = plan.trainings[training].policy
                base = {k: v for k, v in schemes[pol.scheme].items()
                        if k not in pol.policy_type.names()}
                rows[scheme] = {"base": base, "policy_of_training": training}
        model = {**d, "runs": rows, "task_episodes": plan.spec.task_episodes}
        if p.index == 0:
            first = model
        points.append(_digest(model))
    trainings = {k: training_model(t) for k, t in plan.trainings.items()}
    sha = _digest({"identity": IDENTITY_VERSION, "points": points,
                   "trainings": {k: _digest(m) for k, m in trainings.items()}})
    return Identity(sha, tuple(points), json.loads(json.dumps(first)),
                    json.loads(json.dumps(trainings)))


def _flat(obj: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(obj, dict):
        out: dict[str, Any] = {}
        for k, v in obj.items():
            out.update(_flat(v, f"{prefix}{k}."))
        return out
    return {prefix[:-1]: obj}


def _changes(old: dict[str, Any], new: dict[str, Any], most: int = 3) -> str:
    a, b = _flat(old), _flat(new)
    keys = [k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
    parts = [f"{k} {json.dumps(a.get(k))} -> {json.dumps(b.get(k))}" for k in keys[:most]]
    return ", ".join(parts) + (f" and {len(keys) - most} more" if len(keys) > most else "")


def describe_change(stored: dict[str, Any] | None, now: Identity,
                    labels: list[str]) -> str | None:
    """What differs between a stored identity summary and ``now`` (``labels[i]`` names point
    i), as a phrase; ``None`` when the store keeps no summary (a store of the old identity)."""
    if not stored or stored.get("version") != IDENTITY_VERSION:
        return None
    old_pts, new_pts = stored.get("points", []), [d[:DIGEST_CHARS] for d in now.points]
    if len(old_pts) != len(new_pts):
        return f"it has {len(old_pts)} points, the spec now {len(new_pts)}"
    for i, (a, b) in enumerate(zip(old_pts, new_pts, strict=True)):
        if a != b:
            where = f"point {i} ({labels[i]})" if labels[i] else f"point {i}"
            if i == 0:
                return f"the model at {where} differs: {_changes(stored['first'], now.first)}"
            return f"the model at {where} differs"
    old_tr = stored.get("trainings", {})
    for key in sorted(set(old_tr) | set(now.trainings)):
        if key not in old_tr or key not in now.trainings:
            return f"training {key} is {'new' if key not in old_tr else 'gone'}"
        if old_tr[key] != now.trainings[key]:
            return f"training {key} differs: {_changes(old_tr[key], now.trainings[key])}"
    return "the task batching differs"


# ---- the identity of stores made before the model identity --------------------------------
def _legacy_training(t: Any, resolved: dict[str, Any]) -> dict[str, Any]:
    p = t.policy
    entry = resolved.get("policies", {}).get(p.name, {})
    d = t.scenario.model_dict()
    d.pop("name", None)
    ranges = {f"{n}_range": entry.get(f"{n}_range", list(r)) for n, r in p.ranges.items()}
    return {"key": t.key, "scenario": d, "scheme": p.scheme, "trials": p.trials,
            "episodes": p.episodes, "train_seed": t.train_seed, **ranges,
            "startup_trials": p.startup_trials, "ei_candidates": p.ei_candidates,
            "sampler_seed": p.sampler_seed}


def _as_before(resolved: Any) -> Any:
    """The resolved spec as the code of the legacy recipe saw it: ``set`` entries of keys
    added later ([`cosim.scenario.LATER_KEYS`][cosim.scenario.LATER_KEYS]) at the value they had
    before are left out (e.g. ``channel.fading_generator: stream``, which committed specs now
    state)."""
    if isinstance(resolved, list):
        return [_as_before(v) for v in resolved]
    if not isinstance(resolved, dict):
        return resolved
    out = {}
    for k, v in resolved.items():
        if k == "set" and isinstance(v, dict):
            v = {key: x for key, x in v.items()
                 if LATER_KEYS.get(tuple(key.split(".", 1)), _ABSENT) != x}
            if not v:
                continue
        out[k] = _as_before(v)
    return out


_ABSENT = object()


def legacy_sha(plan: Any) -> str:
    """The SHA-256 that stores made before
    [`IDENTITY_VERSION`][cosim.sweep.identity.IDENTITY_VERSION] 2 remember: schema 1, the resolved
    spec, each point's coordinates and whole resolved scenario (less its name), each training's
    identity. Computed only to recognise such a store."""

    points = []
    for p in plan.points:
        d = p.scenario.model_dict()
        d.pop("name", None)
        points.append({"coords": p.coords, "scenario": d})
    identity = {"schema": LEGACY_SCHEMA_VERSION, "spec": _as_before(plan.spec.resolved),
                "points": points,
                "trainings": [_legacy_training(t, plan.spec.resolved)
                              for t in plan.trainings.values()]}
    return _digest(identity)
