"""The whole scenario: its sections together, as plain data, and its identity across versions.

[`Scenario`][cosim.scenario.whole.Scenario] is what
[`load_scenario`][cosim.scenario.loading.load_scenario] returns;
[`Scenario.to_dict`][cosim.scenario.whole.Scenario.to_dict] is the resolved file (re-loadable) and
[`Scenario.model_dict`][cosim.scenario.whole.Scenario.model_dict] what identifies a model for
studies and sweep stores: keys added later ([`LATER_KEYS`][cosim.scenario.whole.LATER_KEYS]) at
their old value and keys the model does not read ([`UNREAD_KEYS`][cosim.scenario.whole.UNREAD_KEYS])
are left out, renamed keys are spelled as before
([`RENAMED_KEYS`][cosim.scenario.compat.RENAMED_KEYS]).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from cosim.scenario import sections
from cosim.scenario.compat import RENAMED_KEYS
from cosim.scenario.plant import CartPole, Plant
from cosim.schema import Settings, Thresholds


@dataclass(frozen=True)
class Scenario:
    """A whole simulation setup. Build it with [`load_scenario`][cosim.scenario.load_scenario].

    Frozen; [`with_changes`][cosim.scenario.with_changes] makes a changed copy.

    Attributes
    ----------
    name : str
        The scenario's name (part of its run directories' names).
    episodes : int
        Episodes of a run.
    horizon_steps : int
        Steps of 1 ms per episode.
    seed : int
        The seed of the evaluation: episode i is a function of (scenario, seed, i).
    deployment : Deployment
        Where the access points and sensors are, and how they move.
    channel : Channel
        Path loss, shadowing and fading.
    radio : Radio
        Bandwidth, powers, noise, sub-bands and the link model.
    traffic : Traffic
        Sampling period, packet size and buffer.
    plant : Plant
        The cart-pole model and its LQR weights.
    metrics : Metrics
        Failure thresholds and histograms.
    schemes : tuple of SchemeSpec
        The schemes a run compares, in the file's order.
    source : str
        The file it was read from (named by every error).

    Examples
    --------
    >>> from cosim import load_scenario
    >>> sc = load_scenario("scenarios/n30.yaml")
    >>> sc.name, sc.episodes, sc.horizon_steps, sc.deployment.subnetworks
    ('n30', 500, 4000, 30)
    >>> [s.name for s in sc.schemes]
    ['no_interference', 'fixed', 'rr5', 'rr10', 'cica', 'mpr']
    """

    name: str
    episodes: int
    horizon_steps: int
    seed: int
    deployment: sections.Deployment
    channel: sections.Channel
    radio: sections.Radio
    traffic: sections.Traffic
    plant: Plant
    metrics: sections.Metrics
    schemes: tuple[sections.SchemeSpec, ...]
    source: str = "<scenario>"

    def scheme(self, name: str) -> sections.SchemeSpec:
        """The scheme called ``name``.

        Raises
        ------
        ScenarioError
            The scenario has no scheme of that name (the message lists those it has).
        """
        for s in self.schemes:
            if s.name == name:
                return s
        known = ", ".join(s.name for s in self.schemes)
        raise sections.ScenarioError(self.source, "schemes", f"no scheme {name!r} (has: {known})")

    def to_dict(self) -> dict[str, Any]:
        """The resolved scenario as plain data, ready for YAML (and re-loadable)."""
        out: dict[str, Any] = {
            "name": self.name,
            "episodes": self.episodes,
            "horizon_steps": self.horizon_steps,
            "seed": self.seed,
        }
        for sec in _SECTIONS:
            out[sec] = _plain(dataclasses.asdict(getattr(self, sec)))
        out["schemes"] = {s.name: {"kind": s.kind, **_plain(dict(s.params))} for s in self.schemes}
        return out

    def model_dict(self) -> dict[str, Any]:
        """[`to_dict`][cosim.scenario.whole.Scenario.to_dict] less the keys of
        [`LATER_KEYS`][cosim.scenario.LATER_KEYS] that hold the value they had before the key
        existed, and the keys of [`RENAMED_KEYS`][cosim.scenario.RENAMED_KEYS] under their old
        names: what identifies a model across cosim versions (a study or a sweep store made
        before a key existed is the same model at its old value)."""
        out = self.to_dict()
        unread = [k for k, rule in UNREAD_KEYS.items() if rule(out)]
        for sec, key in unread:
            out[sec].pop(key, None)
        for (sec, key), before in LATER_KEYS.items():
            *inner, last = key.split(".")  # a key within a section's table: its path
            table = out.get(sec, {})
            for part in inner:
                table = table.get(part, {})
            if last in table and table[last] == before:
                del table[last]
        for (sec, key), old in RENAMED_KEYS.items():
            out[sec][old] = out[sec].pop(key)
        for params in out.get("schemes", {}).values():
            for (kind, key), before in LATER_PARAMS.items():
                if params.get("kind") == kind and params.get(key) == before:
                    del params[key]
        return out


def _plain(v: Any) -> Any:
    if isinstance(v, Settings):
        return v.plain()
    if isinstance(v, Thresholds):
        return {k: x for k, x in v}
    if isinstance(v, Mapping):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, tuple | list):
        return [_plain(x) for x in v]
    return v


LATER_KEYS: dict[tuple[str, str], Any] = {
    ("radio", "link_model"): "shannon",  # before short packets: every drained packet was received
    ("radio", "subbands"): 1,
    ("radio", "downlink"): "ideal",  # before the downlink over the air
    ("radio", "downlink_power"): "fixed",  # before the downlink at the uplink's power
    ("radio", "interference.refresh_margin_db"): 1.0,  # before moving sparse lists
    ("radio", "interference"): {  # the dense sum (its refresh margin left out just above)
        k: v for k, v in _plain(dataclasses.asdict(sections.Interference())).items()
        if k != "refresh_margin_db"},
    ("channel", "fading_generator"): "stream",
    ("deployment", "mobility"): _plain(dataclasses.asdict(sections.Mobility())),
    ("deployment", "classes"): [],  # before subnetwork classes: one plant, period, packet
    ("deployment", "actuator_distance_m"): None,  # before placed actuators: with the sensor
    # before any linear plant: the cart-pole given by A_c, B_c, its gain computed
    ("plant", "A"): [], ("plant", "B"): [], ("plant", "K"): [], ("plant", "states"): [],
    ("plant", "failure"): {},
    ("plant", "dynamics"): "linear",  # before the nonlinear cart-pole
    ("plant", "cartpole"): _plain(dataclasses.asdict(CartPole())),
    ("plant", "parameters"): {},  # before plants from plugins
}
"""Scenario keys added after results were stored, and the model they had before (``radio.subbands``:
1 is the single shared band; ``channel.fading_generator``: block and AR(1) fading were drawn
from numpy streams; ``deployment.mobility``: static))."""


LATER_PARAMS: dict[tuple[str, str], Any] = {
    ("mpr", "neighbourhood"): 64,  # before MPR on the sparse medium (read only there)
    ("subband", "neighbourhood"): 64,
}
"""Scheme parameters (scheme kind, key) added after results were stored, at their default:
[`Scenario.model_dict`][cosim.scenario.whole.Scenario.model_dict] leaves them out there, as it
does [`LATER_KEYS`][cosim.scenario.LATER_KEYS]."""


def _moving(d: dict[str, Any]) -> bool:
    return d["deployment"]["mobility"]["model"] != "static"


def _mapped(d: dict[str, Any]) -> bool:
    """A static hall whose shadowing comes from the FFT map: the sparse medium beyond 500
    subnetworks (cosim/sizing.py, ``CHOLESKY_MAX``)."""
    return d["radio"]["interference"]["medium"] != "dense" and d["deployment"]["subnetworks"] > 500


UNREAD_KEYS: dict[tuple[str, str], Callable[[dict[str, Any]], bool]] = {
    ("channel", "fading_generator"):
        lambda d: d["channel"]["fading_model"] == "static" and not _moving(d),
    ("channel", "shadowing_grid_m"): lambda d: not _moving(d) and not _mapped(d),
    **{("radio", k): (lambda d: d["radio"]["downlink"] == "ideal")
       for k in ("downlink_packet_bytes", "downlink_share", "downlink_power_dbm",
                 "downlink_power")},
}
"""Keys the model does not read in some scenarios (predicate on
[`Scenario.to_dict`][cosim.scenario.whole.Scenario.to_dict]):
[`Scenario.model_dict`][cosim.scenario.whole.Scenario.model_dict] leaves them out there, so they
change no identity (a static channel draws no fading over time, whatever its generator)."""


_SECTIONS: dict[str, type] = {
    "deployment": sections.Deployment,
    "channel": sections.Channel,
    "radio": sections.Radio,
    "traffic": sections.Traffic,
    "plant": Plant,
    "metrics": sections.Metrics,
}
