"""The scenario: every number of a simulation, read from one YAML file.

A scenario file mirrors the system model section by section (deployment, channel,
radio, traffic, plant, schemes, metrics). [`load_scenario`][cosim.scenario.load_scenario] reads it,
applies ``--set key=value`` overrides, checks every key against the dataclasses below and
returns a frozen [`Scenario`][cosim.scenario.Scenario]. Anything wrong raises
[`ScenarioError`][cosim.scenario.ScenarioError], which names the file, the dotted key and what is
wrong, so the CLI can print one line and exit with code 2.
"""

from __future__ import annotations

import dataclasses
import math
import os
import typing
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

from cosim import limits, yamlfile
from cosim.paths import name_problem
from cosim.schema import Bound, FieldError, Thresholds, check, coerce
from cosim.yamlfile import InputError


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
class Deployment:
    """Factory hall and subnetwork placement (paper Table I, docs/model.md#deployment)."""

    subnetworks: int = 30
    area_m: tuple[float, float] = (20.0, 20.0)
    radius_m: float = 2.0
    min_ap_distance_m: float = 2.0
    sensor_distance_m: tuple[float, float] = (0.5, 2.0)
    placement_attempts: int = 20000
    mobility: Mobility = Mobility()

    def validate(self, p: str) -> None:
        check(self.subnetworks >= 1, f"{p}.subnetworks", "must be >= 1")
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
    fading_generator: Literal["counter", "stream"] = "counter"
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


@dataclass(frozen=True)
class Interference:
    """How the medium sums the interference (docs/model.md#sparse-interference): ``dense``
    (every transmitter at every receiver, today's medium), ``sparse`` (each receiver keeps the
    ``neighbours`` strongest interferers by large-scale gain whose gain times P_max is at least
    ``cutoff_db`` relative to the noise floor, the rest as a background at the slot's mean
    power) or ``auto`` (the cheaper of the two for the scenario:
    [`cosim.neighbours.medium_choice`][cosim.neighbours.medium_choice])."""

    medium: Literal["dense", "sparse", "auto"] = "dense"
    cutoff_db: float = -30.0
    neighbours: int = 128

    def validate(self, p: str) -> None:
        check(-200 <= self.cutoff_db <= 100, f"{p}.cutoff_db",
               "must be in [-200, 100] dB relative to the noise floor")
        check(1 <= self.neighbours <= 10_000, f"{p}.neighbours", "must be in [1, 10000]")


@dataclass(frozen=True)
class Radio:
    """Shared uplink band (paper eq. (5), Table I), split into ``subbands`` = K equal
    sub-bands of ``bandwidth_hz`` / K each (K = 1: the paper's single shared band).
    ``link_model``: ``shannon`` (a slot drains B log2(1 + SINR) T bits, eq. (6)) or
    ``finite_blocklength`` (the same schedule, each packet then received with probability
    1 - epsilon of the normal approximation: cosim/kernels/link.py, docs/short-packets.md)."""

    bandwidth_hz: float = 3e6
    noise_figure_db: float = 10.0
    temperature_k: float = 290.0
    p_max_dbm: float = 0.0
    subbands: int = 1
    link_model: Literal["shannon", "finite_blocklength"] = "shannon"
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


def _square(m: Any, n: int) -> bool:
    return len(m) == n and all(len(r) == n for r in m)


def _shaped(m: Any, rows: int, cols: int) -> bool:
    return len(m) == rows and all(len(r) == cols for r in m)


Matrix = tuple[tuple[float, ...], ...]
PerState = float | tuple[float, ...]
"""A number for every state (or input), or a list with one number each."""

CARTPOLE_A_C: Matrix = ((0.0, 1.0, 0.0, 0.0), (0.0, 0.0, -1.78, 0.0), (0.0, 0.0, 0.0, 1.0),
                        (0.0, 0.0, 106.91, 0.0))
"""The linearised cart-pole of the paper's eq. (13), continuous time (docs/model.md)."""
CARTPOLE_B_C: Matrix = ((0.0,), (1.97,), (0.0,), (-18.18,))
CARTPOLE_STATES = ("x", "x_dot", "theta", "theta_dot")
"""The cart-pole's states: cart position (m), velocity, pole angle (rad), angular velocity;
the names a 4-state plant gets when ``states`` is not given."""


@dataclass(frozen=True)
class CartPole:
    """The nonlinear cart-pole's constants (``plant.dynamics: nonlinear_cartpole``): gym's
    cart-pole as the authors' CADIC code sets it (System_Environments/control_env.py,
    class CartPole: masscart 0.5 kg, masspole 0.1 kg, ``length`` the half pole length, 0.1
    or 0.05 m, gravity 9.8 m/s^2)."""

    masscart_kg: float = 0.5
    masspole_kg: float = 0.1
    half_length_m: float = 0.1
    gravity_mps2: float = 9.8

    def validate(self, p: str) -> None:
        for key in ("masscart_kg", "masspole_kg", "half_length_m", "gravity_mps2"):
            check(getattr(self, key) > 0, f"{p}.{key}", "must be > 0")

    def linearised(self) -> tuple[Matrix, Matrix]:
        """(A_c, B_c) of the equations of
        [`cosim.kernels.plant.cartpole_step`][cosim.kernels.plant.cartpole_step] about the upright
        rest (theta = 0, no velocities, no force): with M = m_c + m_p and d = l (4/3 - m_p / M),
        theta'' = (g theta - F / M) / d and x'' = F / M - m_p l theta'' / M."""
        mc, mp, length, g = (self.masscart_kg, self.masspole_kg, self.half_length_m,
                             self.gravity_mps2)
        total = mc + mp
        den = length * (4.0 / 3.0 - mp / total)
        a_c = ((0.0, 1.0, 0.0, 0.0), (0.0, 0.0, -mp * length * g / (total * den), 0.0),
               (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, g / den, 0.0))
        b_c = ((0.0,), (1.0 / total + mp * length / (total * total * den),), (0.0,),
               (-1.0 / (total * den),))
        return a_c, b_c


@dataclass(frozen=True)
class Plant:
    """The controlled plant, its LQR controller, its noises and its failure thresholds.

    Any linear plant x(t+1) = A x(t) + B u(t) + w(t) of n states and m inputs: continuous
    ``A_c`` (n x n), ``B_c`` (n x m) discretised at the 1 ms step (``discretisation``), or the
    discrete ``A``, ``B`` themselves; cost weights ``Q`` (n x n), ``R`` (m x m); the gain of
    u = -K x from ``dlqr`` (on A, B), ``lqr`` (on A_c, B_c) or ``given`` as ``K`` (m x n).
    Without matrices it is the paper's cart-pole. ``states`` names the states (a 4-state
    plant defaults to the cart-pole's names x, x_dot, theta, theta_dot; others to s0, s1,
    ...); ``failure`` maps state names to |state| thresholds (docs/model.md#failure);
    ``initial_state_spread``, ``measurement_noise``, ``process_noise_std`` and
    ``state_bound`` take one number for every state or a list of n, ``force_bound`` one for
    every input or a list of m. ``wrap_angle`` wraps the state named ``theta``.
    ``dynamics: nonlinear_cartpole`` steps gym's nonlinear cart-pole instead (constants in
    ``cartpole``; A_c, B_c are then its linearisation, which the gain is computed on)."""

    A_c: Matrix = ()
    B_c: Matrix = ()
    A: Matrix = ()
    B: Matrix = ()
    Q: Matrix = (
        (1.0, 0.0, 0.0, 0.0),
        (0.0, 10.0, 0.0, 0.0),
        (0.0, 0.0, 10.0, 0.0),
        (0.0, 0.0, 0.0, 100.0),
    )
    R: Matrix = ((0.1,),)
    discretisation: Literal["euler", "zoh"] = "euler"
    gain: Literal["dlqr", "lqr", "given"] = "dlqr"
    K: Matrix = ()
    states: tuple[str, ...] = ()
    failure: Thresholds = Thresholds()
    initial_state_spread: PerState = 0.2
    measurement_noise: PerState = 0.05
    process_noise_std: PerState = 0.0
    state_bound: tuple[Bound, ...] | Bound = (Bound(100.0), Bound(1000.0), Bound(1000.0),
                                             Bound(1000.0))
    force_bound: PerState = 1000.0
    wrap_angle: bool = False
    control_delay_ms: int = 0
    dynamics: Literal["linear", "nonlinear_cartpole"] = "linear"
    cartpole: CartPole = CartPole()

    def __post_init__(self) -> None:
        if self.dynamics == "nonlinear_cartpole" and not self.A_c and not self.A:
            a_c, b_c = self.cartpole.linearised()  # the gain's model: the linearisation
            object.__setattr__(self, "A_c", a_c)
            object.__setattr__(self, "B_c", b_c)
        elif not self.A_c and not self.A:  # no model given: the paper's cart-pole
            object.__setattr__(self, "A_c", CARTPOLE_A_C)
            if not self.B_c:
                object.__setattr__(self, "B_c", CARTPOLE_B_C)

    @property
    def continuous(self) -> bool:
        """Whether the model is given in continuous time (A_c, B_c)."""
        return not self.A

    @property
    def n_states(self) -> int:
        return len(self.A_c) if self.continuous else len(self.A)

    @property
    def n_inputs(self) -> int:
        b = self.B_c if self.continuous else self.B
        return len(b[0]) if b and b[0] else 0

    @property
    def state_names(self) -> tuple[str, ...]:
        n = self.n_states
        if self.states:
            return self.states
        return CARTPOLE_STATES if n == 4 else tuple(f"s{i}" for i in range(n))

    def per_state(self, name: str) -> tuple[float, ...]:
        """The value of the per-state key ``name`` for each of the n states."""
        v = getattr(self, name)
        return tuple(v) if isinstance(v, tuple) else (float(v),) * self.n_states

    def per_input(self, name: str) -> tuple[float, ...]:
        v = getattr(self, name)
        return tuple(v) if isinstance(v, tuple) else (float(v),) * self.n_inputs

    def failure_thresholds(self, metrics: Metrics) -> tuple[tuple[str, float], ...]:
        """(state, threshold) of each failure test: ``failure``, or for a plant with states
        named x and theta the paper's thresholds of ``metrics`` (Sec. IV-C)."""
        if self.failure:
            return tuple(self.failure)
        names = self.state_names
        if "x" in names and "theta" in names:
            return (("x", metrics.x_threshold_m), ("theta", metrics.theta_threshold_rad))
        return ()

    def validate(self, p: str) -> None:
        check(not (self.A and self.A_c), f"{p}.A",
              "give the continuous A_c, B_c or the discrete A, B, not both")
        if self.dynamics == "nonlinear_cartpole":
            a_c, b_c = self.cartpole.linearised()
            check(self.A_c == a_c and self.B_c == b_c, f"{p}.A_c",
                  "the nonlinear cart-pole's A_c, B_c are its linearisation (from "
                  "plant.cartpole); leave them out")
            check(self.state_names == CARTPOLE_STATES, f"{p}.states",
                  f"the nonlinear cart-pole's states are {', '.join(CARTPOLE_STATES)}")
        a_key, b_key = ("A_c", "B_c") if self.continuous else ("A", "B")
        a, b = getattr(self, a_key), getattr(self, b_key)
        n = len(a)
        check(n >= 1 and _square(a, n), f"{p}.{a_key}", "must be a square n x n matrix")
        check(n <= MAX_STATES, f"{p}.{a_key}", f"at most {MAX_STATES} states")
        m = len(b[0]) if b and b[0] else 0
        check(len(b) == n and m >= 1 and _shaped(b, n, m), f"{p}.{b_key}",
              f"must be a {n} x m matrix (one row per state of {a_key}, m >= 1 inputs)")
        check(m <= MAX_INPUTS, f"{p}.{b_key}", f"at most {MAX_INPUTS} inputs")
        check(_square(self.Q, n), f"{p}.Q", f"must be a {n} x {n} matrix (the plant has {n} "
              "states)")
        check(_square(self.R, m), f"{p}.R", f"must be a {m} x {m} matrix (the plant has {m} "
              f"input{'s' if m > 1 else ''})")
        if self.gain == "given":
            check(_shaped(self.K, m, n), f"{p}.K", f"gain: given needs K, a {m} x {n} matrix")
        else:
            check(not self.K, f"{p}.K", "K is read only with gain: given")
        if self.gain == "lqr":
            check(self.continuous, f"{p}.gain", "lqr needs the continuous A_c, B_c")
        check(self.discretisation == "euler" or self.continuous, f"{p}.discretisation",
              "the discrete A, B need no discretisation")
        names = self.state_names
        check(len(names) == n, f"{p}.states", f"must name the {n} states")
        check(len(set(names)) == n and all(s.isidentifier() for s in names), f"{p}.states",
              "must be different names (letters, digits, underscores)")
        for name, _ in self.failure:
            check(name in names, f"{p}.failure.{name}",
                  f"no such state (states: {', '.join(names)})")
        check(all(v > 0 for _, v in self.failure), f"{p}.failure", "thresholds must be > 0")
        for key in ("initial_state_spread", "measurement_noise", "process_noise_std"):
            v = getattr(self, key)
            check(not isinstance(v, tuple) or len(v) == n, f"{p}.{key}",
                  f"must be one number or a list of {n} (one per state)")
            check(all(x >= 0 for x in self.per_state(key)), f"{p}.{key}", "must be >= 0")
        check(not isinstance(self.state_bound, tuple) or len(self.state_bound) == n,
              f"{p}.state_bound", f"must be one bound or a list of {n} (one per state)")
        check(all(b > 0 for b in self.per_state("state_bound")), f"{p}.state_bound",
              "bounds must be > 0")
        check(not isinstance(self.force_bound, tuple) or len(self.force_bound) == m,
              f"{p}.force_bound", f"must be one bound or a list of {m} (one per input)")
        check(all(b > 0 for b in self.per_input("force_bound")), f"{p}.force_bound",
              "must be > 0")
        check(not self.wrap_angle or "theta" in names, f"{p}.wrap_angle",
              "wraps the state named theta; the plant has none")
        check(0 <= self.control_delay_ms <= 1000, f"{p}.control_delay_ms",
               "must be a whole number of ms in [0, 1000] (0: the paper's loop)")
        from cosim.plant import lqr_problem  # late: the plant module imports this one

        problem = lqr_problem(self)
        if problem is not None:
            raise FieldError(f"{p}.{problem[0]}", problem[1])


MAX_STATES = 16
"""More states than this is no plant a sensor packet carries (the kernels loop over them)."""
MAX_INPUTS = 8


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
    deployment: Deployment
    channel: Channel
    radio: Radio
    traffic: Traffic
    plant: Plant
    metrics: Metrics
    schemes: tuple[SchemeSpec, ...]
    source: str = "<scenario>"

    def scheme(self, name: str) -> SchemeSpec:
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
        raise ScenarioError(self.source, "schemes", f"no scheme {name!r} (has: {known})")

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
        """[`to_dict`][cosim.scenario.Scenario.to_dict] less the keys of
        [`LATER_KEYS`][cosim.scenario.LATER_KEYS] that hold the value they had before the key
        existed, and the keys of [`RENAMED_KEYS`][cosim.scenario.RENAMED_KEYS] under their old
        names: what identifies a model across cosim versions (a study or a sweep store made
        before a key existed is the same model at its old value)."""
        out = self.to_dict()
        unread = [k for k, rule in UNREAD_KEYS.items() if rule(out)]
        for sec, key in unread:
            out[sec].pop(key, None)
        for (sec, key), before in LATER_KEYS.items():
            if out.get(sec, {}).get(key) == before:
                del out[sec][key]
        for (sec, key), old in RENAMED_KEYS.items():
            out[sec][old] = out[sec].pop(key)
        return out


def _plain(v: Any) -> Any:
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
    ("radio", "interference"): _plain(dataclasses.asdict(Interference())),  # the dense sum
    ("channel", "fading_generator"): "stream",
    ("deployment", "mobility"): _plain(dataclasses.asdict(Mobility())),
    # before any linear plant: the cart-pole given by A_c, B_c, its gain computed
    ("plant", "A"): [], ("plant", "B"): [], ("plant", "K"): [], ("plant", "states"): [],
    ("plant", "failure"): {},
    ("plant", "dynamics"): "linear",  # before the nonlinear cart-pole
    ("plant", "cartpole"): _plain(dataclasses.asdict(CartPole())),
}
"""Scenario keys added after results were stored, and the model they had before (``radio.subbands``:
1 is the single shared band; ``channel.fading_generator``: block and AR(1) fading were drawn
from numpy streams; ``deployment.mobility``: static))."""


def _moving(d: dict[str, Any]) -> bool:
    return d["deployment"]["mobility"]["model"] != "static"


def _mapped(d: dict[str, Any]) -> bool:
    """A static hall whose shadowing comes from the FFT map: the sparse medium beyond 500
    subnetworks (cosim/neighbours.py, ``CHOLESKY_MAX``)."""
    return d["radio"]["interference"]["medium"] != "dense" and d["deployment"]["subnetworks"] > 500


UNREAD_KEYS: dict[tuple[str, str], Callable[[dict[str, Any]], bool]] = {
    ("channel", "fading_generator"):
        lambda d: d["channel"]["fading_model"] == "static" and not _moving(d),
    ("channel", "shadowing_grid_m"): lambda d: not _moving(d) and not _mapped(d),
}
"""Keys the model does not read in some scenarios (predicate on
[`Scenario.to_dict`][cosim.scenario.Scenario.to_dict]):
[`Scenario.model_dict`][cosim.scenario.Scenario.model_dict] leaves them out there, so they change no
identity (a static channel draws no fading over time, whatever its generator)."""


_SECTIONS: dict[str, type] = {
    "deployment": Deployment,
    "channel": Channel,
    "radio": Radio,
    "traffic": Traffic,
    "plant": Plant,
    "metrics": Metrics,
}
_TOP = {"name": str, "episodes": int, "horizon_steps": int, "seed": int}


def _build(cls: type, data: Any, prefix: str) -> Any:
    check(isinstance(data, Mapping), prefix, "must be a mapping of keys to values")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    for k in data:
        check(k in names, f"{prefix}.{k}", f"unknown key (known: {', '.join(sorted(names))})")
    kwargs = {k: _build(hints[k], v, f"{prefix}.{k}") if dataclasses.is_dataclass(hints[k])
              else coerce(v, hints[k], f"{prefix}.{k}") for k, v in data.items()}
    obj = cls(**kwargs)
    obj.validate(prefix)
    return obj


def _parse_schemes(data: Any) -> tuple[SchemeSpec, ...]:
    # late, for import time only (the schemes pull in numba and scipy; they do not import
    # this module, so there is no circle): building the CLI parser loads no engine
    from cosim.registry import PluginError
    from cosim.schemes import scheme_class

    check(isinstance(data, Mapping) and len(data) > 0, "schemes",
           "must be a non-empty mapping of scheme name to its parameters")
    specs = []
    for name, params in data.items():
        key = f"schemes.{name}"
        check(isinstance(name, str) and name.replace("_", "").isalnum(), key,
               "scheme names are letters, digits and underscores")
        params = {} if params is None else params
        check(isinstance(params, Mapping), key, "must be a mapping of parameters")
        params = dict(params)
        kind = params.pop("kind", name)
        try:  # a built-in, an installed plugin or an import path (cosim/registry.py)
            cls = scheme_class(kind)
        except PluginError as exc:
            raise FieldError(f"{key}.kind", exc.message) from None
        validated = cls.validate_params(params, key)
        specs.append(SchemeSpec(name=name, kind=kind, params=validated))
    return tuple(specs)


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``section.key=value`` and read the value as a YAML scalar or list."""
    if "=" not in text:
        raise FieldError(text, "an override must look like section.key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise FieldError(text, "an override must look like section.key=value")
    try:
        value = yamlfile.parse_yaml(raw, "--set", "value") if raw.strip() else ""
    except InputError as exc:
        raise FieldError(key, f"cannot read value {raw!r}: {exc.message}") from None
    return key, value


def _apply_override(data: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    node = data
    for part in parts[:-1]:
        nxt = node.get(part)
        if nxt is None:
            nxt = node[part] = {}
        check(isinstance(nxt, dict), key, f"{part!r} is not a section")
        node = nxt
    node[parts[-1]] = value


def scenario_from_dict(data: Any, source: str = "<scenario>",
                       overrides: Sequence[str] = ()) -> Scenario:
    """Validate plain data (as read from YAML) into a [`Scenario`][cosim.scenario.Scenario]."""
    try:
        check(isinstance(data, Mapping), "<top>", "the file must hold a mapping of sections")
        check(not isinstance(overrides, str | bytes), "overrides",
               f"must be a list of section.key=value strings, not one string (give "
               f"[{overrides!r}])")
        data = _deepcopy(data)
        for text in overrides:
            _apply_override(data, *parse_override(text))
        allowed = set(_TOP) | set(_SECTIONS) | {"schemes"}
        for k in data:
            check(k in allowed, str(k), f"unknown key (known: {', '.join(sorted(allowed))})")
        top: dict[str, Any] = {}
        for k, tp in _TOP.items():
            check(k in data, k, "is required")
            top[k] = coerce(data[k], tp, k)
        check(top["episodes"] >= 1, "episodes", "must be >= 1")
        check(top["horizon_steps"] >= 1, "horizon_steps", "must be >= 1")
        check(top["seed"] >= 0, "seed", "must be >= 0")
        problem = name_problem(top["name"])  # it becomes part of output paths
        check(problem is None, "name", str(problem))
        _legacy_fading_model(data)
        _legacy_step_lengths(data)
        _legacy_key_names(data, source)
        sections = {k: _build(cls, data.get(k, {}) or {}, k) for k, cls in _SECTIONS.items()}
        check("schemes" in data, "schemes", "is required")
        schemes = _parse_schemes(data["schemes"])
    except FieldError as exc:
        raise ScenarioError(source, exc.key, exc.message) from None
    return Scenario(**top, **sections, schemes=schemes, source=source)


def _legacy_fading_model(data: dict[str, Any]) -> None:
    """Scenarios saved before ``channel.fading_model`` existed gave block fading by a
    coherence time alone: ``fading_coherence_ms: k > 0`` without a model means ``block``."""
    ch = data.get("channel")
    if isinstance(ch, dict) and "fading_model" not in ch:
        k = ch.get("fading_coherence_ms", 0)
        if isinstance(k, int) and not isinstance(k, bool) and k > 0:
            ch["fading_model"] = "block"


from cosim.timing import TTI_MS  # noqa: E402 - re-exported: the 1 ms TTI and plant step

_REMOVED_STEP_KEYS = {("radio", "tti_ms"): "the TTI", ("plant", "sampling_ms"): "the plant step"}


def _legacy_step_lengths(data: dict[str, Any]) -> None:
    """``radio.tti_ms`` and ``plant.sampling_ms`` are gone (both are the fixed 1 ms,
    [`TTI_MS`][cosim.timing.TTI_MS]). Files saved with them (``results/*/scenario.yaml``) still load
    when the value is 1; any other value is refused with the reason."""
    for (sec, key), what in _REMOVED_STEP_KEYS.items():
        node = data.get(sec)
        if isinstance(node, dict) and key in node:
            v = node.pop(key)
            check(v == TTI_MS and not isinstance(v, bool), f"{sec}.{key}",
                   f"{what} is the fixed 1 ms of the model (numerology 0; the key is gone and "
                   f"only 1 is accepted from old files): a shorter TTI is a scheme's "
                   f"sub-slots, e.g. round_robin subslots")


RENAMED_KEYS: dict[tuple[str, str], str] = {("metrics", "fallen_cost"): "diverged_cost"}
"""Scenario keys that had another name before, and that name: (section, key) -> old key.
Files with the old name are read until cosim 0.3 (``_legacy_key_names``), and
[`Scenario.model_dict`][cosim.scenario.Scenario.model_dict] spells the identity of a model with it,
so studies and sweep stores made before the rename are the same model."""


def _legacy_key_names(data: dict[str, Any], source: str) -> None:
    """Deprecated, read until cosim 0.3: a key under its old name
    ([`RENAMED_KEYS`][cosim.scenario.RENAMED_KEYS], ``metrics.diverged_cost``, now
    ``metrics.fallen_cost``) is read as the new one, with a ``DeprecationWarning``; a file (or
    ``--set``) giving both names is refused."""
    for (sec, key), old in RENAMED_KEYS.items():
        node = data.get(sec)
        if not (isinstance(node, dict) and old in node):
            continue
        check(key not in node, f"{sec}.{old}",
              f"is the old name of {sec}.{key}; give {sec}.{key} only")
        warnings.warn(f"{source}: {sec}.{old} is deprecated (read until cosim 0.3); "
                      f"it is now {sec}.{key}", DeprecationWarning, stacklevel=4)
        node[key] = node.pop(old)


def _deepcopy(v: Any) -> Any:
    if isinstance(v, Mapping):
        return {k: _deepcopy(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_deepcopy(x) for x in v]
    return v


LIMITS = limits.SCENARIO
"""Upper bounds of the sizes that set a simulation's time and memory (declared in
[`cosim.limits.SCENARIO`][cosim.limits.SCENARIO])."""

MAX_WORK = limits.MAX_WORK
"""Upper bound of episodes x horizon_steps x subnetworks x links per receiver
([`cosim.limits.MAX_WORK`][cosim.limits.MAX_WORK])."""


def read_yaml(path: str | os.PathLike[str]) -> Any:
    """The YAML document of a scenario file, read by cosim's one YAML reader
    ([`cosim.yamlfile.read_yaml`][cosim.yamlfile.read_yaml]: size, UTF-8, duplicate keys, alias
    bombs); refusals are [`ScenarioError`][cosim.scenario.ScenarioError] naming the file and
    line."""
    return yamlfile.read_yaml(path, "scenario", ScenarioError)


def missing_defaults(data: Any) -> list[str]:
    """Dotted keys of the model sections that ``data`` leaves out (filled with the
    dataclasses' defaults); a missing section counts as one key. Keys that only say "not
    used" when absent (the discrete A, B beside A_c, B_c; K without ``gain: given``; state
    names; the plant's own failure tests) are not listed."""
    if not isinstance(data, Mapping):
        return []
    out = []
    for sec, cls in _SECTIONS.items():
        given = data.get(sec)
        if not given:
            out.append(sec)
        elif isinstance(given, Mapping):
            out += [f"{sec}.{f.name}" for f in dataclasses.fields(cls) if f.name not in given
                    and RENAMED_KEYS.get((sec, f.name)) not in given]  # an old name gives it
    plant = data.get("plant")
    plant = plant if isinstance(plant, Mapping) else {}
    unused = {"plant.A", "plant.B", "plant.K", "plant.states", "plant.failure",
              "plant.dynamics"}
    if plant.get("dynamics") == "nonlinear_cartpole":  # A_c, B_c: its linearisation
        unused |= {"plant.A_c", "plant.B_c"}
    else:
        unused.add("plant.cartpole")
    if "A" in plant:  # a discrete model: no continuous one to default
        unused |= {"plant.A_c", "plant.B_c", "plant.discretisation"}
    if "failure" in plant:  # the failure tests are the plant's, not the cart-pole's
        unused |= {"metrics.x_threshold_m", "metrics.theta_threshold_rad"}
    return [key for key in out if key not in unused]


def check_limits(scenario: Scenario) -> None:
    """Refuse sizes beyond [`LIMITS`][cosim.scenario.LIMITS] and
    [`MAX_WORK`][cosim.scenario.MAX_WORK] ([`ScenarioError`][cosim.scenario.ScenarioError])."""
    for key, top in LIMITS.items():
        obj: Any = scenario
        for part in key.split("."):
            obj = getattr(obj, part)
        if obj > top:
            raise ScenarioError(scenario.source, key, f"{obj} is beyond cosim's limit of {top}")
    from cosim.neighbours import medium_choice, slots  # late: it imports this module

    n = scenario.deployment.subnetworks
    medium = medium_choice(scenario)[0]
    links = slots(scenario) if medium == "sparse" else n
    work = float(scenario.episodes) * scenario.horizon_steps * n * links
    if work > MAX_WORK:
        raise ScenarioError(scenario.source, "episodes", f"episodes x horizon_steps x "
                            f"subnetworks x links per receiver ({medium} medium) = {work:.3g} is "
                            f"beyond cosim's limit of {MAX_WORK:.0e} (years of computing)")


def load_scenario(path: str | os.PathLike[str], overrides: Sequence[str] = (),
                  on_defaults: Callable[[str, list[str]], None] | None = None) -> Scenario:
    """Read, override and validate a scenario YAML file.

    ``overrides`` are ``section.key=value`` strings (the CLI's ``--set``), applied
    before validation so they are checked like the file itself. Keys the file (with the
    overrides) leaves out take the dataclasses' defaults; ``on_defaults(source, keys)`` is
    then called with their dotted names (the CLI notes them on stderr; the resolved
    scenario, ``to_dict``, records their values). Files that are too big, not UTF-8, hold
    duplicate keys or alias bombs, or ask for sizes beyond [`LIMITS`][cosim.scenario.LIMITS], are
    refused.

    Parameters
    ----------
    path : str or os.PathLike
        The scenario file (e.g. ``scenarios/n30.yaml``).
    overrides : Sequence[str], optional
        ``section.key=value`` strings, each value read as YAML (``horizon_steps=200``,
        ``schemes.mine.kind=numpy_cica``); applied in order.
    on_defaults : callable, optional
        Called as ``on_defaults(source, keys)`` when keys were left to their defaults.

    Returns
    -------
    Scenario
        The validated scenario, frozen.

    Raises
    ------
    ScenarioError
        The file cannot be read (missing, a folder, too big, not UTF-8), is not valid YAML,
        or a key is unknown, of the wrong type, out of range or inconsistent with another
        (also for an override); the message names the file and the key.

    See Also
    --------
    cosim.engine.simulate : run one of its schemes.

    Examples
    --------
    >>> from cosim import load_scenario
    >>> sc = load_scenario("scenarios/n30.yaml",
    ...                    overrides=["episodes=2", "traffic.buffer_packets=2"])
    >>> sc.episodes, sc.traffic.buffer_packets
    (2, 2)
    >>> sc.scheme("cica").params
    {'k': 0.12, 'eta0': 56.0, 'cost_source': 'plant'}
    """
    source = str(path)
    data = read_yaml(path)
    scenario = scenario_from_dict(data, source=source, overrides=overrides)
    check_limits(scenario)
    if on_defaults is not None:
        applied = _deepcopy(data)
        try:
            for text in overrides:
                _apply_override(applied, *parse_override(text))
        except FieldError:  # pragma: no cover - scenario_from_dict has refused it already
            applied = data
        missing = missing_defaults(applied)
        if missing:
            on_defaults(source, missing)
    return scenario


def with_changes(scenario: Scenario, overrides: Sequence[str]) -> Scenario:
    """A copy of ``scenario`` with ``section.key=value`` overrides applied and checked."""
    return scenario_from_dict(scenario.to_dict(), source=scenario.source, overrides=overrides)
