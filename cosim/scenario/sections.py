"""The sections of a scenario file that are plain settings, one frozen dataclass each.

[`Deployment`][cosim.scenario.sections.Deployment] (with its
[`Mobility`][cosim.scenario.sections.Mobility]), [`Channel`][cosim.scenario.sections.Channel],
[`Radio`][cosim.scenario.sections.Radio], [`Traffic`][cosim.scenario.sections.Traffic],
[`Metrics`][cosim.scenario.sections.Metrics] and one
[`SchemeSpec`][cosim.scenario.sections.SchemeSpec] per scheme; the plant's section is
[`cosim.scenario.plant`][cosim.scenario.plant]. A field is a key of the file (its type and default
are the key's); ``validate(prefix)`` checks one section's values together and raises
[`FieldError`][cosim.schema.FieldError] with the dotted key, which the loader turns into a
[`ScenarioError`][cosim.scenario.sections.ScenarioError] naming the file.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from cosim.errors import InputError
from cosim.schema import Settings, check
from cosim.timing import TTI_MS


class ScenarioError(InputError):
    """A scenario file (or an override) is malformed or inconsistent: ``source``, ``key``
    and ``message`` ([`InputError`][cosim.yamlfile.InputError]).

    Parameters
    ----------
    source : str
        The file (or ``--set``) the problem is in.
    key : str
        The dotted key (``traffic.period_ms``), a line (``line 3``) or ``<file>``.
    message : str
        What is wrong, in a few words.

    Examples
    --------
    >>> from cosim import ScenarioError, load_scenario
    >>> try:
    ...     load_scenario("scenarios/n30.yaml", overrides=["traffic.period_ms=-1"])
    ... except ScenarioError as exc:
    ...     print(exc.key, "|", exc.message)
    traffic.period_ms | must be a positive whole number of ms
    """



MAX_SPEED_MPS = 20.0
"""Faster than this is no factory robot or AGV (they move at 1-3 m/s; docs/mobility.md)."""


@dataclass(frozen=True)
class Mobility:
    """How the subnetworks move (docs/mobility.md): ``static`` (the paper), or every access
    point at ``speed_mps`` in straight lines with a new uniform heading at a wall
    (``random_direction``, the authors' CADIC code) or along a graph of aisle points
    (``waypoints``: points [x, y] and undirected ``waypoint_edges`` [i, j]); the sensors keep
    their offset from their AP. Positions, distances, LOS and path loss are updated every
    ``update_ms``."""

    model: Literal["static", "random_direction", "waypoints"] = "static"
    speed_mps: float = 0.0
    update_ms: int = 10
    waypoints: tuple[tuple[float, float], ...] = ()
    waypoint_edges: tuple[tuple[int, int], ...] = ()

    @property
    def moving(self) -> bool:
        return self.model != "static"

    def validate(self, p: str, inner: tuple[float, float, float, float] | None = None) -> None:
        """``inner`` = (x_lo, y_lo, x_hi, y_hi): where an access point may stand (the
        deployment passes it: the whole check runs then, once the hall is known)."""
        if inner is None:
            return
        if not self.moving:
            check(not self.waypoints and not self.waypoint_edges, f"{p}.waypoints",
                   "waypoints are for model: waypoints")
            return
        check(0 < self.speed_mps <= MAX_SPEED_MPS, f"{p}.speed_mps",
               f"must be in (0, {MAX_SPEED_MPS:g}] m/s for a moving model, not "
               f"{self.speed_mps:g}")
        check(1 <= self.update_ms <= 1000, f"{p}.update_ms",
               "must be a whole number of ms in [1, 1000]")
        if self.model == "random_direction":
            check(not self.waypoints, f"{p}.waypoints", "are for model: waypoints")
            return
        pts, edges = self.waypoints, self.waypoint_edges
        check(len(pts) >= 2, f"{p}.waypoints", "needs at least 2 points [x, y]")
        x0, y0, x1, y1 = inner
        for i, (x, y) in enumerate(pts):
            check(x0 <= x <= x1 and y0 <= y <= y1, f"{p}.waypoints[{i}]",
                   f"({x:g}, {y:g}) is outside the area an access point may stand in "
                   f"([{x0:g}, {x1:g}] x [{y0:g}, {y1:g}] m)")
        check(len(edges) >= 1, f"{p}.waypoint_edges", "needs at least one edge [i, j]")
        for i, (a, b) in enumerate(edges):
            check(0 <= a < len(pts) and 0 <= b < len(pts) and a != b,
                   f"{p}.waypoint_edges[{i}]",
                   f"[{a}, {b}] must join two different points of 0..{len(pts) - 1}")
        reach, todo = {0}, [0]  # the graph must be connected (a breadth-first search)
        while todo:
            a = todo.pop()
            for u, v in edges:
                for x, y in ((u, v), (v, u)):
                    if x == a and y not in reach:
                        reach.add(y)
                        todo.append(y)
        check(len(reach) == len(pts), f"{p}.waypoint_edges",
               f"the waypoint graph is disconnected: points {sorted(set(range(len(pts))) - reach)}"
               " cannot be reached from point 0")


@dataclass(frozen=True)
class SubnetworkClass:
    """One class of subnetworks (``deployment.classes``, docs/model.md#subnetwork-classes):
    its ``name``, its ``share`` of the subnetworks (each subnetwork draws its class with
    these probabilities) or its ``count`` (exactly so many per episode), the keys of the
    ``plant`` section it changes (``{cartpole: {half_length_m: 0.05}}``, ``Q``, ``failure``,
    ...), its sensor ``period_ms`` (0: ``traffic.period_ms``) and its ``packet_bytes`` (0:
    ``traffic.packet_bytes``; a list: each subnetwork draws one of them, uniformly)."""

    name: str = ""
    share: float = 0.0
    count: int = 0
    plant: Settings = Settings()
    period_ms: int = 0
    packet_bytes: int | tuple[int, ...] = 0

    @property
    def packet_choices(self) -> tuple[int, ...]:
        """The packet sizes a subnetwork of the class draws from (empty: the traffic's)."""
        v = self.packet_bytes
        return v if isinstance(v, tuple) else (() if v == 0 else (v,))

    def validate(self, p: str) -> None:
        check(self.name.isidentifier(), f"{p}.name",
              "must name the class (letters, digits, underscores)")
        check(0.0 <= self.share <= 1.0, f"{p}.share", "must be in [0, 1]")
        check(self.count >= 0, f"{p}.count", "must be >= 0")
        check(self.period_ms >= 0, f"{p}.period_ms",
              "must be a whole number of ms >= 1 (or 0: traffic.period_ms)")
        check(isinstance(self.packet_bytes, tuple) or self.packet_bytes >= 0,
              f"{p}.packet_bytes", "must be >= 1 (or 0: traffic.packet_bytes)")
        check(not isinstance(self.packet_bytes, tuple) or (
            len(self.packet_bytes) >= 1 and min(self.packet_bytes) >= 1),
            f"{p}.packet_bytes", "a list of sizes to draw from must hold sizes >= 1")


@dataclass(frozen=True)
class Deployment:
    """Factory hall and subnetwork placement (paper Table I, docs/model.md#deployment);
    ``classes``: the subnetwork classes (none: every subnetwork is the scenario's plant,
    period and packet); ``actuator_distance_m``: none (each actuator sits with its sensor, as
    in the authors' code) or [low, high], each actuator placed that far from its access point
    in a direction of its own (docs/model.md#actuators)."""

    subnetworks: int = 30
    area_m: tuple[float, float] = (20.0, 20.0)
    radius_m: float = 2.0
    min_ap_distance_m: float = 2.0
    sensor_distance_m: tuple[float, float] = (0.5, 2.0)
    placement_attempts: int = 20000
    mobility: Mobility = Mobility()
    classes: tuple[SubnetworkClass, ...] = ()
    actuator_distance_m: tuple[float, float] | None = None

    def validate(self, p: str) -> None:
        check(self.subnetworks >= 1, f"{p}.subnetworks", "must be >= 1")
        self._validate_classes(f"{p}.classes")
        check(all(a > 0 for a in self.area_m), f"{p}.area_m", "sides must be > 0")
        check(self.radius_m > 0, f"{p}.radius_m", "must be > 0")
        check(
            all(a > 2 * self.radius_m for a in self.area_m),
            f"{p}.radius_m",
            "the hall must be wider than one subnetwork (2 x radius)",
        )
        check(self.min_ap_distance_m >= 0, f"{p}.min_ap_distance_m", "must be >= 0")
        lo, hi = self.sensor_distance_m
        check(0 < lo <= hi, f"{p}.sensor_distance_m", "must be [low, high] with 0 < low <= high")
        check(hi <= self.radius_m, f"{p}.sensor_distance_m", "high must be <= radius_m")
        check(self.placement_attempts >= 1, f"{p}.placement_attempts", "must be >= 1")
        if self.actuator_distance_m is not None:
            lo, hi = self.actuator_distance_m
            check(0 <= lo <= hi <= self.radius_m, f"{p}.actuator_distance_m",
                  "must be [low, high] with 0 <= low <= high <= radius_m")
        r = self.radius_m
        self.mobility.validate(f"{p}.mobility", (r, r, self.area_m[0] - r, self.area_m[1] - r))
        # Hard upper bound: discs of diameter d around each AP in the inner square grown
        # by d/2 on every side cannot exceed hexagonal packing density pi/(2*sqrt(3)).
        d = self.min_ap_distance_m
        if d > 0:
            w = [a - 2 * self.radius_m + d for a in self.area_m]
            bound = w[0] * w[1] / (d * d * math.sqrt(3) / 2)
            check(
                self.subnetworks <= bound,
                f"{p}.subnetworks",
                f"{self.subnetworks} access points {d} m apart cannot be placed in the "
                f"{self.area_m[0] - 2 * self.radius_m:g} x {self.area_m[1] - 2 * self.radius_m:g}"
                f" m inner square (at most {int(bound)} fit)",
            )


    def _validate_classes(self, p: str) -> None:
        cls = self.classes
        if not cls:
            return
        names = [c.name for c in cls]
        check(len(set(names)) == len(names), p, f"class names must differ ({', '.join(names)})")
        by_count = [c.count > 0 for c in cls]
        by_share = [c.share > 0 for c in cls]
        check(all(by_count) != all(by_share) and (all(by_count) or all(by_share)), p,
              "give every class a share (> 0) or every class a count (> 0), not both")
        if all(by_share):
            total = sum(c.share for c in cls)
            check(abs(total - 1.0) <= 1e-9, p, f"the shares must sum to 1, not {total:g}")
        else:
            total_n = sum(c.count for c in cls)
            check(total_n == self.subnetworks, p, f"the counts must sum to subnetworks "
                  f"({self.subnetworks}), not {total_n}")

@dataclass(frozen=True)
class Channel:
    """3GPP TR 38.901 InF path loss, correlated shadowing and Rayleigh fading."""

    carrier_ghz: float = 6.0
    clutter_density: float = 0.6
    clutter_size_m: float = 2.0
    los_mode: Literal["random", "threshold"] = "random"
    shadowing_std_db_los: float = 4.0
    shadowing_std_db_nlos: float = 7.2
    shadowing_correlation_m: float = 10.0
    min_distance_m: float = 0.5
    fading: Literal["rayleigh", "none"] = "rayleigh"
    fading_model: Literal["static", "block", "ar1"] = "static"
    fading_coherence_ms: int = 0
    doppler_hz: float = 0.0
    fading_generator: Literal["counter", "box_muller", "stream"] = "counter"
    shadowing_grid_m: float = 0.1

    def validate(self, p: str) -> None:
        check(0.5 <= self.carrier_ghz <= 100, f"{p}.carrier_ghz", "must be in [0.5, 100] GHz")
        check(0 <= self.clutter_density < 1, f"{p}.clutter_density", "must be in [0, 1)")
        check(self.clutter_size_m > 0, f"{p}.clutter_size_m", "must be > 0")
        check(self.shadowing_std_db_los >= 0, f"{p}.shadowing_std_db_los", "must be >= 0")
        check(self.shadowing_std_db_nlos >= 0, f"{p}.shadowing_std_db_nlos", "must be >= 0")
        check(self.shadowing_correlation_m > 0, f"{p}.shadowing_correlation_m", "must be > 0")
        check(self.min_distance_m > 0, f"{p}.min_distance_m", "must be > 0")
        check(0 < self.shadowing_grid_m <= self.shadowing_correlation_m / 4,
               f"{p}.shadowing_grid_m", "must be in (0, shadowing_correlation_m / 4] m")
        check(self.fading_coherence_ms >= 0, f"{p}.fading_coherence_ms",
               "must be >= 0 (0: fading static for the episode)")
        # each model reads only its own parameter (block: the coherence, ar1: the Doppler)
        if self.fading_model == "block":
            check(self.fading_coherence_ms >= 1, f"{p}.fading_coherence_ms",
                   "fading_model block redraws h every k >= 1 TTIs; give k")
        if self.fading_model == "static":  # the legacy meaning of k > 0 was block fading
            check(self.fading_coherence_ms == 0, f"{p}.fading_coherence_ms",
                   "the fading is static (fading_model: static); to redraw it every k TTIs "
                   "set channel.fading_model=block as well")
        check(0 <= self.doppler_hz <= 10_000, f"{p}.doppler_hz", "must be in [0, 10000] Hz")
        if self.fading_model == "ar1":
            check(self.doppler_hz > 0, f"{p}.doppler_hz",
                   "fading_model ar1 needs a Doppler frequency f_d > 0 (f_d = v fc / c)")
        if self.fading == "none":
            check(self.fading_model == "static", f"{p}.fading_model",
                   "fading: none has no fading to evolve; use fading_model: static")


MAX_SUBBANDS = 64
"""More sub-bands than this is not a sane split of one band (the bit mask is an int64)."""
MAX_BITS_PER_USE = 10
"""A downlink packet needing more than this per channel use (1024-QAM at code rate 1) cannot
fit the downlink part of the TTI."""


@dataclass(frozen=True)
class Interference:
    """How the medium sums the interference (docs/model.md#sparse-interference): ``dense``
    (every transmitter at every receiver, today's medium), ``sparse`` (each receiver keeps the
    ``neighbours`` strongest interferers by large-scale gain whose gain times P_max is at least
    ``cutoff_db`` relative to the noise floor, the rest as a background at the slot's mean
    power) or ``auto`` (the cheaper of the two for the scenario:
    [`cosim.sizing.medium_choice`][cosim.sizing.medium_choice]). With moving subnetworks the
    sparse lists are chosen again as often as ``refresh_margin_db`` requires
    ([`cosim.moving_lists.refresh_updates`][cosim.moving_lists.refresh_updates])."""

    medium: Literal["dense", "sparse", "auto"] = "dense"
    cutoff_db: float = -30.0
    neighbours: int = 128
    refresh_margin_db: float = 1.0

    def validate(self, p: str) -> None:
        check(-200 <= self.cutoff_db <= 100, f"{p}.cutoff_db",
               "must be in [-200, 100] dB relative to the noise floor")
        check(1 <= self.neighbours <= 10_000, f"{p}.neighbours", "must be in [1, 10000]")
        check(0 < self.refresh_margin_db <= 20, f"{p}.refresh_margin_db",
               "must be in (0, 20] dB (the path loss a dropped interferer may gain on a kept "
               "one between refreshes of moving lists)")


@dataclass(frozen=True)
class Radio:
    """Shared uplink band (paper eq. (5), Table I), split into ``subbands`` = K equal
    sub-bands of ``bandwidth_hz`` / K each (K = 1: the paper's single shared band).
    ``link_model``: ``shannon`` (a slot drains B log2(1 + SINR) T bits, eq. (6)) or
    ``finite_blocklength`` (the same schedule, each packet then received with probability
    1 - epsilon of the normal approximation: cosim/kernels/link.py, docs/short-packets.md).
    ``downlink``: ``ideal`` (the command reaches the actuator at once) or ``over_the_air``
    (a ``downlink_packet_bytes`` packet from each access point at ``downlink_power_dbm`` in
    the last ``downlink_share`` of the TTI, decoded by ``link_model``; the uplink has the
    rest: cosim/kernels/downlink.py, docs/model.md#downlink). ``downlink_power``: ``fixed``
    (every access point at ``downlink_power_dbm``) or ``uplink`` (each at the power its
    sensor used on the uplink in the same TTI, at most ``downlink_power_dbm``, as the authors'
    code: github abodedaniel/CADIC, ``static_infactory_env_wCartPole.py``, lines 914, 929)."""

    bandwidth_hz: float = 3e6
    noise_figure_db: float = 10.0
    temperature_k: float = 290.0
    p_max_dbm: float = 0.0
    subbands: int = 1
    link_model: Literal["shannon", "finite_blocklength"] = "shannon"
    # the command's way back (docs/model.md#downlink): ``ideal`` (the paper) or
    # ``over_the_air``, a packet from the access point to its actuator in the last
    # ``downlink_share`` of the TTI (CADIC control_env.py: 32 x 8 bits, 0.1 ms of the 1 ms step)
    downlink: Literal["ideal", "over_the_air"] = "ideal"
    downlink_packet_bytes: int = 32
    downlink_share: float = 0.1
    downlink_power_dbm: float = 0.0
    # the access points' downlink power (docs/model.md#downlink): ``fixed`` at
    # downlink_power_dbm, or ``uplink``: the power of their sensor's uplink in the same TTI
    downlink_power: Literal["fixed", "uplink"] = "fixed"
    interference: Interference = Interference()

    @property
    def subband_hz(self) -> float:
        """The bandwidth of one sub-band, B / K."""
        return self.bandwidth_hz / self.subbands

    def validate(self, p: str) -> None:
        check(self.bandwidth_hz > 0, f"{p}.bandwidth_hz", "must be > 0")
        check(1 <= self.subbands <= MAX_SUBBANDS, f"{p}.subbands",
               f"must be a whole number of sub-bands in [1, {MAX_SUBBANDS}]")
        check(0 <= self.noise_figure_db <= 30, f"{p}.noise_figure_db", "must be in [0, 30] dB")
        check(self.temperature_k > 0, f"{p}.temperature_k", "must be > 0")
        check(
            -60 <= self.p_max_dbm <= 30,
            f"{p}.p_max_dbm",
            f"{self.p_max_dbm} dBm is not a sane sensor power (allowed -60..30 dBm)",
        )
        check(self.downlink_packet_bytes >= 1, f"{p}.downlink_packet_bytes", "must be >= 1")
        check(0 < self.downlink_share < 1, f"{p}.downlink_share",
              "must be in (0, 1): the downlink's share of the TTI, the uplink has the rest")
        check(-60 <= self.downlink_power_dbm <= 30, f"{p}.downlink_power_dbm",
              f"{self.downlink_power_dbm} dBm is not a sane access-point power (allowed "
              "-60..30 dBm)")
        if self.downlink == "over_the_air":  # at most MAX_BITS_PER_USE over every sub-band
            uses = self.bandwidth_hz * self.downlink_share * 1e-3 * TTI_MS
            check(8 * self.downlink_packet_bytes <= MAX_BITS_PER_USE * uses,
                  f"{p}.downlink_packet_bytes",
                  f"{8 * self.downlink_packet_bytes} bits cannot fit the downlink part of the "
                  f"TTI ({uses:g} channel uses, at most {MAX_BITS_PER_USE} bit each)")


@dataclass(frozen=True)
class Traffic:
    """Periodic sensor packets into a FIFO buffer (paper Sec. II)."""

    period_ms: int = 2
    phase: Literal["random", "zero"] = "random"
    packet_bytes: int = 128
    buffer_packets: int = 4

    def validate(self, p: str) -> None:
        check(self.period_ms >= 1, f"{p}.period_ms", "must be a positive whole number of ms")
        check(self.packet_bytes >= 1, f"{p}.packet_bytes", "must be >= 1")
        check(self.buffer_packets >= 1, f"{p}.buffer_packets", "must be >= 1")


@dataclass(frozen=True)
class SchemeSpec:
    """One power-control scheme of the scenario: a kind plus its parameters.

    Parameters
    ----------
    name : str
        The scheme's name in the scenario (``schemes.<name>``), e.g. ``rr5``.
    kind : str
        What runs it: a built-in kind (``round_robin``), an entry point or an import path
        ``package.module:Class`` ([`cosim.registry`][cosim.registry]).
    params : Mapping[str, Any]
        Its parameters, validated and with their defaults filled in.

    Examples
    --------
    >>> from cosim import load_scenario
    >>> load_scenario("scenarios/n30.yaml").scheme("rr5")
    SchemeSpec(name='rr5', kind='round_robin', params={'subslots': 5})
    """

    name: str
    kind: str
    params: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Metrics:
    """Failure-rate thresholds (paper Sec. IV-C) and CCDF histogram bins."""

    x_threshold_m: float = 0.68
    theta_threshold_rad: float = 0.17278759594743862
    histogram_bins: int = 120
    histogram_range_log10: tuple[float, float] = (-4.0, 3.0)
    fallen_cost: float = 1000.0

    def validate(self, p: str) -> None:
        check(self.x_threshold_m > 0, f"{p}.x_threshold_m", "must be > 0")
        check(self.theta_threshold_rad > 0, f"{p}.theta_threshold_rad", "must be > 0")
        check(self.histogram_bins >= 1, f"{p}.histogram_bins", "must be >= 1")
        check(self.fallen_cost > 0, f"{p}.fallen_cost", "must be > 0")
        lo, hi = self.histogram_range_log10
        check(lo < hi, f"{p}.histogram_range_log10", "must be [low, high] with low < high")
