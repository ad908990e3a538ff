"""Reading and checking a sweep spec (YAML) into a [`SweepSpec`][cosim.sweep.spec.SweepSpec].

The format (every key but ``scenario`` and ``schemes`` is optional)::

    name: load-halving              # default: the spec file's name without .yaml
    scenario: scenarios/n30.yaml    # or a list of files: then `scenario` is an axis
    schemes: [fixed, cica]          # scheme names of the scenario, or of `policies`
    episodes: 60                    # = set {episodes: 60}; default: the scenario's
    seed: 7                         # = set {seed: 7}; default: the scenario's
    task_episodes: 25               # episodes per Dask task (default 25)
    set: {horizon_steps: 300}       # --set overrides applied to every point
    grid:                           # cartesian product of --set values
      deployment.subnetworks: [8, 16]
      traffic.packet_bytes: [64, 128]
      schemes.cica.k: {values: [0.06, 0.12], schemes: [cica]}  # an axis of some schemes only
    zip:                            # axes that vary together (equal-length lists)
      - {traffic.period_ms: [1, 2], episodes: [40, 20]}     # (may hold schemes: [...] too)
    cells:                          # named cells: each adds its own set/grid/zip/schemes
      default: {}                   # to the top-level ones (which every cell inherits)
      small_packets: {set: {traffic.packet_bytes: 64}, schemes: [cica]}
    policies:                       # typed policies (CICA: k, eta0), used as scheme names
      paper: {k: 0.12, eta0: 56}    # fixed: every parameter of the policy
      learned: {train: {set: {deployment.subnetworks: 30}}, trials: 200, episodes: 20,
                k_range: [0, 1]}    # learned: <parameter>_range narrows its search interval
      relearned: {train: cell, trials: 30, episodes: 10}   # learned at each point it is used

A policy's kind is that of its ``scheme`` (default ``cica``): given as ``kind`` or read from
the parameter names ([`cosim.policy.POLICIES`][cosim.policy.POLICIES]), so a policy of any number of
parameters fits the same format.

Every override key and value goes through the scenario validator (as ``--set`` does). Errors
raise [`ScenarioError`][cosim.scenario.ScenarioError] naming the spec file and the spec key, so the
CLI prints ``cosim: error: SPEC: key: what is wrong`` and exits with code 2.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cosim.scenario import ScenarioError
from cosim.schema import FieldError, check
from cosim.yamlfile import read_yaml

if TYPE_CHECKING:  # (cosim.schemes loads numba: only a spec with policies needs it)
    from cosim.policy import Policy

DEFAULT_TASK_EPISODES = 25
"""Episodes per task unless the spec says ``task_episodes``: small enough that one big cell
spreads over the workers, big enough that a task's overhead (pickling, store) is negligible."""

SMOKE_SET = ("horizon_steps=50", "episodes=2")
"""What ``--smoke`` appends to every point: a run of seconds that exercises the whole spec."""

_TOP_KEYS = ("name", "scenario", "schemes", "episodes", "seed", "task_episodes", "set", "grid",
             "zip", "cells", "policies")
_CELL_KEYS = ("scenario", "schemes", "episodes", "seed", "set", "grid", "zip")
_FIXED_POLICY_KEYS = ("scheme", "kind")  # and the policy's parameters, e.g. k, eta0
_LEARNED_POLICY_KEYS = ("scheme", "kind", "train", "trials", "episodes", "startup_trials",
                        "ei_candidates", "train_seed", "sampler_seed")  # and <name>_range


def yaml_value(v: Any) -> str:
    """``v`` as the text of a ``--set key=value`` that reads back as ``v`` (YAML 1.1: a float
    like ``1e-05`` needs a ``.0`` in its mantissa, strings are quoted)."""
    if isinstance(v, bool) or v is None:
        return json.dumps(v)
    if isinstance(v, float):
        if math.isinf(v):
            return ".inf" if v > 0 else "-.inf"
        s = repr(v)
        if "e" in s and "." not in s.split("e")[0]:
            mantissa, exp = s.split("e")
            s = f"{mantissa}.0e{exp}"
        return s
    if isinstance(v, int | str):
        return json.dumps(v)
    if isinstance(v, Sequence):
        return "[" + ", ".join(yaml_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{json.dumps(str(k))}: {yaml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {v!r} as an override")


@dataclass(frozen=True)
class Override:
    """One ``key=value`` override and where in the spec it comes from (for error messages)."""

    key: str
    value: Any
    origin: str

    def text(self) -> str:
        return f"{self.key}={yaml_value(self.value)}"


@dataclass(frozen=True)
class Axis:
    """One axis of a block: a grid key (one key), a zip group (several keys varying together)
    or the list of scenario files (key ``scenario``); ``values[i]`` holds one value per key."""

    keys: tuple[str, ...]
    values: tuple[tuple[Any, ...], ...]
    origin: str
    schemes: tuple[str, ...] | None = None
    """The schemes this axis applies to (``None``: all); the others run once, without it."""


@dataclass(frozen=True)
class Block:
    """The points of one named cell (or of the whole spec when it has none): the cartesian
    product of its axes, each with its scenario file, overrides and schemes."""

    name: str | None
    scenarios: tuple[str, ...]
    schemes: tuple[str, ...]
    overrides: tuple[Override, ...]
    axes: tuple[Axis, ...]


@dataclass(frozen=True)
class PolicyEntry:
    """A named policy of the sweep, used as a scheme name: the scheme ``scheme`` of the
    scenario (of kind ``kind``) with its tunable parameters either fixed (``policy``, a typed
    policy such as [`CicaPolicy`][cosim.schemes.cica.CicaPolicy]) or learned with
    [`cosim.tuning`][cosim.tuning] over the search ``ranges`` (name -> (low, high), every parameter
    of the kind's policy) on a training configuration (``train_at`` ``"spec"``: the spec's first
    scenario with the top-level ``set`` and ``train_overrides``; ``"cell"``: each point where it is
    used)."""

    name: str
    scheme: str = "cica"
    kind: str = "cica"
    policy: Policy | None = None
    train_at: str | None = None
    train_scenario: str | None = None
    train_overrides: tuple[Override, ...] = ()
    trials: int = 200
    episodes: int = 20
    startup_trials: int = 10
    ei_candidates: int = 24
    ranges: dict[str, tuple[float, float]] = field(default_factory=dict)
    train_seed: int | None = None
    sampler_seed: int = 1

    @property
    def learned(self) -> bool:
        return self.train_at is not None

    @property
    def policy_type(self) -> type[Policy]:
        """The typed policy of ``kind`` ([`cosim.policy.policy_type`][cosim.policy.policy_type]: a
        built-in's or a plugin scheme's ``POLICY``)."""
        return _type_of(self.kind)


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep spec. ``resolved`` is its normal form (defaults filled in), written
    to ``DIR/spec.yaml``; ``extra`` are the command line's overrides (``--set``, ``--smoke``)
    applied last to every point and training configuration."""

    path: str
    name: str
    blocks: tuple[Block, ...]
    policies: dict[str, PolicyEntry]
    top_overrides: tuple[Override, ...]
    scenarios: tuple[str, ...]
    task_episodes: int
    resolved: dict[str, Any]
    extra: tuple[str, ...] = ()
    smoke: bool = False
    base_dir: Path = field(default_factory=Path.cwd)

    def scenario_path(self, given: str) -> Path:
        """A scenario file of the spec: as given if it exists (relative to the working
        directory), else relative to the spec file's folder or its parent."""
        p = Path(given)
        if p.is_absolute() or p.exists():
            return p
        for root in (self.base_dir, self.base_dir.parent):
            if (root / p).exists():
                return root / p
        return p


def _mapping(v: Any, key: str) -> Mapping[str, Any]:
    v = {} if v is None else v
    check(isinstance(v, Mapping), key, "must be a mapping")
    for k in v:
        check(isinstance(k, str) and k.strip() != "" and all(k.split(".")), f"{key}.{k}",
               "keys are dotted scenario keys such as traffic.packet_bytes")
    return v


def _int(v: Any, key: str, low: int) -> int:
    check(isinstance(v, int) and not isinstance(v, bool), key, f"must be a whole number, "
           f"not {v!r}")
    check(v >= low, key, f"must be >= {low}, not {v}")
    return int(v)


def _names(v: Any, key: str) -> tuple[str, ...]:
    if isinstance(v, str):
        v = [s.strip() for s in v.split(",")]
    check(isinstance(v, list) and len(v) > 0, key, "must be a non-empty list of names")
    for i, s in enumerate(v):
        check(isinstance(s, str) and s != "", f"{key}[{i}]", f"must be a name, not {s!r}")
    check(len(set(v)) == len(v), key, "names must not repeat")
    return tuple(v)


def _scenarios(v: Any, key: str) -> tuple[str, ...]:
    v = [v] if isinstance(v, str) else v
    check(isinstance(v, list) and len(v) > 0 and all(isinstance(s, str) and s for s in v), key,
           "must be a scenario file or a non-empty list of them")
    check(len(set(v)) == len(v), key, "files must not repeat")
    return tuple(v)


def _overrides(v: Any, key: str) -> list[Override]:
    return [Override(k, x, f"{key}.{k}") for k, x in _mapping(v, key).items()]


def _grid(v: Any, key: str) -> list[Axis]:
    check(isinstance(v, Mapping), key, "must be a mapping of scenario keys to lists of values")
    check(len(v) > 0, key, "empty grid: give at least one key with a list of values")
    axes = []
    for k, values in _mapping(v, key).items():
        schemes = None
        if isinstance(values, Mapping):  # long form: {values: [...], schemes: [...]}
            for kk in values:
                check(kk in ("values", "schemes"), f"{key}.{k}.{kk}",
                       "unknown key (known: values, schemes)")
            check("values" in values, f"{key}.{k}.values", "is required")
            if "schemes" in values:
                schemes = _names(values["schemes"], f"{key}.{k}.schemes")
            values = values["values"]
        check(isinstance(values, list), f"{key}.{k}", "must be a list of values")
        check(len(values) > 0, f"{key}.{k}", "empty list: give at least one value")
        check(len({json.dumps(x, sort_keys=True) for x in values}) == len(values), f"{key}.{k}",
               "values must not repeat")
        axes.append(Axis((k,), tuple((x,) for x in values), f"{key}.{k}", schemes))
    return axes


def _zip(v: Any, key: str) -> list[Axis]:
    groups = [v] if isinstance(v, Mapping) else v
    check(isinstance(groups, list) and len(groups) > 0, key,
           "must be a mapping of keys to equal-length lists, or a list of such mappings")
    axes = []
    for i, g in enumerate(groups):
        gk = f"{key}[{i}]" if not isinstance(v, Mapping) else key
        check(isinstance(g, Mapping) and len(g) > 0, gk,
               "must be a non-empty mapping of keys to equal-length lists")
        g = dict(g)
        schemes = _names(g.pop("schemes"), f"{gk}.schemes") if "schemes" in g else None
        check(len(g) > 0, gk, "must be a non-empty mapping of keys to equal-length lists")
        g = _mapping(g, gk)
        lengths = set()
        for k, values in g.items():
            check(isinstance(values, list) and len(values) > 0, f"{gk}.{k}",
                   "must be a non-empty list of values")
            lengths.add(len(values))
        check(len(lengths) == 1, gk, f"lists of a zip group must have equal lengths, not "
               f"{sorted(lengths)}")
        n = lengths.pop()
        keys = tuple(g)
        axes.append(Axis(keys, tuple(tuple(g[k][j] for k in keys) for j in range(n)), gk,
                         schemes))
    return axes


def _top_like(data: Mapping[str, Any], key: str) -> tuple[list[Override], list[Axis]]:
    """Overrides (episodes, seed, set) and axes (grid, zip) of the top level or of a cell."""
    pre = f"{key}." if key else ""
    over = []
    for k in ("episodes", "seed"):
        if k in data:
            over.append(Override(k, _int(data[k], f"{pre}{k}", 1 if k == "episodes" else 0),
                                 f"{pre}{k}"))
    over += _overrides(data.get("set"), f"{pre}set")
    axes = []
    if "grid" in data:
        axes += _grid(data["grid"], f"{pre}grid")
    if "zip" in data:
        axes += _zip(data["zip"], f"{pre}zip")
    return over, axes


def _range(v: Any, key: str, space: tuple[float, float]) -> tuple[float, float]:
    if v is None:  # the declared space, written as the paper gives it ([0, 1], not [0.0, 1.0])
        lo, hi = (int(x) if float(x).is_integer() else float(x) for x in space)
        return lo, hi
    ok = (isinstance(v, list) and len(v) == 2
          and all(isinstance(x, int | float) and not isinstance(x, bool) for x in v))
    check(ok and math.isfinite(v[0]) and math.isfinite(v[1]) and space[0] <= v[0] < v[1], key,
           f"must be [low, high] with {space[0]:g} <= low < high")
    return float(v[0]), float(v[1])


def _policy_types() -> dict[str, type[Policy]]:
    import cosim.schemes  # registers every scheme's policy type

    return cosim.schemes.POLICIES


def _type_of(kind: str) -> type[Policy]:
    """The policy type of a scheme kind, built-in or plugin."""
    from cosim.policy import policy_type

    return _policy_types().get(kind) or policy_type(kind)


def _plugin_policy(kind: str) -> bool:
    """Whether ``kind`` is a plugin scheme (entry point or import path) with a ``POLICY``."""
    from cosim.policy import policy_type

    try:
        policy_type(kind)
    except ValueError:
        return False
    return True


def _kind(v: Mapping[str, Any], key: str, names: list[str]) -> str:
    """The policy kind of an entry: ``kind`` if given, else the one whose parameters include
    ``names`` (CICA first: the default scheme is ``cica``)."""
    types = _policy_types()
    if "kind" in v:
        kind = v["kind"]
        check(isinstance(kind, str) and (kind in types or _plugin_policy(kind)), f"{key}.kind",
               f"must be a scheme kind with a tunable policy ({', '.join(sorted(types))}, or "
               "a plugin scheme whose class names a POLICY)")
        return kind
    fits = [k for k, t in types.items() if set(names) <= set(t.names())]
    if not fits:
        for n in names:
            check(any(n in t.names() for t in types.values()), f"{key}.{n}",
                   "unknown key (known: scheme, kind, the parameters of a policy such as "
                   f"{', '.join(types['cica'].names())}; or train: ... for a learned policy)")
        check(False, key, f"{', '.join(names)} are not the parameters of one policy; give kind")
    return "cica" if "cica" in fits else fits[0]


def _policy(name: str, v: Any, key: str) -> PolicyEntry:
    from cosim.tuning import paper_training

    check(isinstance(name, str) and name.replace("_", "").isalnum(), key,
           "policy names are letters, digits and underscores")
    check(isinstance(v, Mapping), key, "must be a mapping: {k, eta0} or {train, trials, ...}")
    scheme = v.get("scheme", "cica")
    check(isinstance(scheme, str) and scheme != "", f"{key}.scheme",
           "must be the name of the scenario's scheme whose policy this is")
    if "train" not in v:
        kind = _kind(v, key, [k for k in v if k not in _FIXED_POLICY_KEYS])
        ptype = _type_of(kind)
        known = (*_FIXED_POLICY_KEYS, *ptype.names())
        for k in v:
            check(k in known, f"{key}.{k}", "unknown key (known: "
                   f"{', '.join(known)}; or give train: ... for a learned policy)")
        vals = {}
        for prm in ptype.PARAMS:
            x = v.get(prm.name)
            check(isinstance(x, int | float) and not isinstance(x, bool), f"{key}.{prm.name}",
                   f"must be a number, not {x!r}" if prm.name in v else
                   "is required (or give train:)")
            check(math.isfinite(x) and prm.valid(float(x)), f"{key}.{prm.name}", prm.why)
            vals[prm.name] = float(x)
        return PolicyEntry(name, scheme, kind, policy=ptype.of(vals))
    ranged = [k[:-len("_range")] for k in v if isinstance(k, str) and k.endswith("_range")]
    kind = _kind({k: x for k, x in v.items() if k == "kind"}, key, ranged)
    ptype = _type_of(kind)
    known = (*_LEARNED_POLICY_KEYS, *(f"{n}_range" for n in ptype.names()))
    for k in v:
        check(k in known, f"{key}.{k}", f"unknown key (known: {', '.join(known)})")
    paper = paper_training()
    train = v["train"]
    over: tuple[Override, ...]
    if train == "cell":
        at, scen, over = "cell", None, ()
    else:
        check(isinstance(train, Mapping), f"{key}.train",
               "must be `cell` (learn at each point) or a mapping {scenario, set}")
        for k in train:
            check(k in ("scenario", "set"), f"{key}.train.{k}",
                   "unknown key (known: scenario, set)")
        scen = train.get("scenario")
        check(scen is None or (isinstance(scen, str) and scen != ""), f"{key}.train.scenario",
               "must be a scenario file")
        at, over = "spec", tuple(_overrides(train.get("set"), f"{key}.train.set"))
    seed = v.get("train_seed")
    return PolicyEntry(
        name, scheme, kind, train_at=at, train_scenario=scen, train_overrides=over,
        trials=_int(v.get("trials", paper["trials"]), f"{key}.trials", 1),
        episodes=_int(v.get("episodes", paper["episodes_per_trial"]), f"{key}.episodes", 1),
        startup_trials=_int(v.get("startup_trials", paper["startup_trials"]),
                            f"{key}.startup_trials", 0),
        ei_candidates=_int(v.get("ei_candidates", paper["ei_candidates"]),
                           f"{key}.ei_candidates", 1),
        ranges={n: _range(v.get(f"{n}_range"), f"{key}.{n}_range", space)
                for n, space in ptype.space().items()},
        train_seed=None if seed is None else _int(seed, f"{key}.train_seed", 0),
        sampler_seed=_int(v.get("sampler_seed", 1), f"{key}.sampler_seed", 0),
    )


def _smoke_policy(p: PolicyEntry) -> PolicyEntry:
    if not p.learned:
        return p
    from dataclasses import replace

    return replace(p, trials=min(p.trials, 2), startup_trials=min(p.startup_trials, 2),
                   episodes=1)


def spec_from_dict(data: Any, path: str = "<spec>", extra: Sequence[str] = (),
                   smoke: bool = False) -> SweepSpec:
    """Validate a sweep spec read from YAML. ``extra`` are ``key=value`` overrides appended to
    every point and training configuration (the command line's ``--set``); ``smoke`` appends
    [`SMOKE_SET`][cosim.sweep.spec.SMOKE_SET] and cuts learned policies to 2 trials of 1 episode."""
    try:
        check(isinstance(data, Mapping), "<top>", "the file must hold a mapping")
        for k in data:
            check(k in _TOP_KEYS, str(k), f"unknown key (known: {', '.join(_TOP_KEYS)})")
        check("scenario" in data, "scenario", "is required")
        check("schemes" in data or "cells" in data, "schemes", "is required")
        name = data.get("name", Path(path).stem)
        check(isinstance(name, str) and name.replace("_", "").replace("-", "").isalnum(),
               "name", "must be letters, digits, - and _")
        scenarios = _scenarios(data["scenario"], "scenario")
        schemes = _names(data["schemes"], "schemes") if "schemes" in data else None
        task_eps = _int(data.get("task_episodes", DEFAULT_TASK_EPISODES), "task_episodes", 1)
        top_over, top_axes = _top_like(data, "")
        cells_data = data.get("cells")
        blocks = []
        if cells_data is None:
            blocks.append(Block(None, scenarios, schemes or (), tuple(top_over), tuple(top_axes)))
        else:
            check(isinstance(cells_data, Mapping) and len(cells_data) > 0, "cells",
                   "must be a non-empty mapping of cell name to {set, grid, zip, schemes}")
            for cname, cell in cells_data.items():
                ck = f"cells.{cname}"
                check(isinstance(cname, str) and cname.replace("_", "").replace("-", "")
                       .isalnum(), ck, "cell names are letters, digits, - and _")
                cell = {} if cell is None else cell
                check(isinstance(cell, Mapping), ck, "must be a mapping")
                for k in cell:
                    check(k in _CELL_KEYS, f"{ck}.{k}",
                           f"unknown key (known: {', '.join(_CELL_KEYS)})")
                c_over, c_axes = _top_like(cell, ck)
                c_scen = (_scenarios(cell["scenario"], f"{ck}.scenario") if "scenario" in cell
                          else scenarios)
                c_schemes = _names(cell["schemes"], f"{ck}.schemes") if "schemes" in cell \
                    else schemes
                check(c_schemes is not None, f"{ck}.schemes",
                       "is required (no top-level schemes to inherit)")
                blocks.append(Block(cname, c_scen, c_schemes or (), tuple(top_over + c_over),
                                    tuple(top_axes + c_axes)))
        for b in blocks:
            seen: dict[str, str] = {}
            for ax in b.axes:
                for i, scheme in enumerate(ax.schemes or ()):
                    check(scheme in b.schemes, f"{ax.origin}.schemes[{i}]",
                           f"{scheme!r} is not in the schemes list ({', '.join(b.schemes)})")
                for k in ax.keys:
                    check(k not in seen, ax.origin, f"key {k} is already an axis ({seen.get(k)})")
                    check(k not in ("scheme", "scenario", "cell"), ax.origin,
                           f"{k!r} is a column of its own; use another key")
                    seen[k] = ax.origin
        pol_data = data.get("policies") or {}
        check(isinstance(pol_data, Mapping), "policies", "must be a mapping of policy name to "
               "{k, eta0} or {train, trials, episodes, ...}")
        policies = {n: _policy(n, v, f"policies.{n}") for n, v in pol_data.items()}
        if smoke:
            policies = {n: _smoke_policy(p) for n, p in policies.items()}
        used = {s for b in blocks for s in b.schemes}
        for n in policies:
            check(n in used, f"policies.{n}", "is not used by any schemes list")
    except FieldError as exc:
        raise ScenarioError(path, exc.key, exc.message) from None
    resolved = _resolve(data, name, task_eps, policies)
    extra = tuple(extra) + (SMOKE_SET if smoke else ())
    if extra:
        resolved["command_line_set"] = list(extra)
    return SweepSpec(path=path, name=name, blocks=tuple(blocks), policies=policies,
                     top_overrides=tuple(top_over), scenarios=scenarios,
                     task_episodes=task_eps, resolved=resolved, extra=extra, smoke=smoke,
                     base_dir=Path(path).resolve().parent)


def _resolve(data: Mapping[str, Any], name: str, task_eps: int,
             policies: dict[str, PolicyEntry]) -> dict[str, Any]:
    out = {"name": name, **{k: data[k] for k in _TOP_KEYS if k in data and k != "name"}}
    out["task_episodes"] = task_eps
    if policies:
        pol = {}
        for n, p in policies.items():
            head: dict[str, Any] = {"scheme": p.scheme}
            if p.kind != "cica":  # (CICA entries read as before kinds existed)
                head["kind"] = p.kind
            if p.learned:
                train: Any = "cell" if p.train_at == "cell" else {
                    **({"scenario": p.train_scenario} if p.train_scenario else {}),
                    "set": {o.key: o.value for o in p.train_overrides}}
                pol[n] = {**head, "train": train, "trials": p.trials,
                          "episodes": p.episodes, "startup_trials": p.startup_trials,
                          "ei_candidates": p.ei_candidates,
                          **{f"{k}_range": list(r) for k, r in p.ranges.items()},
                          "train_seed": p.train_seed, "sampler_seed": p.sampler_seed}
            else:
                assert p.policy is not None
                pol[n] = {**head, **p.policy.values()}
        out["policies"] = pol
    return json.loads(json.dumps(out))


def load_spec(path: str | Path, extra: Sequence[str] = (), smoke: bool = False) -> SweepSpec:
    """Read and validate a sweep spec file (see the module docstring for the format)."""
    data = read_yaml(path, "sweep spec", ScenarioError)  # cosim's one YAML reader
    return spec_from_dict(data, str(path), extra, smoke)
