"""How the channel of a batch evolves over the episode: the small-scale fading over time.

The power gain of link m -> n at TTI t is |gamma_mn(t)|^2 = |h_mn(t)|^2 G_mn, with G the
large-scale part (path loss and shadowing,
[`cosim.channel.large_scale_gain`][cosim.channel.large_scale_gain]) and h ~ CN(0, 1) Rayleigh fading
(paper Sec. IV-A1). ``channel.fading_model`` says how h moves:

* ``static``: one draw for the whole episode (the paper: "we assume that the channel is
  static"); the draw is part of the episode's setup
  ([`cosim.episodes.draw_setup`][cosim.episodes.draw_setup]).
* ``block``: h redrawn independently every ``fading_coherence_ms`` TTIs (block fading).
* ``ar1``: a first-order Gauss-Markov process, h(t) = rho h(t-1) + sqrt(1 - rho^2) w(t),
  w ~ CN(0, 1) i.i.d., h(0) ~ CN(0, 1), so the marginal stays CN(0, 1) and the lag-k
  correlation is rho^k. rho = J0(2 pi f_d T) is Jakes' correlation over one TTI T
  (Clarke/Jakes; the authors' code, docs/model.md#fading-over-time), with
  f_d = ``doppler_hz`` = v fc / c.

Where the draws come from (``channel.fading_generator``):

* ``counter`` (default): a counter-based generator inside the compiled kernels
  ([`cosim.kernels.counter_rng`][cosim.kernels.counter_rng]): the innovation of link l (flattened (m
  N + n) K + k) at TTI t is the ziggurat's normal pair of counter t L + l (AR(1)), the block redraw
  of block b the uniform of counter b L + l (block), keyed by the episode's ``FADING_COUNTER``
  words. No draw is made in Python.
* ``box_muller``: the same counters and keys, the AR(1) innovation the Box-Muller complex normal
  of its word ([`complex_normal`][cosim.kernels.counter_rng.complex_normal]: no rejection, so the
  kernel vectorises whole; docs/speed.md#ar1-large); block fading as ``counter``.
* ``stream``: each episode's numpy ``FADING`` stream, drawn in fixed chunks (the generator
  of the results stored before the counter existed; kept to reproduce them).

Either way an episode's channel does not depend on which other episodes share its batch.
The engine only asks [`ChannelState.gain_at`][cosim.fading.ChannelState.gain_at] for the gains of
each TTI.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from scipy.special import j0

from cosim.episodes import ChunkedDraws
from cosim.kernels import ar1_gain, ar1_gain_box_muller, ar1_gain_counter, block_gain_counter
from cosim.kernels.fading import ar1_scratch
from cosim.rng import FADING_CHUNK, Stream, counter_keys, generator
from cosim.scenario import Channel

if TYPE_CHECKING:
    from cosim.mobility import Motion

SPEED_OF_LIGHT = 299_792_458.0  # m/s


def jakes_correlation(doppler_hz: float, interval_s: float) -> float:
    """rho = J0(2 pi f_d T): Clarke/Jakes autocorrelation of h over one interval T."""
    return float(j0(2.0 * np.pi * doppler_hz * interval_s))


def mobile_correlation(speed_mps: float, carrier_ghz: float, interval_s: float) -> float:
    """rho = J0(2 pi f_d T)^2 with f_d = v fc / c: the correlation over T of a link whose two
    ends both move at v through isotropic scattering (Akki and Haber, IEEE Trans. Veh.
    Technol. 35(1), 1986: J0(2 pi f_1 T) J0(2 pi f_2 T) for ends at Doppler f_1, f_2). Every
    moving access point and its sensor ride at ``speed_mps``, so each link, its own included,
    has f_1 = f_2 = v fc / c (docs/mobility.md#fading)."""
    f_d = speed_mps * carrier_ghz * 1e9 / SPEED_OF_LIGHT
    return jakes_correlation(f_d, interval_s) ** 2


def complex_normal(g: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """h ~ CN(0, 1): real and imaginary parts N(0, 1/2) (one draw of shape [2, ...])."""
    z = g.standard_normal((2, *shape))
    return (z[0] + 1j * z[1]) / np.sqrt(2.0)


class ChannelState:
    """The gains of a batch over time: ``gain_at(t)`` for TTIs t = 0, 1, 2, ... in order.

    ``large[e, m, n]`` is the large-scale gain and ``static[e, m, n]`` the episode-static gain
    of the setup (used by ``fading_model: static``). ``gain_at`` returns the gain matrix of
    TTI t when it differs from that of TTI t - 1 (always at t = 0), else ``None``. With K =
    ``subbands`` > 1 every gain is [e, m, n, k], the fading independent per sub-band and link
    (drawn in one chunk per episode, the K values of a link adjacent; K = 1 draws as ever).

    With ``motion`` ([`cosim.mobility.Motion`][cosim.mobility.Motion], moving subnetworks) the
    large-scale gain is recomputed every ``motion.update_ms`` TTIs, and Rayleigh fading that the
    scenario calls static becomes AR(1) with the correlation of the subnetworks' speed
    ([`mobile_correlation`][cosim.fading.mobile_correlation]); ``fading_model: ar1`` keeps its
    ``doppler_hz``, block its coherence time.
    """

    def __init__(self, cfg: Channel, large: np.ndarray, static: np.ndarray, seed: int,
                 episodes: Sequence[int], tti_s: float, subbands: int = 1,
                 motion: Motion | None = None, speed_mps: float = 0.0) -> None:
        if subbands > 1:  # [E, M, N, K]: the large-scale gain is common to the sub-bands
            large = np.ascontiguousarray(np.repeat(large[..., None], subbands, axis=-1))
        if motion is not None:  # the moving large-scale gain is updated in place: a copy
            static = large.copy()
        self.large, self.static = large, static
        self.motion, self.subbands = motion, subbands
        self.model = cfg.fading_model if cfg.fading == "rayleigh" else "static"
        if motion is not None and self.model == "static" and cfg.fading == "rayleigh":
            self.model = "ar1"  # a moving link fades: AR(1) at the speed's correlation
            self.rho = mobile_correlation(speed_mps, cfg.carrier_ghz, tti_s)
        elif self.model == "ar1":
            self.rho = jakes_correlation(cfg.doppler_hz, tti_s)
        if self.model == "ar1":
            self._innovation = np.sqrt(1.0 - self.rho ** 2)
        self.counter = cfg.fading_generator != "stream" and self.model != "static"
        self.box_muller = cfg.fading_generator == "box_muller"
        links = large.shape[1:]  # [M, N] or [M, N, K]: the fading of each link (and band)
        if self.model == "block":
            self.block = cfg.fading_coherence_ms
            self._fade2 = np.ones(large.shape)  # |h|^2 of the current block
        if self.counter:  # [E, L] views of the gains; the draws are made in the kernels
            self._keys = counter_keys(seed, episodes, Stream.FADING_COUNTER)
            # [re/im, E, L]: h of the last TTI, updated in place by the kernel
            self._h = np.zeros((2, large.shape[0], large[0].size))
            if not self.box_muller:  # the ziggurat's redo lists (Box-Muller needs none)
                self._scratch = ar1_scratch()
            return
        gens = [generator(seed, ep, Stream.FADING) for ep in episodes]
        if self.model == "block":
            shape = (FADING_CHUNK, *links)
            self._draws = ChunkedDraws(gens, FADING_CHUNK, 1,
                                       lambda g: np.abs(complex_normal(g, shape)) ** 2)
        elif self.model == "ar1":
            shape = (FADING_CHUNK, *links)
            # row 0 of the stream is h(0); row t >= 1 is the innovation w(t)
            self._draws = ChunkedDraws(gens, FADING_CHUNK, 1, lambda g: complex_normal(g, shape))
            self._hr, self._hi = np.zeros(large.shape), np.zeros(large.shape)

    def _moved(self, t: int) -> bool:
        """Move the subnetworks if TTI t starts an update; True if the large-scale gain moved."""
        m = self.motion
        if m is None or t == 0 or t % m.update_ms:
            return False
        m.advance()
        new = m.large()
        self.large[...] = new if self.subbands == 1 else new[..., None]
        return True

    def gain_at(self, t: int) -> np.ndarray | None:
        """|gamma(t)|^2 of every link, [E, M, N], if it changed at TTI t; else ``None``."""
        moved = self._moved(t)
        if self.model == "static":  # no fading over time (with motion: fading none)
            if t == 0:
                return self.static
            return self.large.copy() if moved else None
        if self.model == "block":
            if t % self.block == 0:
                self._redraw_block(t // self.block)
            elif not moved:
                return None
            return self.large * self._fade2
        e = self.large.shape[0]
        gain = self._next_buffer()
        if self.box_muller:  # h(t-1) -> h(t) in place
            ar1_gain_box_muller(self._h, self._keys, t, (self.rho, self._innovation),
                                self.large.reshape(e, -1), gain.reshape(e, -1))
            return gain
        if self.counter:
            ar1_gain_counter(self._h, self._keys, t, (self.rho, self._innovation),
                             self.large.reshape(e, -1), gain.reshape(e, -1), self._scratch)
            return gain
        w = self._draws.row(t)
        # AR(1) Gauss-Markov fading (Jakes' rho): h(t) = rho h(t-1) + sqrt(1 - rho^2) w(t),
        # a compiled update over the batch (the numpy expression's arithmetic, same bits)
        m = self.large.shape[1]  # sub-bands ride along the last axis: [E, M, N K]
        ar1_gain(self._hr.reshape(e, m, -1), self._hi.reshape(e, m, -1), w.reshape(e, m, -1),
                 self.rho, self._innovation, self.large.reshape(e, m, -1),
                 gain.reshape(e, m, -1), t == 0)
        return gain

    def _next_buffer(self) -> np.ndarray:
        """The array for this TTI's AR(1) gains: two preallocated buffers in turn (a fresh
        array per TTI costs page faults; the medium holds only the latest gains, and the
        one before them is not read again once they are replaced)."""
        if not hasattr(self, "_buffers"):
            self._buffers = (np.empty(self.large.shape), np.empty(self.large.shape))
            self._turn = 0
        self._turn ^= 1
        return self._buffers[self._turn]

    def _redraw_block(self, b: int) -> None:
        """|h|^2 of block b: counter draws (compiled) or the stream's chunk row."""
        if self.counter:
            e = self.large.shape[0]
            ones = np.ones((e, self._fade2[0].size))
            block_gain_counter(self._keys, b, ones, self._fade2.reshape(e, -1))
        else:
            self._fade2 = self._draws.row(b)

    @property
    def h(self) -> np.ndarray:
        """The AR(1) fading h of the last TTI asked for, complex [E, M, N]."""
        if self.counter:
            hr, hi = self._h
            return (hr + 1j * hi).reshape(self.large.shape)
        return self._hr + 1j * self._hi
