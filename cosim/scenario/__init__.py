"""The scenario: every number of a simulation, read from one YAML file.

A scenario file mirrors the system model section by section (deployment, channel, radio,
traffic, plant, schemes, metrics). [`load_scenario`][cosim.scenario.loading.load_scenario] reads
it, applies ``--set key=value`` overrides, checks every key against the sections' dataclasses
and returns a frozen [`Scenario`][cosim.scenario.whole.Scenario]. Anything wrong raises
[`ScenarioError`][cosim.scenario.sections.ScenarioError], which names the file, the dotted key and
what is wrong, so the CLI can print one line and exit with code 2 (a size beyond cosim's limits:
[`LimitError`][cosim.errors.LimitError], also code 2).

One job per module; every name below is importable from ``cosim.scenario`` itself:

- [`cosim.scenario.sections`][cosim.scenario.sections]: the plain sections (deployment and its
  mobility, channel, radio, traffic, metrics, one scheme) and ``ScenarioError``;
- [`cosim.scenario.plant`][cosim.scenario.plant]: the plant section (any linear plant, the
  cart-pole's constants);
- [`cosim.scenario.whole`][cosim.scenario.whole]: the whole ``Scenario``, its plain data and its
  identity across versions;
- [`cosim.scenario.loading`][cosim.scenario.loading]: reading, checking, defaults;
- [`cosim.scenario.overrides`][cosim.scenario.overrides]: ``section.key=value``;
- [`cosim.scenario.compat`][cosim.scenario.compat]: every shim for files of cosim 0.1 (they end in
  cosim 0.3) and the list of the other compatibility places;
- [`cosim.scenario.migrate`][cosim.scenario.migrate]: rewriting an old file in the current form
  (``cosim migrate FILE``);
- the size limits are [`cosim.limits`][cosim.limits] (``check_limits`` is
  [`cosim.limits.check_scenario`][cosim.limits.check_scenario]).

Examples
--------
>>> from cosim.scenario import load_scenario, with_changes
>>> sc = load_scenario("scenarios/n30.yaml")
>>> with_changes(sc, ["radio.subbands=4"]).radio.subband_hz
750000.0
"""

from __future__ import annotations

from cosim import limits
from cosim.limits import check_scenario as check_limits
from cosim.scenario.compat import RENAMED_KEYS
from cosim.scenario.loading import (
    load_scenario,
    missing_defaults,
    read_yaml,
    scenario_from_dict,
    with_changes,
)
from cosim.scenario.migrate import Migration, migrate_text
from cosim.scenario.overrides import apply_overrides, parse_override
from cosim.scenario.plant import (
    CARTPOLE_A_C,
    CARTPOLE_B_C,
    CARTPOLE_STATES,
    MAX_INPUTS,
    MAX_STATES,
    CartPole,
    Matrix,
    PerState,
    Plant,
)
from cosim.scenario.sections import (
    MAX_SPEED_MPS,
    MAX_SUBBANDS,
    Channel,
    Deployment,
    Interference,
    Metrics,
    Mobility,
    Radio,
    ScenarioError,
    SchemeSpec,
    Traffic,
)
from cosim.scenario.whole import (
    _SECTIONS,  # noqa: F401 - private, read by cosim.tuning
    LATER_KEYS,
    UNREAD_KEYS,
    Scenario,
    _plain,  # noqa: F401 - private, read by cosim.tuning
)
from cosim.timing import TTI_MS  # the 1 ms TTI and plant step

LIMITS = limits.SCENARIO
"""Upper bounds of the sizes that set a simulation's time and memory (declared in
[`cosim.limits.SCENARIO`][cosim.limits.SCENARIO])."""

MAX_WORK = limits.MAX_WORK
"""Upper bound of episodes x horizon_steps x subnetworks x links per receiver
([`cosim.limits.MAX_WORK`][cosim.limits.MAX_WORK])."""

__all__ = [
    "CARTPOLE_A_C", "CARTPOLE_B_C", "CARTPOLE_STATES", "LATER_KEYS", "LIMITS", "MAX_INPUTS",
    "MAX_SPEED_MPS", "MAX_STATES", "MAX_SUBBANDS", "MAX_WORK", "RENAMED_KEYS", "TTI_MS",
    "UNREAD_KEYS", "CartPole", "Channel", "Deployment", "Interference", "Matrix", "Metrics",
    "Migration", "Mobility", "PerState", "Plant", "Radio", "Scenario", "ScenarioError",
    "SchemeSpec", "Traffic", "apply_overrides", "check_limits", "load_scenario", "migrate_text",
    "missing_defaults", "parse_override", "read_yaml", "scenario_from_dict", "with_changes",
]
