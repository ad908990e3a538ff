"""A scheme's tunable parameters as a small typed object with its declared search space.

A *policy* is the part of a scheme that a study learns: for CICA the slope k and the
midpoint eta0 of its logistic curve ([`CicaPolicy`][cosim.schemes.cica.CicaPolicy]). Tuning
([`cosim.tuning`][cosim.tuning]), validation, sweeps and plots pass policies, never loose dicts: a
policy knows its parameters (``Policy.PARAMS``, each with its search interval and its
validity rule), the paper's learned values ([`Policy.paper`][cosim.policy.Policy.paper]), how to be
suggested by an Optuna trial ([`Policy.suggest`][cosim.policy.Policy.suggest]) and how to become a
scheme's parameters ([`Policy.apply`][cosim.policy.Policy.apply]). A new policy (e.g. a
four-parameter sub-band policy) is a frozen dataclass with one float field per
[`Param`][cosim.policy.Param], listed in [`POLICIES`][cosim.policy.POLICIES] under its scheme kind;
everything that tunes or reports policies works on it unchanged. This module is light (no numba):
the CLI builds its ``--<name>-range`` options from it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, TypeVar

from cosim.data import paper_results

P = TypeVar("P", bound="Policy")
S = TypeVar("S", bound="_Spec")


class _Trial(Protocol):  # the part of optuna.Trial a policy uses
    def suggest_float(self, name: str, low: float, high: float) -> float: ...


class _Spec(Protocol):  # the part of cosim.scenario.SchemeSpec (frozen dataclass) a policy uses
    __dataclass_fields__: ClassVar[dict[str, Any]]

    @property
    def name(self) -> str: ...
    @property
    def kind(self) -> str: ...
    @property
    def params(self) -> Mapping[str, Any]: ...


@dataclass(frozen=True)
class Param:
    """One tunable parameter: its ``name`` (the field and the scheme parameter), its search
    interval ``space`` = (low, high), open at ``low`` when ``open_low`` (a draw of exactly
    ``low`` is moved to the next double, e.g. k = 0 is no CICA curve), the rule ``valid`` a
    value must meet (with ``why`` saying it), and what it means (``doc``).

    Parameters
    ----------
    name : str
        The policy's field and the scheme's parameter.
    space : tuple of (float, float)
        The search interval (low, high).
    valid : callable
        ``valid(value) -> bool``: whether a value is usable at all.
    why : str
        The rule ``valid`` checks, as an error says it (``must be > 0``).
    doc : str
        What the parameter means.
    open_low : bool, default False
        The interval is open at ``low``.

    Examples
    --------
    >>> from cosim import Param
    >>> k = Param("k", (0.0, 1.0), lambda v: v > 0, "must be > 0", "slope", open_low=True)
    >>> k.usable(0.0) > 0, k.usable(0.5)
    (True, 0.5)
    """

    name: str
    space: tuple[float, float]
    valid: Callable[[float], bool]
    why: str
    doc: str
    open_low: bool = False

    def usable(self, v: float) -> float:
        """``v`` as a policy may use it: the next double above ``low`` when the interval is
        open there and ``v`` is ``low``."""
        v = float(v)
        lo = self.space[0]
        return math.nextafter(lo, math.inf) if self.open_low and v <= lo else v


class Policy:
    """Base of the typed policies. A subclass is a frozen dataclass whose float fields are
    its ``PARAMS``, in order, and sets ``kind`` (the scheme kind it parameterises)
    and ``PAPER`` (the paper's learned values, or ``None`` if the paper has none).

    Attributes
    ----------
    kind : str
        The scheme kind the policy parameterises.
    PARAMS : tuple of Param
        Its parameters, in the order of the dataclass's fields.
    PAPER : Mapping[str, float] or None
        The paper's learned values, if the paper has them.

    Examples
    --------
    CICA's policy (``cosim.schemes.cica.CicaPolicy``):

    >>> from cosim import load_scenario
    >>> from cosim.schemes.cica import CicaPolicy
    >>> CicaPolicy.names(), CicaPolicy.space()
    (('k', 'eta0'), {'k': (0.0, 1.0), 'eta0': (0.0, 200.0)})
    >>> CicaPolicy.paper()
    CicaPolicy(k=0.12, eta0=56.0)
    >>> policy = CicaPolicy.of({"k": 0.2, "eta0": 40})
    >>> policy.apply(load_scenario("scenarios/n30.yaml").scheme("cica")).params
    {'k': 0.2, 'eta0': 40.0, 'cost_source': 'plant'}
    >>> CicaPolicy.of({"k": -1, "eta0": 40})
    Traceback (most recent call last):
    ...
    ValueError: cica policy: k = -1 must be > 0
    """

    kind: ClassVar[str]
    PARAMS: ClassVar[tuple[Param, ...]] = ()
    PAPER: ClassVar[Mapping[str, float] | None] = None

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The parameter names, in order."""
        return tuple(p.name for p in cls.PARAMS)

    @classmethod
    def space(cls) -> dict[str, tuple[float, float]]:
        """The declared search space: name -> (low, high)."""
        return {p.name: p.space for p in cls.PARAMS}

    @classmethod
    def paper(cls: type[P]) -> P:
        """The paper's learned policy (from ``cosim/data/paper-results.json``)."""
        if cls.PAPER is None:
            raise ValueError(f"the paper has no learned {cls.kind} policy")
        return cls.of(cls.PAPER)

    @classmethod
    def paper_or_none(cls: type[P]) -> P | None:
        """[`paper`][cosim.policy.Policy.paper], or ``None`` where the paper has no learned policy
        of this type."""
        return None if cls.PAPER is None else cls.paper()

    @classmethod
    def of(cls: type[P], values: Mapping[str, Any]) -> P:
        """The policy whose parameters are ``values[name]`` (extra keys, e.g. a scheme's
        other parameters, are ignored).

        Parameters
        ----------
        values : Mapping[str, Any]
            A value for each of ``PARAMS`` (read as floats).

        Returns
        -------
        Policy
            An instance of this class.

        Raises
        ------
        ValueError
            A parameter is missing or fails its rule (the message names it).
        """
        out = {}
        for p in cls.PARAMS:
            if p.name not in values:
                raise ValueError(f"{cls.kind} policy: {p.name} is missing")
            v = float(values[p.name])
            if not p.valid(v):
                raise ValueError(f"{cls.kind} policy: {p.name} = {v:g} {p.why}")
            out[p.name] = v
        return cls(**out)

    @classmethod
    def of_spec(cls: type[P], spec: _Spec) -> P:
        """The policy of a scenario's scheme (its parameters)."""
        cls._check_fits(spec)
        return cls.of(spec.params)

    @classmethod
    def _check_fits(cls, spec: _Spec) -> None:
        if policy_for(spec.kind, spec.params) is not cls:
            raise ValueError(f"scheme {spec.name!r} ({spec.kind}) has no {cls.kind} policy")

    @classmethod
    def usable(cls: type[P], values: Mapping[str, Any]) -> P:
        """The policy of raw search values (an Optuna trial's ``params``), each moved off an
        open end of its interval ([`Param.usable`][cosim.policy.Param.usable])."""
        return cls.of({p.name: p.usable(values[p.name]) for p in cls.PARAMS})

    @classmethod
    def suggest(cls: type[P], trial: _Trial,
                ranges: Mapping[str, tuple[float, float]] | None = None) -> P:
        """The policy an Optuna trial draws: each parameter uniformly from ``ranges[name]``
        (default: the declared space), in the order of ``PARAMS``."""
        ranges = cls.space() if ranges is None else ranges
        raw = {p.name: trial.suggest_float(p.name, *ranges[p.name]) for p in cls.PARAMS}
        return cls.usable(raw)

    def values(self) -> dict[str, float]:
        """name -> value, in the order of ``PARAMS`` (for tables, YAML and storage)."""
        return {name: float(getattr(self, name)) for name in self.names()}

    def apply(self, spec: S) -> S:
        """A copy of the scheme ``spec`` with this policy's parameters (the others kept)."""
        self._check_fits(spec)
        return dataclasses.replace(spec, params={**spec.params, **self.values()})

    def label(self, digits: int = 4) -> str:
        """``k=0.12, eta0=56`` (``digits`` significant digits)."""
        return ", ".join(f"{n}={v:.{digits}g}" for n, v in self.values().items())


# ---- the policies ------------------------------------------------------------------------
_PAPER = paper_results()  # the paper's search ranges K, Lambda and learned k*, eta0*


def _paper_range(name: str) -> tuple[float, float]:
    lo, hi = _PAPER["training"][f"{name}_range"]
    return float(lo), float(hi)


@dataclass(frozen=True)
class CicaPolicy(Policy):
    """CICA's two parameters (eq. (8)): the slope ``k`` (per unit of LQR cost) and the
    midpoint ``eta0`` (the cost at which p = Pmax / 2); the curve itself is
    [`cosim.schemes.cica.cica_power`][cosim.schemes.cica.cica_power] (mW) and
    [`cica_power_dbm`][cosim.schemes.cica.cica_power_dbm]. Search space: the paper's K = (0, 1) and
    Lambda = (0, 200) (Sec. IV-A3); learned policy k* = 0.12, eta0* = 56."""

    k: float
    eta0: float

    kind = "cica"
    PARAMS = (
        Param("k", _paper_range("k"), lambda v: v > 0, "must be > 0",
              "slope of the logistic, per unit of LQR cost", open_low=True),
        Param("eta0", _paper_range("eta0"), lambda v: v >= 0,
              "must be >= 0", "midpoint: the LQR cost at which p = Pmax / 2"),
    )
    PAPER = {"k": float(_PAPER["trained_cica"]["k"]),
             "eta0": float(_PAPER["trained_cica"]["eta0"])}


@dataclass(frozen=True)
class ControlAwarePolicy(Policy):
    """The control-aware sub-band switching of the authors' follow-up code (github
    abodedaniel/CADIC, ``Optuna_blackbox/piecewise_lqr_step.py``): the logistic power
    Pmax / (1 + exp(-k (J - eta0))) on the plant's LQR cost J, and the thresholds S2 <= S3 of
    the number of sub-bands it uses (J < S2: its best one; S2 <= J < S3: its two best;
    J >= S3: all). The authors' search space: k in [0, 1], eta0 in [0, 50], S2 in [eta0, 100],
    S3 in [S2, 150] (the lower ends of S2 and S3 follow the draws before them:
    [`suggest`][cosim.policy.ControlAwarePolicy.suggest])."""

    k: float
    eta0: float
    s2: float
    s3: float

    kind = "control_aware"
    PARAMS = (
        Param("k", (0.0, 1.0), lambda v: v > 0, "must be > 0",
              "slope of the logistic power, per unit of LQR cost", open_low=True),
        Param("eta0", (0.0, 50.0), lambda v: v >= 0, "must be >= 0",
              "midpoint of the logistic power: the cost at which p = Pmax / 2"),
        Param("s2", (0.0, 100.0), lambda v: v >= 0, "must be >= 0",
              "cost from which a plant uses its two best sub-bands"),
        Param("s3", (0.0, 150.0), lambda v: v >= 0, "must be >= 0",
              "cost from which a plant uses every sub-band"),
    )
    PAPER = None  # the paper has no sub-bands; the authors' code has no one learned value

    def __post_init__(self) -> None:
        if self.s3 < self.s2:
            raise ValueError(f"control_aware policy: s3 = {self.s3:g} is below s2 = "
                             f"{self.s2:g} (S2 <= S3)")

    @classmethod
    def suggest(cls, trial: _Trial, ranges: Mapping[str, tuple[float, float]] | None = None
                ) -> ControlAwarePolicy:
        """k, eta0, then S2 from max(eta0, its low end) and S3 from max(S2, its low end): the
        authors' nested search space, in this order."""
        r = {**cls.space(), **(ranges or {})}
        k = trial.suggest_float("k", *r["k"])
        eta0 = trial.suggest_float("eta0", *r["eta0"])
        s2 = trial.suggest_float("s2", max(eta0, r["s2"][0]), max(eta0, r["s2"][1]))
        s3 = trial.suggest_float("s3", max(s2, r["s3"][0]), max(s2, r["s3"][1]))
        return cls.usable({"k": k, "eta0": eta0, "s2": s2, "s3": s3})


POLICIES: dict[str, type[Policy]] = {"cica": CicaPolicy}
"""Scheme kind -> its policy type (a new policy: add it here)."""

SUBBAND_POLICIES: dict[str, type[Policy]] = {"control_aware": ControlAwarePolicy,
                                              "cica": CicaPolicy}
"""A sub-band scheme's policy, by its allocator (control_aware) or else its power policy."""


def policy_for(kind: str, params: Mapping[str, Any]) -> type[Policy]:
    """The policy type of a scheme of ``kind`` with ``params``: a sub-band scheme's is its
    allocator's (control_aware) or its power policy's (cica); ``ValueError`` if none."""
    if kind == "subband":
        for key in ("allocator", "power"):
            found = SUBBAND_POLICIES.get(str(params.get(key))) or plugin_policy(
                key, params.get(key))
            if found is not None:
                return found
        raise ValueError(f"a subband scheme with allocator {params.get('allocator')} and "
                         f"power {params.get('power')} has no tunable policy (tunable: "
                         "allocator control_aware, or power cica)")
    return policy_type(kind)


def policy_type(kind: str) -> type[Policy]:
    """The policy type of a scheme kind (a plugin's: its class's ``POLICY``);
    ``ValueError`` if that kind has none."""
    found = POLICIES.get(kind) or plugin_policy("scheme", kind)
    if found is None:
        raise ValueError(f"{kind} schemes have no tunable policy (tunable: "
                         f"{', '.join(sorted(POLICIES)) or 'none'}, or a plugin scheme "
                         "whose class names a POLICY)")
    return found


PluginLookup = Callable[[str, str], Any]
_plugin_lookup: list[PluginLookup] = []  # set by cosim.schemes (the registry lives above)


def set_plugin_lookup(lookup: PluginLookup) -> None:
    """Let [`plugin_policy`][cosim.policy.plugin_policy] find plugins: ``lookup(role, name)``
    returns the plugin class of ``role`` called ``name``, or None for a built-in or an unknown name
    (installed by [`cosim.schemes`][cosim.schemes], which owns the registry; this module stays below
    it)."""
    _plugin_lookup[:] = [lookup]


def plugin_policy(role: str, name: Any) -> type[Policy] | None:
    """The ``POLICY`` of a plugin of ``role`` called ``name`` (None for a built-in, an
    unknown name or a plugin without one)."""
    if not isinstance(name, str) or not _plugin_lookup:
        return None
    policy = getattr(_plugin_lookup[0](role, name), "POLICY", None)
    return policy if isinstance(policy, type) and issubclass(policy, Policy) else None


def range_flags(kinds: Iterable[str] | None = None) -> dict[str, tuple[float, float]]:
    """Every tunable parameter name -> its declared space, over the policies of ``kinds``
    (default: all): the ``--<name>-range`` options of ``cosim tune``."""
    out: dict[str, tuple[float, float]] = {}
    types = [*POLICIES.values(), *SUBBAND_POLICIES.values()] if kinds is None else \
        [POLICIES[k] for k in kinds]
    for cls in types:
        for p in cls.PARAMS:
            out.setdefault(p.name, p.space)
    return out
