"""From a spec to work: points, rows (point x scheme), trainings and tasks (row x episodes).

A *point* is one combination of axis values of one block (named cell): its scenario file with
the block's overrides, the point's axis values and the command line's overrides applied and
validated, so every bad key or value is found here, before anything runs. A *row* of the
results table is a (point, scheme); a *task* is one batch of consecutive episodes of a row
(``task_episodes`` at a time), the unit that Dask places on a worker. Episode i of a row is a
function of (scenario, seed, i) only, so the table does not depend on how tasks are placed.

A learned policy is one *training* (a [`cosim.tuning`][cosim.tuning] study) per training
configuration: once for ``train: {...}``, once per point that uses it for ``train: cell``; the tasks
of rows that use it wait for it.

[`make_plan`][cosim.sweep.plan.make_plan] resolves every point (about 1 ms each);
[`cosim.sweep.size.count_plan`][cosim.sweep.size.count_plan] counts the same plan from the spec's
axes alone, so a command can announce (and refuse) a huge plan before building it. The plan's
identity ([`cosim.sweep.identity`][cosim.sweep.identity]) is the model the engine sees at each
point, not the text of the files it came from.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

from cosim.scenario import Scenario, ScenarioError, read_yaml, scenario_from_dict
from cosim.sweep.spec import Block, Override, PolicyEntry, SweepSpec

if TYPE_CHECKING:
    from cosim.sweep.identity import Identity


@dataclass(frozen=True)
class Point:
    """One grid point: where it comes from, its axis values and its resolved scenario."""

    index: int
    cell: str | None
    scenario_file: str
    coords: dict[str, Any]
    scenario: Scenario


@dataclass(frozen=True)
class Training:
    """One study learning a policy (``PolicyEntry.ranges``) on ``scenario`` (see
    [`cosim.tuning`][cosim.tuning])."""

    key: str
    policy: PolicyEntry
    scenario: Scenario
    train_seed: int


@dataclass(frozen=True)
class Row:
    """One row of the results table: a scheme at a point; ``training`` is the key of the
    training whose (k, eta0) it uses (a learned policy), else ``None``."""

    point: int
    scheme: str
    training: str | None


@dataclass(frozen=True)
class Task:
    """Episodes ``first .. first + n - 1`` of one row."""

    key: str
    point: int
    scheme: str
    first: int
    n: int
    training: str | None


@dataclass(frozen=True)
class Plan:
    """Everything a sweep computes, in table order. Its [`identity`][cosim.sweep.identity] (and
    [`sha`][cosim.sweep.plan.Plan.sha]) is the resolved model of every point and training
    ([`cosim.sweep.identity`][cosim.sweep.identity])."""

    spec: SweepSpec
    points: tuple[Point, ...]
    rows: tuple[Row, ...]
    trainings: dict[str, Training]
    tasks: tuple[Task, ...]
    axis_columns: tuple[str, ...]

    @cached_property
    def identity(self) -> Identity:
        from cosim.sweep.identity import plan_identity

        return plan_identity(self)

    @property
    def sha(self) -> str:
        """The SHA-256 of [`identity`][cosim.sweep.identity]: what the store of this plan
        remembers."""
        return self.identity.sha

    def legacy_sha(self) -> str:
        """The SHA-256 that stores made before the model identity remember."""
        from cosim.sweep.identity import legacy_sha

        return legacy_sha(self)


def _spec_error(spec: SweepSpec, exc: ScenarioError, overrides: list[Override],
                where: str) -> ScenarioError:
    """Name the spec key behind a scenario validation failure."""
    for o in reversed(overrides):
        if exc.key == o.key or exc.key.startswith(o.key + ".") or o.key.startswith(exc.key + "."):
            return ScenarioError(spec.path, o.origin, f"{exc.message} ({where})")
    if exc.key in ("<file>",) or exc.key.startswith("line "):
        return ScenarioError(spec.path, "scenario", str(exc))
    return ScenarioError(spec.path, "scenario", f"{where}: {exc.key}: {exc.message}")


class _Files:
    """Scenario files read once each."""

    def __init__(self, spec: SweepSpec) -> None:
        self.spec = spec
        self.data: dict[str, Any] = {}

    def raw(self, given: str) -> Any:
        """The YAML data of the scenario file ``given`` (read once)."""
        if given not in self.data:
            try:  # the scenario reader's limits and messages
                self.data[given] = read_yaml(self.spec.scenario_path(given))
            except ScenarioError as exc:
                raise ScenarioError(self.spec.path, "scenario",
                                    f"{given}: {exc.key}: {exc.message}") from None
        return self.data[given]

    def build(self, given: str, overrides: list[Override], where: str) -> Scenario:
        spec = self.spec
        data = self.raw(given)
        texts = [o.text() for o in overrides] + list(spec.extra)
        all_over = overrides + [Override(t.split("=", 1)[0].strip(), None, "--set " + t)
                                for t in spec.extra]
        try:
            return scenario_from_dict(data, source=str(given), overrides=texts)
        except ScenarioError as exc:
            raise _spec_error(spec, exc, all_over, where) from None


def _policy_overrides(p: PolicyEntry, base: Scenario, origin: str) -> list[Override]:
    """The scheme entry of a fixed policy: its base scheme with the policy's values."""
    assert p.policy is not None
    spec = p.policy.apply(base.scheme(p.scheme))
    return [Override(f"schemes.{p.name}.kind", spec.kind, origin)] + [
        Override(f"schemes.{p.name}.{k}", v, origin) for k, v in spec.params.items()]


def _check_base(spec: SweepSpec, p: PolicyEntry, sc: Scenario) -> None:
    key = f"policies.{p.name}.scheme"
    try:
        base = sc.scheme(p.scheme)
    except ScenarioError as exc:
        raise ScenarioError(spec.path, key, exc.message) from None
    if base.kind != p.kind:
        raise ScenarioError(spec.path, key,
                            f"{p.scheme!r} is a {base.kind} scheme, not {p.kind}")
    if p.name in {s.name for s in sc.schemes}:
        raise ScenarioError(spec.path, f"policies.{p.name}",
                            f"the scenario already has a scheme {p.name!r}; rename the policy")


def _label(block: Block, given: str, coords: dict[str, Any]) -> str:
    parts = ([f"cell {block.name}"] if block.name else []) + [given]
    parts += [f"{k}={v}" for k, v in coords.items() if k not in ("cell", "scenario")]
    return ", ".join(parts)


def _training(spec: SweepSpec, p: PolicyEntry, sc: Scenario, key: str) -> Training:
    from cosim.tuning import training_seed

    seed = training_seed(sc) if p.train_seed is None else p.train_seed
    if seed == sc.seed:
        raise ScenarioError(spec.path, f"policies.{p.name}.train_seed", f"{seed} is the "
                            "evaluation seed of its training scenario; training must use other "
                            "deployments")
    return Training(key, p, sc, seed)


def _point(spec: SweepSpec, files: _Files, b: Block, given: str, columns: list[str],
           pkey: tuple[tuple[int, int], ...], fixed: list[PolicyEntry], index: int) -> Point:
    """The point of block ``b`` at the values ``pkey`` ((axis, value index) pairs) of its
    active axes, with the scheme entries of the block's fixed policies added."""
    coords: dict[str, Any] = {}
    if "scenario" in columns:
        coords["scenario"] = given
    if b.name:
        coords["cell"] = b.name
    over = list(b.overrides)
    for a, i in pkey:
        ax = b.axes[a]
        for k, v in zip(ax.keys, ax.values[i], strict=True):
            coords[k] = v
            origin = f"{ax.origin}.{k}" if len(ax.keys) > 1 else ax.origin
            over.append(Override(k, v, origin))
    where = _label(b, given, coords)
    sc = files.build(given, over, where)
    if fixed:
        for p in fixed:
            _check_base(spec, p, sc)
        extra = [o for p in fixed for o in _policy_overrides(p, sc, f"policies.{p.name}")]
        sc = files.build(given, over + extra, where)
    return Point(index, b.name, given, coords, sc)


def make_plan(spec: SweepSpec) -> Plan:
    """Expand and validate every point, row, training and task of ``spec``."""
    files = _Files(spec)
    points: list[Point] = []
    rows: list[Row] = []
    trainings: dict[str, Training] = {}
    columns: list[str] = []
    if any(len(b.scenarios) > 1 for b in spec.blocks) or len(
            {s for b in spec.blocks for s in b.scenarios}) > 1:
        columns.append("scenario")
    if any(b.name for b in spec.blocks):
        columns.append("cell")
    for b in spec.blocks:
        for ax in b.axes:
            columns += [k for k in ax.keys if k not in columns]
    for b in spec.blocks:
        sch_key = f"cells.{b.name}.schemes" if b.name else "schemes"
        fixed = [spec.policies[n] for n in b.schemes
                 if n in spec.policies and not spec.policies[n].learned]
        for given in b.scenarios:
            made: dict[tuple[Any, ...], int] = {}  # (active axes, their values) -> point index
            seen_rows: set[tuple[int, str]] = set()
            for combo in itertools.product(*[range(len(ax.values)) for ax in b.axes]):
                for name in b.schemes:
                    # the axes of this scheme (an axis with a scheme list skips the others)
                    active = tuple(a for a, ax in enumerate(b.axes)
                                   if ax.schemes is None or name in ax.schemes)
                    pkey = tuple((a, combo[a]) for a in active)
                    if pkey not in made:
                        made[pkey] = len(points)
                        points.append(_point(spec, files, b, given, columns, pkey, fixed,
                                             len(points)))
                    index = made[pkey]
                    if (index, name) in seen_rows:
                        continue
                    seen_rows.add((index, name))
                    point = points[index]
                    sc, where = point.scenario, _label(b, given, point.coords)
                    p = spec.policies.get(name)
                    if p is None:
                        try:
                            sc.scheme(name)
                        except ScenarioError as exc:
                            pols = f"; policies: {', '.join(spec.policies)}" if \
                                spec.policies else ""
                            raise ScenarioError(spec.path, sch_key,
                                                f"{exc.message[:-1]}{pols}) at {where}") from None
                    elif p.learned:  # (fixed policies were checked when the point was made)
                        _check_base(spec, p, sc)
                    tkey = None
                    if p is not None and p.learned:
                        if p.train_at == "cell":
                            tkey = f"{p.name}@p{index}"
                            if tkey not in trainings:
                                trainings[tkey] = _training(spec, p, sc, tkey)
                        else:
                            tkey = p.name
                            if tkey not in trainings:
                                tsc = files.build(
                                    p.train_scenario or spec.scenarios[0],
                                    list(spec.top_overrides) + list(p.train_overrides),
                                    f"training of policy {p.name}")
                                _check_base(spec, p, tsc)
                                trainings[tkey] = _training(spec, p, tsc, tkey)
                    rows.append(Row(index, name, tkey))
    tasks = []
    for r in rows:
        sc = points[r.point].scenario
        for first in range(0, sc.episodes, spec.task_episodes):
            n = min(spec.task_episodes, sc.episodes - first)
            tasks.append(Task(f"p{r.point}/{r.scheme}/{first}", r.point, r.scheme, first, n,
                              r.training))
    return Plan(spec, tuple(points), tuple(rows), trainings, tuple(tasks), tuple(columns))
