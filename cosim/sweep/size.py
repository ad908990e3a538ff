"""A sweep's size counted from its spec's axes, before any point is resolved.

[`make_plan`][cosim.sweep.plan.make_plan] resolves and validates every point (about a millisecond
each: a 10^6-point grid takes many minutes), so ``cosim sweep`` first counts the plan from the
spec alone: points, rows and trainings from the axes' lengths and their scheme lists, tasks,
episodes and plant-steps from the three values that set them (``episodes``,
``horizon_steps``, ``deployment.subnetworks``), read from each scenario file once and followed
through the overrides in the order the plan applies them (block, axes, command line). The sums
factorise over the axes (each key is on at most one axis of a block), so counting costs the
total length of the axes, not their product. A plan too big to run is then refused at once.

The counts equal the plan's (``tests/test_sweep_size.py`` checks them on every committed spec).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from cosim.scenario import Deployment, ScenarioError, parse_override
from cosim.sweep.plan import _Files
from cosim.sweep.spec import Axis, Block, Override, SweepSpec

_PATHS: tuple[tuple[str, ...], ...] = (
    ("episodes",), ("horizon_steps",), ("deployment", "subnetworks"))
_DEFAULTS: dict[tuple[str, ...], Any] = {("deployment", "subnetworks"): Deployment.subnetworks}


@dataclass(frozen=True)
class PlanSize:
    """How much a sweep computes: grid points, rows (point x scheme), tasks (episode
    batches), episodes, plant-steps (episodes x horizon_steps x subnetworks) and trainings."""

    points: int
    schemes: int
    rows: int
    tasks: int
    episodes: int
    plant_steps: int
    trainings: int

    def line(self, name: str) -> str:
        """``NAME: 4 points x 2 schemes = 8 rows, 16 tasks (24 episodes, 1.2e+04
        plant-steps)[, 1 training]``."""
        tr = (f", {self.trainings} training{'s' if self.trainings != 1 else ''}"
              if self.trainings else "")
        return (f"{name}: {self.points} points, {self.schemes} schemes, {self.rows} rows, "
                f"{self.tasks} tasks ({self.episodes} episodes, {self.plant_steps:.3g} "
                f"plant-steps){tr}")


class _Unsized(Exception):
    """A value that sets the size is not a whole number >= 1 at these overrides."""

    def __init__(self, overrides: list[Override]) -> None:
        self.overrides = overrides


def _related(key: str, path: tuple[str, ...]) -> bool:
    parts = tuple(key.split("."))
    n = min(len(parts), len(path))
    return parts[:n] == path[:n]


def _value(data: Any, overrides: Iterable[tuple[str, Any]], path: tuple[str, ...]) -> Any:
    """The value at ``path`` of the file's ``data`` after ``overrides`` (key, value), applied
    in order as the scenario loader does (a key above ``path`` replaces its section)."""
    node: Any = data
    for part in path:
        node = node.get(part) if isinstance(node, dict) else None
    value = _DEFAULTS.get(path) if node is None else node
    for key, v in overrides:
        parts = tuple(key.split("."))
        if parts == path:
            value = v
        elif path[:len(parts)] == parts:  # a whole section: its value, or the default
            sub: Any = v
            for part in path[len(parts):]:
                sub = sub.get(part) if isinstance(sub, dict) else None
            value = _DEFAULTS.get(path) if sub is None else sub
    return value


def _whole(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 1


class _Counter:
    """Counts one block at one scenario file."""

    def __init__(self, spec: SweepSpec, data: Any, block: Block) -> None:
        self.spec, self.data, self.block = spec, data, block
        self.extra = [parse_override(t) for t in spec.extra]

    def _at(self, choices: Sequence[tuple[int, int]]) -> tuple[int, int, int]:
        """(episodes, horizon_steps, subnetworks) with the axes ``choices`` (axis, value)."""
        over = list(self.block.overrides)
        for a, i in sorted(choices):
            ax = self.block.axes[a]
            over += [Override(k, v, ax.origin) for k, v in zip(ax.keys, ax.values[i],
                                                               strict=True)]
        pairs = [(o.key, o.value) for o in over] + self.extra
        values = tuple(_value(self.data, pairs, p) for p in _PATHS)
        if not all(_whole(v) for v in values):
            raise _Unsized(over)
        return values

    def sums(self, active: tuple[int, ...]) -> tuple[int, int, int]:
        """(tasks, episodes, plant-steps) summed over the rows of one scheme whose active
        axes are ``active``."""
        axes = self.block.axes
        te = self.spec.task_episodes
        on = {p: [a for a in active if any(_related(k, p) for k in axes[a].keys)]
              for p in _PATHS}
        if any(len(a) > 1 for a in on.values()):  # a section and its key on two axes
            return self._enumerate(active, sorted({a for x in on.values() for a in x}))
        involved = sorted({a for x in on.values() for a in x})
        rest = math.prod(len(axes[a].values) for a in active if a not in involved)
        base = self._at([])
        per_axis = {a: [self._at([(a, i)]) for i in range(len(axes[a].values))]
                    for a in involved}
        e_axis = on[_PATHS[0]][0] if on[_PATHS[0]] else None
        others = math.prod(len(axes[a].values) for a in involved if a != e_axis)
        eps = [v[0] for v in per_axis[e_axis]] if e_axis is not None else [base[0]]
        tasks = sum(-(-e // te) for e in eps) * others * rest
        episodes = sum(eps) * others * rest
        steps = rest
        for j, p in enumerate(_PATHS):
            if not on[p]:
                steps *= base[j]
        for a in involved:
            idx = [j for j, p in enumerate(_PATHS) if on[p] == [a]]
            steps *= sum(math.prod(v[j] for j in idx) for v in per_axis[a])
        return tasks, episodes, steps

    def _enumerate(self, active: tuple[int, ...], involved: list[int]) -> tuple[int, int, int]:
        axes = self.block.axes
        rest = math.prod(len(axes[a].values) for a in active if a not in involved)
        tasks = episodes = steps = 0
        for combo in itertools.product(*[range(len(axes[a].values)) for a in involved]):
            e, h, n = self._at(list(zip(involved, combo, strict=True)))
            tasks += -(-e // self.spec.task_episodes)
            episodes += e
            steps += e * h * n
        return tasks * rest, episodes * rest, steps * rest


def _active(block: Block, scheme: str) -> tuple[int, ...]:
    return tuple(a for a, ax in enumerate(block.axes)
                 if ax.schemes is None or scheme in ax.schemes)


def _length(axes: tuple[Axis, ...], active: tuple[int, ...]) -> int:
    return math.prod(len(axes[a].values) for a in active)


def count_plan(spec: SweepSpec) -> PlanSize:
    """The size of ``make_plan(spec)`` without resolving a point (see the module docstring).
    Reads each scenario file once; a size-setting value that is not a whole number >= 1 is
    reported as the plan would report it ([`ScenarioError`][cosim.scenario.ScenarioError])."""
    files = _Files(spec)
    points = rows = tasks = episodes = steps = trainings = 0
    schemes: set[str] = set()
    spec_trained: set[str] = set()
    for b in spec.blocks:
        for given in b.scenarios:
            counter = _Counter(spec, files.raw(given), b)
            sets = {name: _active(b, name) for name in b.schemes}
            points += sum(_length(b.axes, s) for s in set(sets.values()))
            cache: dict[tuple[int, ...], tuple[int, int, int]] = {}
            for name, active in sets.items():
                schemes.add(name)
                n = _length(b.axes, active)
                rows += n
                p = spec.policies.get(name)
                if p is not None and p.learned:
                    if p.train_at == "cell":
                        trainings += n
                    else:
                        spec_trained.add(p.name)
                if active not in cache:
                    try:
                        cache[active] = counter.sums(active)
                    except _Unsized as exc:
                        where = ", ".join(x for x in ([f"cell {b.name}"] if b.name else [])
                                          + [given])
                        files.build(given, exc.overrides, where)  # raises the plan's error
                        raise ScenarioError(spec.path, "episodes", "episodes, horizon_steps "
                                            "and deployment.subnetworks must be whole "
                                            f"numbers >= 1 ({where})") from None
                t, e, s = cache[active]
                tasks, episodes, steps = tasks + t, episodes + e, steps + s
    return PlanSize(points, len(schemes), rows, tasks, episodes, steps,
                    trainings + len(spec_trained))
