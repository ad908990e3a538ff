"""A plain reference model of the co-simulation, one millisecond at a time, one plant at a time.

Written from the paper's equations (conference.tex, eqs. (1)-(5), (10)) and the timeline that
``cosim/engine.py`` documents, with nothing shared with ``cosim/kernels`` or the engine:

* plant (eq. (1)):   x(t) = A x(t-1) + B u(t-1) + w(t-1), each component clipped to its bound,
                     the angle optionally wrapped into [-pi, pi); A, B from A_c, B_c by forward
                     Euler or by the exact zero-order hold (a matrix exponential), K from the
                     discrete (or continuous) Riccati equation solved by scipy;
* control (eq. (2)): u = -K x~, clipped, from the newest packet delivered in TTI t (delay 0:
                     applied over [t, t+1)) or in TTI t - d (delay d >= 1, applied at ms t
                     before the cost); held otherwise;
* traffic:           every T ms (per-plant phase) the sensed state x(t) + U[-a, a] noise joins a
                     FIFO buffer of L packets; a full buffer drops its oldest packet;
* radio (eq. (4)):   SINR_n = p_n g_nn / (sum_{m != n transmitting} p_m g_mn + k T B F), the
                     rate B log2(1 + SINR), and B log2(1 + SINR) x slot duration bits drained
                     oldest packet first (eq. (5)); round robin: sub-slot j of TTI t belongs to
                     subnetwork (t I + j) mod N alone, for 1/I ms;
* schemes:           no interference (Pmax, noise only), fixed power, round robin, CICA
                     Pmax / (1 + exp(-k (eta - eta0))) on the newest cost before the TTI
                     (eta(t-1) for d = 0, eta(t) for d >= 1; eta(-1) = x(0)'Q x(0)), and MPR,
                     whose powers the caller supplies (``powers``, e.g. from the engine's trace);
* cost and metrics:  eta(t) = x'Qx + u'Ru, its mean, the threshold exceedances, log10
                     histograms of |x| and |theta|, SINR in dB per transmission, age t - t_sample
                     of every new force, generated / delivered / dropped packets.

The random numbers are re-drawn here from the documented streams of :mod:`cosim.rng`
(``generator(seed, episode, stream)``): the initial state, the measurement noise (one
``uniform`` per step, 4 x N), the process noise (``normal`` in chunks of 250 steps), the channel
(the LOS draws, the shadowing field, the static Rayleigh fading) and the AR(1)/block fading
(complex normals in chunks of 16 TTIs with ``fading_generator: stream``; with ``counter``
the counter-based words of :mod:`tests.reference.counter`, written out in plain Python).
Only the deployment (the positions of APs and sensors)
is taken from :func:`cosim.episodes.draw_setup`.

The finite-blocklength link (``radio.link_model: finite_blocklength``, docs/short-packets.md):
the slot's bits are scheduled as above; each packet is one codeword over the segments it was
sent in, each segment taking the share (its bits / the slot's bits) of the slot's channel uses
n = B T and of its sums n C and n V (over the sub-bands with K > 1); when its last bit is sent,
epsilon = Q((n C - b + log2(n) / 2) / sqrt(n V)) (Polyanskiy, Poor and Verdu 2010) and one
uniform u of the LINK_ERROR counter words at counter ((t I + j) N + i) L + k (k-th completion
in the slot) decides: u < epsilon loses it (back to b bits at the head, the slot ends).

The downlink over the air (``radio.downlink: over_the_air``, docs/model.md#downlink): the uplink
has the first 1 - s of the TTI (s = ``radio.downlink_share``); then every plant whose uplink
delivered a sample in TTI t gets its command of b_dl bits from its access point in the last s
of the TTI, on the uplink's sub-bands, at the fixed access-point power (``radio.downlink_power:
uplink``: the largest power its sensor used in the TTI's sub-slots, at most the fixed one)
split evenly over them.
The actuator stands where the sensor is, so access point m reaches actuator i through the
channel of the pair (sensor i, access point m): g[i, m], the uplink's gain of that pair
(reciprocity). SINR_i,k = p_i,k g[i, i, k] / (sum over the other sending access points m on k
of p_m,k g[i, m, k] + noise); n = sum over its sub-bands of B_k s Ts, n C and n V the sums;
received when n C >= b_dl (Shannon) or when the uniform of counter t N + i of the episode's
DOWNLINK_ERROR words is >= epsilon (finite blocklength). A lost command: the actuator keeps its
force. Ages of information after each TTI's decision: t - (sampling time of the newest sample
the controller holds) and t - (sampling time of the sample behind the actuator's force), both
from 0 before the first.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg
from scipy.special import j0

from cosim.episodes import draw_setup
from cosim.rng import Stream, counter_keys, generator
from cosim.scenario import Scenario
from tests.reference import counter, moving

BOLTZMANN = 1.380649e-23  # J/K
TS = 1e-3  # the plant step and TTI, s


# ---- plant -------------------------------------------------------------------------------
def plant_matrices(sc: Scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                           np.ndarray]:
    """(A [n, n], B [n, m], Q, R [m, m], K [m, n]) of the 1 ms step: the scenario's discrete
    A, B, or Euler A = I + A_c Ts or the zero-order hold (expm of [[A_c, B_c], [0, 0]] Ts);
    K given, or from the discrete Riccati equation of (A, B) (K = (R + B'PB)^-1 B'PA) or
    the continuous one of (A_c, B_c) (K = R^-1 B'P)."""
    p = sc.plant
    q, r = np.array(p.Q, float), np.array(p.R, float)
    if p.A:  # discrete
        a, b = np.array(p.A, float), np.array(p.B, float)
        ac = bc = None
    else:
        ac, bc = np.array(p.A_c, float), np.array(p.B_c, float)
        if p.dynamics in PLUGIN_PLANTS:  # the plugin's linearisation, written again here
            ac, bc = dc_motor_linearised(p.parameters)
        nx, nu = bc.shape
        if p.discretisation == "euler":
            a, b = np.eye(nx) + ac * TS, bc * TS
        else:
            m = np.zeros((nx + nu, nx + nu))
            m[:nx, :nx], m[:nx, nx:] = ac, bc
            e = scipy.linalg.expm(m * TS)
            a, b = e[:nx, :nx], e[:nx, nx:]
    if p.gain == "given":
        k = np.array(p.K, float)
    elif p.gain == "dlqr":
        s = scipy.linalg.solve_discrete_are(a, b, q, r)
        k = np.linalg.solve(r + b.T @ s @ b, b.T @ s @ a)
    else:
        s = scipy.linalg.solve_continuous_are(ac, bc, q, r)
        k = np.linalg.solve(r, bc.T @ s)
    return a, b, q, r, k


def cartpole_euler(state: np.ndarray, force: float, c: Any) -> np.ndarray:
    """One forward-Euler step (tau = 1 ms) of the cart-pole's equations of motion (Barto,
    Sutton and Anderson 1983, as gym and the authors' CADIC code write them): the
    accelerations at the current state, then positions from the old velocities."""
    x, v, th, w = state
    total = c.masscart_kg + c.masspole_kg
    ml = c.masspole_kg * c.half_length_m
    temp = (force + ml * w * w * np.sin(th)) / total
    th_acc = (c.gravity_mps2 * np.sin(th) - np.cos(th) * temp) / (
        c.half_length_m * (4.0 / 3.0 - c.masspole_kg * np.cos(th) ** 2 / total))
    x_acc = temp - ml * th_acc * np.cos(th) / total
    return np.array([x + TS * v, v + TS * x_acc, th + TS * w, w + TS * th_acc])


# The DC motor of the example plugin (examples/cosim-mylab, mylab/motor.py), written again from
# its source: the University of Michigan Control Tutorials' "DC Motor Speed: System Modeling"
# (J = 0.01, b = 0.1, K = 0.01, R = 1, L = 0.5) with a Coulomb friction c sign(omega) (0.01).
DC_MOTOR = {"inertia": 0.01, "viscous": 0.1, "coulomb": 0.01, "motor_constant": 0.01,
            "resistance": 1.0, "inductance": 0.5, "step_s": 1e-3}
PLUGIN_PLANTS = ("dc_motor", "dc_motor_numba")


def dc_motor_euler(state: np.ndarray, volts: float, given: Any) -> np.ndarray:
    """One forward-Euler step of J omega' = K i - b omega - c sign(omega),
    L i' = V - R i - K omega."""
    c = {**DC_MOTOR, **dict(given)}
    omega, i = state
    torque = c["motor_constant"] * i - c["viscous"] * omega - c["coulomb"] * np.sign(omega)
    return np.array([omega + c["step_s"] * torque / c["inertia"],
                     i + c["step_s"] * (volts - c["resistance"] * i
                                        - c["motor_constant"] * omega) / c["inductance"]])


def dc_motor_linearised(given: Any) -> tuple[np.ndarray, np.ndarray]:
    """(A_c, B_c) of the motor without the Coulomb term."""
    c = {**DC_MOTOR, **dict(given)}
    j, b, k, r, ell = (c[key] for key in ("inertia", "viscous", "motor_constant", "resistance",
                                           "inductance"))
    return np.array([[-b / j, k / j], [-k / ell, -r / ell]]), np.array([[0.0], [1.0 / ell]])


def state_names(sc: Scenario) -> list[str]:
    """The states' names: the scenario's, else the cart-pole's for 4 states, s0.. else."""
    p = sc.plant
    nx = len(p.A) if p.A else len(p.A_c)
    if p.states:
        return list(p.states)
    return ["x", "x_dot", "theta", "theta_dot"] if nx == 4 else [f"s{i}" for i in range(nx)]


def failure_tests(sc: Scenario) -> list[tuple[int, float]]:
    """(state index, threshold): the plant's ``failure``, else |x| and |theta| (Sec. IV-C)."""
    names, met = state_names(sc), sc.metrics
    pairs = list(sc.plant.failure) or ([("x", met.x_threshold_m),
                                        ("theta", met.theta_threshold_rad)]
                                       if {"x", "theta"} <= set(names) else [])
    return [(names.index(name), thr) for name, thr in pairs]


def per_state(value: Any, count: int) -> np.ndarray:
    """A per-state (or per-input) key as a column [count, 1]: one number or a list."""
    v = np.array(value, float).reshape(-1)
    return (np.full(count, v[0]) if v.size == 1 else v)[:, None]


# ---- channel -----------------------------------------------------------------------------
def channel_gains(sc: Scenario, seed: int, episode: int, sensor: np.ndarray, ap: np.ndarray,
                  stream: Stream = Stream.CHANNEL
                  ) -> tuple[np.ndarray, np.ndarray]:  # static: [n, n] or [n, n, K]
    """(large-scale gain, episode-static gain) g[m, n] from sensor m to AP n: TR 38.901 InF
    path loss (LOS / NLOS = max of LOS, InF-SL, InF-DL), LOS by a Bernoulli draw with
    P_LOS = exp(d ln(1 - r) / d_clutter) or the threshold P_LOS > 0.5, the shadowing
    sigma (1 - e^(-d/dc)) / sqrt(2 (1 + e^(-d/dc))) (Z(a) + Z(b)) with Z a unit Gaussian
    field of correlation e^(-d/dc) at the 2N points, and h ~ CN(0, 1) static fading.
    Draw order of the CHANNEL stream (ACTUATOR_CHANNEL for the placed actuators' links, the
    actuators in the place of the sensors): LOS uniforms, field normals, fading normals."""
    ch = sc.channel
    rng = generator(seed, episode, stream)
    n = len(ap)
    d = np.zeros((n, n))
    for m in range(n):
        for j in range(n):
            d[m, j] = max(float(np.hypot(*(sensor[m] - ap[j]))), ch.min_distance_m)
    p_los = np.exp(d * np.log(1.0 - ch.clutter_density) / ch.clutter_size_m)
    los = rng.random((n, n)) < p_los if ch.los_mode == "random" else p_los > 0.5
    fc = ch.carrier_ghz
    pl_los = 31.84 + 21.5 * np.log10(d) + 19.0 * np.log10(fc)
    pl_nlos = np.maximum(pl_los, np.maximum(33.0 + 25.5 * np.log10(d) + 20.0 * np.log10(fc),
                                            18.6 + 35.7 * np.log10(d) + 20.0 * np.log10(fc)))
    pl = np.where(los, pl_los, pl_nlos)
    pts = np.concatenate([sensor, ap])
    dist = np.array([[np.hypot(*(a - b)) for b in pts] for a in pts])
    cov = np.exp(-dist / ch.shadowing_correlation_m) + 1e-9 * np.eye(2 * n)
    z = np.linalg.cholesky(cov) @ rng.standard_normal(2 * n)
    rho = np.exp(-d / ch.shadowing_correlation_m)
    std = np.where(los, ch.shadowing_std_db_los, ch.shadowing_std_db_nlos)
    shadow = np.zeros((n, n))
    for m in range(n):
        for j in range(n):
            shadow[m, j] = (std[m, j] * (1 - rho[m, j]) / (np.sqrt(2) * np.sqrt(1 + rho[m, j]))
                            * (z[m] + z[n + j]))
    large = 10.0 ** (-(pl + shadow) / 10.0)
    kk = sc.radio.subbands  # K > 1: the large-scale gain common, the fading per sub-band
    links = (n, n) if kk == 1 else (n, n, kk)
    per_band = large if kk == 1 else np.repeat(large[:, :, None], kk, axis=2)
    if ch.fading != "rayleigh":
        return large, per_band
    re, im = rng.standard_normal(links), rng.standard_normal(links)
    return large, per_band * ((re / np.sqrt(2)) ** 2 + (im / np.sqrt(2)) ** 2)


class Fading:
    """The gains of each TTI: static (the episode's draw), block (|h|^2 redrawn every k TTIs)
    or AR(1) h(t) = rho h(t-1) + sqrt(1 - rho^2) w(t), h(0) = w(0), rho = J0(2 pi f_d Ts);
    the FADING stream gives CN(0, 1) numbers in chunks of 16 N x N matrices (real parts of
    the chunk first, then imaginary parts)."""

    def __init__(self, sc: Scenario, seed: int, episode: int, large: np.ndarray,
                 static: np.ndarray, track: np.ndarray | None = None,
                 offset: np.ndarray | None = None) -> None:
        ch = sc.channel
        self.model = ch.fading_model if ch.fading == "rayleigh" else "static"
        self.track, self.offset, self.sc = track, offset, sc
        if track is not None:  # moving: the large-scale gain of the positions, every update
            self.every = sc.deployment.mobility.update_ms
            self.field, self.los_u = moving.episode_map(sc, seed, episode)
            large = moving.moving_large(sc, self.field, self.los_u, track[0], offset)
            static = large if sc.radio.subbands == 1 else np.repeat(
                large[:, :, None], sc.radio.subbands, axis=2)
        kk = sc.radio.subbands
        self.links = large.shape if kk == 1 else (*large.shape, kk)
        self.large = large if kk == 1 else np.repeat(large[:, :, None], kk, axis=2)
        self.static = static
        self.rng = generator(seed, episode, Stream.FADING)
        self.counter = ch.fading_generator != "stream"
        self.box_muller = ch.fading_generator == "box_muller"
        self.keys = counter_keys(seed, [episode], Stream.FADING_COUNTER)[0]
        self.rows: list[np.ndarray] = []
        self.rho = float(j0(2 * np.pi * ch.doppler_hz * TS))
        if track is not None and self.model == "static" and ch.fading == "rayleigh":
            # a moving link: AR(1) with both ends at v, J0(2 pi f_d T)^2 (Akki and Haber)
            self.model = "ar1"
            f_d = sc.deployment.mobility.speed_mps * ch.carrier_ghz * 1e9 / 299_792_458.0
            self.rho = float(j0(2 * np.pi * f_d * TS)) ** 2
        self.block = ch.fading_coherence_ms
        self.h: np.ndarray | None = None

    def _counter_row(self, i: int, block: bool) -> np.ndarray:
        """Row i of the counter-based generator: link l = (m N + n) K + k at counter i L + l;
        AR(1): w = (a + i b) / sqrt 2 of the normal pair (box_muller: the complex normal of
        the word); block: |h|^2 = -log u."""
        size = int(np.prod(self.links))
        out = np.empty(size, dtype=float if block else complex)
        for lk in range(size):
            c = i * size + lk
            if block:
                out[lk] = -np.log(counter.uniform(counter.word(int(self.keys[0]),
                                                               int(self.keys[1]), c)))
            elif self.box_muller:  # w ~ CN(0, 1) itself
                a, b = counter.complex_normal(self.keys, c)
                out[lk] = a + 1j * b
            else:
                a, b = counter.normal_pair(self.keys, c)
                out[lk] = (a + 1j * b) / np.sqrt(2.0)
        return out.reshape(self.links)

    def _row(self, i: int) -> np.ndarray:
        if self.counter:
            return self._counter_row(i, False)
        while len(self.rows) <= i:
            z = self.rng.standard_normal((2, 16, *self.links))
            self.rows.extend((z[0][r] + 1j * z[1][r]) / np.sqrt(2.0) for r in range(16))
        return self.rows[i]

    def gain(self, t: int) -> np.ndarray:
        if self.track is not None and t > 0 and t % self.every == 0:
            large = moving.moving_large(self.sc, self.field, self.los_u,
                                        self.track[t // self.every], self.offset)
            kk = self.sc.radio.subbands
            self.large = large if kk == 1 else np.repeat(large[:, :, None], kk, axis=2)
            self.static = self.large
        if self.model == "static":
            return self.static
        if self.model == "block":
            if self.counter:
                return self.large * self._counter_row(t // self.block, True)
            return self.large * np.abs(self._row(t // self.block)) ** 2
        w = self._row(t)
        if t == 0:
            self.h = w
        else:
            self.h = self.rho * self.h + np.sqrt(1 - self.rho ** 2) * w
        return self.large * (self.h.real ** 2 + self.h.imag ** 2)


# ---- the loop ------------------------------------------------------------------------------
@dataclass
class Packet:
    state: np.ndarray
    t: int
    bits_left: float
    uses: float = 0.0  # finite blocklength: channel uses, sum n C, sum n V sent so far
    info: float = 0.0
    disp: float = 0.0


LOG2E = 1.0 / np.log(2.0)


def block_error(uses: float, info: float, disp: float, b: float) -> float:
    """epsilon = Q((n C - b + log2(n) / 2) / sqrt(n V)), Q(x) = erfc(x / sqrt 2) / 2
    (Polyanskiy, Poor and Verdu 2010, AWGN, complex baseband)."""
    if disp <= 0.0:
        return 1.0
    return 0.5 * math.erfc((info - b + 0.5 * math.log2(uses)) / math.sqrt(disp) / math.sqrt(2.0))


@dataclass
class Reference:
    """What the reference computed, per episode e, step t, plant n (engine's Trace layout)
    and the accumulators of the summary."""

    states: np.ndarray  # [episode, step, state, plant]
    inputs: np.ndarray  # [episode, step, input, plant]
    eta: np.ndarray
    power_mw: np.ndarray
    sinr_db: np.ndarray
    backlog: np.ndarray
    mean_lqr: np.ndarray
    gain: np.ndarray
    sums: dict[str, Any] = field(default_factory=dict)
    # what an access point knows as TTI t starts (the feedback of a scheme's view): packets
    # and bits queued, packets delivered in TTI t - 1, age of the newest delivered sample
    queue_packets: np.ndarray | None = None
    queue_bits: np.ndarray | None = None
    delivered_before: np.ndarray | None = None
    lost_before: np.ndarray | None = None  # finite blocklength: a packet lost in TTI t - 1
    classes: np.ndarray | None = None  # [episode, plant] each plant's class (0 without)
    class_exceed: np.ndarray | None = None  # [episode, class, failure test]
    age_ms: np.ndarray | None = None
    # the ages of information after each TTI's decision, and the downlink SINR (dB, NaN: none)
    aoi_controller: np.ndarray | None = None
    aoi_actuator: np.ndarray | None = None
    downlink_sinr_db: np.ndarray | None = None
    actuator: np.ndarray | None = None  # [episode, plant, 2]: placed actuators (else zeros)
    downlink_sent: np.ndarray | None = None  # [episode, plant]
    downlink_errors: np.ndarray | None = None
    uplink_errors: np.ndarray | None = None

    names: list[str] = field(default_factory=list)

    @property
    def x(self) -> np.ndarray:
        return self.states[:, :, self.names.index("x")]

    @property
    def theta(self) -> np.ndarray:
        return self.states[:, :, self.names.index("theta")]

    @property
    def force(self) -> np.ndarray:
        return self.inputs[:, :, 0]

    def summary(self, sc: Scenario) -> dict[str, float]:
        """The summary fields from the paper's definitions (Sec. IV-C): the failure rate is
        the largest exceedance probability of the plant's failure tests."""
        s, m = self.sums, self.mean_lqr.ravel()
        samples = m.size * sc.horizon_steps
        tests = failure_tests(sc)
        exceed = {f"p_{self.names[i]}_exceed": s["exceed"][f] / samples
                  for f, (i, _) in enumerate(tests)}
        ages = {}
        for side, a in (("controller", self.aoi_controller), ("actuator", self.aoi_actuator)):
            ages[f"mean_aoi_{side}_ms"] = float(a.mean())
            ages[f"p99_aoi_{side}_ms"] = float(np.percentile(a, 99))
            ages[f"max_aoi_{side}_ms"] = float(a.max())
        if sc.radio.downlink == "over_the_air":
            sent, lost = int(self.downlink_sent.sum()), int(self.downlink_errors.sum())
            dl_db = self.downlink_sinr_db[~np.isnan(self.downlink_sinr_db)]
            ages.update(uplink_errors=int(self.uplink_errors.sum()), downlink_commands=sent,
                        downlink_errors=lost, downlink_error_share=lost / sent,
                        mean_downlink_sinr_db=float(dl_db.mean()))
        return {
            **ages,
            "p99_mean_lqr": float(np.percentile(m, 99)),
            "median_mean_lqr": float(np.median(m)),
            "mean_mean_lqr": float(m.mean()),
            "max_mean_lqr": float(m.max()),
            "fallen_share": float(np.mean(m > sc.metrics.fallen_cost)),
            "failure_rate": max(exceed.values()) if exceed else float("nan"),
            **exceed,
            "mean_sinr_db": s["sinr_db_sum"] / s["tx"] if s["tx"] else float("nan"),
            "packets_generated": s["generated"],
            "packets_delivered": s["delivered"],
            "delivered_share": s["delivered"] / s["generated"],
            "packets_dropped": s["dropped"],
            "mean_age_ms": s["age"] / s["updates"] if s["updates"] else float("nan"),
        }


def log_bin(v: float, lo: float, hi: float, bins: int) -> int:
    """Histogram cell of |v|: 0 below 10^lo, 1..bins inside, bins + 1 at or above 10^hi."""
    if v == 0.0:
        return 0
    k = int(np.floor((np.log10(abs(v)) - lo) * bins / (hi - lo)))
    return min(max(k, -1), bins) + 1


def per_plant(sc: Scenario, seed: int, e: int) -> tuple[Any, ...]:
    """Each plant's class and (A, B, Q, R, K, state bounds, input bounds, failure tests,
    dynamics, cart-pole constants, sensor period, packet bits) in episode ``e``. With
    ``deployment.classes`` (docs/model.md#subnetwork-classes) the class of each subnetwork is
    re-drawn here from the CLASSES stream as documented: with shares ``choice(C, N, p)``, with
    counts a permutation of the counts' classes; then one uniform per subnetwork picks its
    packet size floor(u len) of its class's list; a class's plant is the class's resolved
    plant section (its own matrices and gain computed here)."""
    n = sc.deployment.subnetworks
    classes = sc.deployment.classes
    if not classes:
        plants, cls = [sc.plant], np.zeros(n, int)
        periods, sizes = np.full(n, sc.traffic.period_ms), np.full(n, sc.traffic.packet_bytes)
    else:
        from cosim.scenario.classes import class_plants

        plants = list(class_plants(sc.deployment, sc.plant, sc.metrics))
        rng = generator(seed, e, Stream.CLASSES)
        if classes[0].count:
            cls = rng.permutation(np.repeat(np.arange(len(classes)), [c.count for c in classes]))
        else:
            cls = rng.choice(len(classes), size=n, p=[c.share for c in classes])
        u = rng.random(n)
        periods = np.array([classes[c].period_ms or sc.traffic.period_ms for c in cls])
        sizes = np.zeros(n, int)
        for i in range(n):
            lst = classes[cls[i]].packet_choices or (sc.traffic.packet_bytes,)
            sizes[i] = lst[min(int(u[i] * len(lst)), len(lst) - 1)]
    per = []
    for cfg in plants:
        one = dataclasses.replace(sc, plant=cfg)
        a, b, q, r, k = plant_matrices(one)
        nx, nu = b.shape
        per.append((a, b, q, r, k, per_state(cfg.state_bound, nx)[:, 0],
                    per_state(cfg.force_bound, nu)[:, 0], failure_tests(one), cfg.dynamics,
                    cfg.cartpole))
    cols = list(zip(*[per[c] for c in cls], strict=True))
    return (cls, *cols, periods, 8.0 * sizes)


def simulate_reference(sc: Scenario, scheme: str, params: dict[str, Any], seed: int,
                       episodes: int, powers: np.ndarray | None = None,
                       masks: np.ndarray | None = None,
                       tracks: np.ndarray | None = None) -> Reference:
    """Run ``episodes`` episodes (0, 1, ...) of ``scheme`` (a kind: ``no_interference``,
    ``fixed``, ``round_robin``, ``cica``, ``mpr``, ``subband``) with its parameters
    ``params`` given explicitly. ``powers[e, t, n]`` (mW) are the MPR powers (required for
    ``mpr``); ``masks[e, t, n]`` the sub-band bit masks of a ``subband`` scheme (its
    allocator's decisions, checked on their own; every other scheme uses all K sub-bands).
    With K = ``radio.subbands`` > 1 each sub-band has B / K and noise k T (B / K) F; a
    plant's power is split evenly over its sub-bands, each with co-channel interference only,
    its bits summed over them, its SINR the mean of its sub-bands' linear SINRs.
    ``tracks[e, u, n]`` (moving subnetworks) are the AP positions after each mobility update
    (the engine's ``ap_track``): the large-scale gains are recomputed from them
    (:mod:`tests.reference.moving`)."""
    n, J = sc.deployment.subnetworks, sc.horizon_steps
    b = plant_matrices(sc)[1]  # the sizes (each plant's matrices: per_plant)
    p = sc.plant
    nx, nu = b.shape
    names, tests = state_names(sc), failure_tests(sc)
    radio = sc.radio
    kk = radio.subbands
    bw = radio.bandwidth_hz / kk
    noise_mw = BOLTZMANN * radio.temperature_k * bw * 10 ** (radio.noise_figure_db / 10) * 1e3
    p_max = 10 ** (radio.p_max_dbm / 10)
    cap, d = sc.traffic.buffer_packets, p.control_delay_ms  # period, packet: per_plant
    subslots = params.get("subslots", 1) if scheme == "round_robin" else 1
    over_the_air = radio.downlink == "over_the_air"
    share = radio.downlink_share if over_the_air else 0.0
    dur = TS * (1.0 - share) / subslots  # the uplink's part of the TTI, per sub-slot
    dl_bits, dl_p = 8.0 * radio.downlink_packet_bytes, 10 ** (radio.downlink_power_dbm / 10)
    dl_follows = over_the_air and radio.downlink_power == "uplink"
    met = sc.metrics
    lo, hi = met.histogram_range_log10
    setup = draw_setup(sc, seed, list(range(episodes)))
    shape = (episodes, J, n)
    out = Reference(np.zeros((episodes, J, nx, n)), np.zeros((episodes, J, nu, n)),
                    *(np.zeros(shape) for _ in range(4)), mean_lqr=np.zeros((episodes, n)),
                    names=names,
                    gain=np.zeros((episodes, n, n) if kk == 1 else (episodes, n, n, kk)))
    out.sinr_db[:] = np.nan
    out.queue_packets, out.delivered_before = np.zeros(shape, int), np.zeros(shape, int)
    out.lost_before = np.zeros(shape, bool)
    out.queue_bits, out.age_ms = np.zeros(shape), np.zeros(shape)
    out.aoi_controller, out.aoi_actuator = np.zeros(shape, int), np.zeros(shape, int)
    out.actuator = np.zeros((episodes, n, 2))
    out.downlink_sinr_db = np.full(shape, np.nan)
    out.class_exceed = np.zeros((episodes, max(1, len(sc.deployment.classes)), len(tests)),
                                int)
    out.classes = np.stack([per_plant(sc, seed, e)[0] for e in range(episodes)])
    out.downlink_sent, out.downlink_errors, out.uplink_errors = (
        np.zeros((episodes, n), int) for _ in range(3))
    fbl = radio.link_model == "finite_blocklength"
    sums = dict(exceed=np.zeros(len(tests), int), sinr_db_sum=0.0, tx=0, generated=0,
                delivered=0, dropped=0, age=0, updates=0,
                hist=np.zeros((len(tests), met.histogram_bins + 2), int))
    def episode(e: int) -> None:
        """One episode, millisecond by millisecond."""
        lay = setup.layouts[e]
        # each plant's model, period and packet (deployment.classes: its class's; else all alike)
        cls, A, B, Q, R, K, BD, FB, TESTS, DYN, CP, PER, PB = per_plant(sc, seed, e)
        large, static = channel_gains(sc, seed, e, lay.sensor, lay.ap)
        out.gain[e] = static
        dl_static = None  # placed actuators (docs/model.md#actuators): their own static links
        if sc.deployment.actuator_distance_m is not None:
            d_lo, d_hi = sc.deployment.actuator_distance_m
            arng = generator(seed, e, Stream.ACTUATORS)
            d_act, a_act = arng.uniform(d_lo, d_hi, n), arng.uniform(0.0, 2 * np.pi, n)
            act = lay.ap + np.stack([d_act * np.cos(a_act), d_act * np.sin(a_act)], axis=1)
            out.actuator[e] = act
            dl_static = channel_gains(sc, seed, e, act, lay.ap, Stream.ACTUATOR_CHANNEL)[1]
        fading = Fading(sc, seed, e, large, static, None if tracks is None else tracks[e],
                        lay.sensor - lay.ap)
        s = per_state(p.initial_state_spread, nx)
        x = generator(seed, e, Stream.INITIAL_STATE).uniform(-s, s, (nx, n)).T.copy()  # [n, nx]
        a_meas = per_state(p.measurement_noise, nx)
        meas = generator(seed, e, Stream.MEASUREMENT).uniform(-a_meas, a_meas, (J, nx, n))
        prng = generator(seed, e, Stream.PROCESS)
        chunks = -(-J // 250)
        w_std = per_state(p.process_noise_std, nx)
        w = np.concatenate([prng.normal(0.0, w_std, (250, nx, n))
                            for _ in range(chunks)]) if w_std.max() > 0 else None
        if sc.traffic.phase == "random":
            phase = generator(seed, e, Stream.PHASE).integers(0, PER, n)
        else:
            phase = np.zeros(n, int)
        u = np.zeros((n, nu))
        buffers: list[list[Packet]] = [[] for _ in range(n)]
        decided: dict[int, list[Packet | None]] = {}  # TTI -> newest delivered packet per plant
        eta_seen = np.array([x[i] @ Q[i] @ x[i] for i in range(n)])  # eta(-1): x(0), u = 0
        total = np.zeros(n)
        lk = counter_keys(seed, [e], Stream.LINK_ERROR)[0]
        lkey, lgamma = int(lk[0]), int(lk[1])
        newest_t = np.zeros(n, int)  # generation time of the newest delivered sample
        got = np.zeros(n, int)  # packets delivered in the TTI before
        lost = np.zeros(n, bool)  # a packet lost in the TTI before (finite blocklength)
        behind_force = np.zeros(n, int)  # sampling time of the sample behind the force
        dk = counter_keys(seed, [e], Stream.DOWNLINK_ERROR)[0]
        dkey, dgamma = int(dk[0]), int(dk[1])

        def set_force(pkts: list[Packet | None], t: int) -> None:
            for i in range(n):
                if pkts[i] is not None:
                    u[i] = np.minimum(np.maximum(-(K[i] @ pkts[i].state), -FB[i]), FB[i])
                    behind_force[i] = pkts[i].t
                    sums["age"] += t - pkts[i].t
                    sums["updates"] += 1

        def cost(t: int) -> None:
            for i in range(n):
                eta = x[i] @ Q[i] @ x[i] + u[i] @ R[i] @ u[i]
                out.eta[e, t, i] = eta
                total[i] += eta
                eta_seen[i] = eta
                for f, (state, threshold) in enumerate(TESTS[i]):
                    sums["exceed"][f] += abs(x[i, state]) > threshold
                    out.class_exceed[e, cls[i], f] += abs(x[i, state]) > threshold
                    sums["hist"][f, log_bin(x[i, state], lo, hi, met.histogram_bins)] += 1
            out.states[e, t], out.inputs[e, t] = x.T, u.T

        for t in range(J):
            # ADVANCE (eq. (1))
            if t > 0:
                for i in range(n):
                    if DYN[i] == "nonlinear_cartpole":
                        nxt = cartpole_euler(x[i], u[i, 0], CP[i])
                    elif p.dynamics in PLUGIN_PLANTS:
                        nxt = dc_motor_euler(x[i], u[i, 0], p.parameters)
                    else:
                        nxt = A[i] @ x[i] + B[i] @ u[i]
                    if w is not None:
                        nxt = nxt + w[t - 1, :, i]
                    nxt = np.minimum(np.maximum(nxt, -BD[i]), BD[i])
                    if p.wrap_angle:
                        th = names.index("theta")
                        nxt[th] = np.mod(nxt[th] + np.pi, 2 * np.pi) - np.pi
                    x[i] = nxt
            # ACTUATE (d >= 1): the decision of TTI t - d
            if d >= 1 and t - d in decided:
                set_force(decided.pop(t - d), t)
            # SENSE
            for i in range(n):
                if t % PER[i] == phase[i]:
                    sums["generated"] += 1
                    if len(buffers[i]) == cap:
                        buffers[i].pop(0)
                        sums["dropped"] += 1
                    buffers[i].append(Packet(x[i] + meas[t, :, i], t, PB[i]))
            if d >= 1:
                cost(t)
            # TTI
            g = fading.gain(t)
            for i in range(n):  # what the access point knows as it starts
                out.queue_packets[e, t, i] = len(buffers[i])
                out.queue_bits[e, t, i] = sum(pk.bits_left for pk in buffers[i])
                out.age_ms[e, t, i] = t - newest_t[i]
            out.delivered_before[e, t] = got
            out.lost_before[e, t] = lost
            got = np.zeros(n, int)
            lost = np.zeros(n, bool)
            newest: list[Packet | None] = [None] * n
            for j in range(subslots):
                has = np.array([len(buf) > 0 for buf in buffers])
                if scheme == "round_robin":
                    owner = (t * subslots + j) % n
                    tx = has & (np.arange(n) == owner)
                    pw = np.full(n, p_max)
                elif scheme == "no_interference":
                    tx, pw = has, np.full(n, p_max)
                elif scheme == "fixed":
                    tx, pw = has, np.full(n, min(params["power_mw"], p_max))
                elif scheme == "cica":
                    tx = has
                    pw = p_max / (1 + np.exp(-params["k"] * (eta_seen - params["eta0"])))
                elif scheme == "mpr":
                    tx, pw = has, powers[e, t]
                elif scheme == "subband":
                    tx = has
                    if params["allocator"] == "control_aware" or params["power"] == "cica":
                        pw = p_max / (1 + np.exp(-params["k"] * (eta_seen - params["eta0"])))
                    else:
                        pw = np.full(n, min(params["power_mw"], p_max))
                else:
                    raise ValueError(scheme)
                isolated = scheme in ("round_robin", "no_interference")
                if kk > 1:  # the K co-channel sets
                    bands = (masks[e, t] if masks is not None
                             else np.full(n, (1 << kk) - 1))
                    on = [[k_ for k_ in range(kk) if (int(bands[i]) >> k_) & 1] for i in range(n)]
                for i in range(n):
                    if not tx[i]:
                        continue
                    if kk > 1:
                        sinrs = []
                        for k_ in on[i]:
                            interference = 0.0
                            if not isolated:
                                for m in range(n):
                                    if m != i and tx[m] and k_ in on[m]:
                                        interference += pw[m] / len(on[m]) * g[m, i, k_]
                            sinrs.append(pw[i] / len(on[i]) * g[i, i, k_]
                                         / (interference + noise_mw))
                        sinr = sum(sinrs) / len(sinrs)
                        bits = sum(bw * np.log2(1 + s_) * dur for s_ in sinrs)
                        blocks = sinrs
                    else:
                        interference = 0.0
                        if not isolated:
                            for m in range(n):
                                if m != i and tx[m]:
                                    interference += pw[m] * g[m, i]
                        sinr = pw[i] * g[i, i] / (interference + noise_mw)
                        bits = bw * np.log2(1 + sinr) * dur  # eq. (5): drained this slot
                        blocks = [sinr]
                    out.sinr_db[e, t, i] = 10 * np.log10(sinr)
                    out.power_mw[e, t, i] = max(out.power_mw[e, t, i], pw[i])
                    sums["sinr_db_sum"] += 10 * np.log10(sinr)
                    sums["tx"] += 1
                    buf = buffers[i]
                    if fbl:  # one codeword per packet over its segments (docstring)
                        n_slot = len(blocks) * bw * dur  # n = B T per (sub-)band
                        v_slot = sum(bw * dur * (1 - (1 + s_) ** -2) * LOG2E ** 2
                                     for s_ in blocks)
                        drained = min(bits, sum(pk.bits_left for pk in buf))
                        rest = drained
                        for pos, pk in enumerate(list(buf)):
                            if drained <= 0:
                                break
                            if rest >= pk.bits_left - 1e-9 * PB[i]:  # its last segment
                                f = pk.bits_left / drained
                                eps = block_error(pk.uses + f * n_slot, pk.info + f * bits,
                                                  pk.disp + f * v_slot, PB[i])
                                rest -= pk.bits_left
                                c = ((t * subslots + j) * n + i) * cap + pos
                                if counter.uniform(counter.word(lkey, lgamma, c)) < eps:
                                    pk.bits_left, pk.uses, pk.info, pk.disp = PB[i], 0, 0, 0
                                    lost[i] = True
                                    out.uplink_errors[e, i] += 1
                                    break
                                newest[i] = buf.pop(0)
                                sums["delivered"] += 1
                                got[i] += 1
                            else:  # partly sent: the rest of the slot is its
                                f = rest / drained
                                pk.bits_left -= rest
                                pk.uses += f * n_slot
                                pk.info += f * bits
                                pk.disp += f * v_slot
                                break
                        continue
                    while buf and bits > 0:
                        take = min(bits, buf[0].bits_left)
                        buf[0].bits_left -= take
                        bits -= take
                        if buf[0].bits_left <= 1e-9 * PB[i]:  # sent (a rounding margin)
                            newest[i] = buf.pop(0)
                            sums["delivered"] += 1
                            got[i] += 1
            for i in range(n):
                out.backlog[e, t, i] = sum(pk.bits_left for pk in buffers[i])
                if newest[i] is not None:
                    newest_t[i] = newest[i].t
            # DOWNLINK: each new command from access point i to actuator i
            if over_the_air:
                bands_dl = ([[k_ for k_ in range(kk) if (int(bands[i]) >> k_) & 1]
                             for i in range(n)] if kk > 1 else [[0]] * n)
                gd = g if dl_static is None else dl_static  # actuator i hears access point m
                gk = gd if kk > 1 else gd[:, :, None]
                senders = [i for i in range(n) if newest[i] is not None]
                dl_isolated = scheme == "no_interference"
                # each access point's power: the fixed one, or (downlink_power: uplink) its
                # sensor's largest uplink power of the TTI, at most the fixed one
                p_ap = (np.minimum(out.power_mw[e, t], dl_p) if dl_follows
                        else np.full(n, dl_p))
                for i in senders:
                    uses = info = disp = 0.0
                    sinrs = []
                    for k_ in bands_dl[i]:
                        heard = 0.0  # other access points m on k_, through the pair (i, m)
                        if not dl_isolated:
                            for m in senders:
                                if m != i and k_ in bands_dl[m]:
                                    heard += p_ap[m] / len(bands_dl[m]) * gk[i, m, k_]
                        s_ = p_ap[i] / len(bands_dl[i]) * gk[i, i, k_] / (heard + noise_mw)
                        sinrs.append(s_)
                        n_k = bw * share * TS
                        uses += n_k
                        info += n_k * np.log2(1 + s_)
                        disp += n_k * (1 - (1 + s_) ** -2) * LOG2E ** 2
                    mean_s = sum(sinrs) / len(sinrs)
                    out.downlink_sinr_db[e, t, i] = 10 * np.log10(mean_s)
                    out.downlink_sent[e, i] += 1
                    if fbl:
                        eps = block_error(uses, info, disp, dl_bits)
                        ok = counter.uniform(counter.word(dkey, dgamma, t * n + i)) >= eps
                    else:
                        ok = info >= dl_bits * (1 - 1e-9)
                    if not ok:
                        out.downlink_errors[e, i] += 1
                        newest[i] = None  # the actuator holds its force
            # DECIDE
            if d == 0:
                set_force(newest, t)
                cost(t)
            else:
                decided[t] = newest
            for i in range(n):  # the ages of information after the decision of TTI t
                out.aoi_controller[e, t, i] = t - newest_t[i]
                out.aoi_actuator[e, t, i] = t - behind_force[i]
        out.mean_lqr[e] = total / J
    for e in range(episodes):
        episode(e)
    out.sums = sums
    return out
