"""What every power-control scheme is: a per-TTI (or per-sub-slot) power decision; the
public contract of schemes, allocators and power policies (``from cosim import Scheme,
SlotView, Allocation, Allocator, PowerPolicy``).

A scheme sees a [`SlotView`][cosim.schemes.base.SlotView] (time, which buffers hold data, the
plants' costs, and, for schemes allowed to know it, the channel) and returns an
[`Allocation`][cosim.schemes.base.Allocation]: the transmit power of every sensor and which ones
transmit. The shared [`RadioMedium`][cosim.medium.RadioMedium] then resolves the interference.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from cosim import registry
from cosim.errors import AllocationError
from cosim.medium import RadioMedium
from cosim.policy import Policy
from cosim.schema import check, coerce
from cosim.sparse_medium import SparseMedium


@dataclass
class SlotView:
    """What a scheme may look at when it decides the powers of one (sub-)slot.

    Every array is over the batch, [episodes, subnetworks] (``E x N``), unless said otherwise;
    the engine reuses them between calls (copy what you keep).

    - ``t`` (ms) and ``subslot`` (0 .. I - 1 for a scheme with I sub-slots);
    - ``nonempty`` (bool): whose buffer holds data;
    - ``eta_plant`` (float): each plant's current instantaneous LQR cost x'Qx + u'Ru;
      ``eta_controller`` the cost the controller computes from the newest state it received;
    - ``medium`` ([`RadioMedium`][cosim.medium.RadioMedium]): the channel of this TTI, ``gain``
      [E, M, N] (linear power gain from transmitter m to receiver n; [E, M, N, K] with K > 1
      sub-bands), ``noise_mw`` per (sub-)band, ``bandwidth_hz``; a scheme that claims no
      channel knowledge does not read it;
    - ``p_max_mw``: the largest transmit power;
    - ``episodes`` (int [E]) and ``seed``: the batch's episodes (for random draws of a
      scheme's own, from the episode's ``ALLOCATION`` stream).

    **Measured feedback**: what an access point knows after the TTIs before this one, read
    from the engine's state when asked (nothing is computed for a scheme that does not look):

    - [`sinr_db`][cosim.schemes.base.SlotView.sinr_db] (float, dB): the SINR each link's last
      transmission got (NaN before its first); with K > 1 the power-weighted mean over its
      sub-bands, and [`sinr_db_subbands`][cosim.schemes.base.SlotView.sinr_db_subbands] [E, N, K]
      per sub-band (NaN on sub-bands it did not use);
    - [`transmitted`][cosim.schemes.base.SlotView.transmitted] (bool): whether the link transmitted
      in the last (sub-)slot;
    - [`delivered`][cosim.schemes.base.SlotView.delivered] (int): packets delivered to the
      controller in the previous TTI (with ``radio.link_model: finite_blocklength``, decoded: a
      packet that was sent but not decoded stays at the head of its buffer, and
      [`lost`][cosim.schemes.base.SlotView.lost] says so); the scheme's class sets ``FEEDBACK =
      True`` for both;
    - [`age_ms`][cosim.schemes.base.SlotView.age_ms] (float, ms): the age of information at the
      controller, t minus the generation time of the newest sample delivered (counted from t = 0
      before the first);
    - [`age_actuator_ms`][cosim.schemes.base.SlotView.age_actuator_ms] (float, ms): the age of
      information at the actuator, t minus the generation time of the sample behind the force
      it applies (docs/model.md#aoi);
    - [`downlink_sinr_db`][cosim.schemes.base.SlotView.downlink_sinr_db] (float, dB; over the
      air): the SINR of each access point's last command (NaN before its first), and
      [`downlink_lost`][cosim.schemes.base.SlotView.downlink_lost] (int): the commands each
      plant's downlink has lost so far;
    - [`queue_packets`][cosim.schemes.base.SlotView.queue_packets] (int) and
      [`queue_bits`][cosim.schemes.base.SlotView.queue_bits] (float): each buffer's packets and the
      bits left of them.

    The feedback properties read the engine's state: on a view made outside a simulation
    they raise ``AttributeError``, and ``delivered`` and ``lost`` do unless the scheme's class
    sets ``FEEDBACK = True``.

    Examples
    --------
    A scheme that looks at the view: full power for the plants whose cost is above the
    median, silence for the others.

    >>> import numpy as np
    >>> from cosim import Allocation, Scheme, load_scenario, simulate
    >>> class Loudest(Scheme):
    ...     kind = "loudest"
    ...     def allocate(self, view):
    ...         high = view.eta_plant > np.median(view.eta_plant, axis=1, keepdims=True)
    ...         power = np.where(high, view.p_max_mw, 0.0)
    ...         return Allocation(power_mw=power, active=view.nonempty & high)
    >>> sc = load_scenario("scenarios/n30.yaml", overrides=["horizon_steps=50"])
    >>> simulate(sc, Loudest("loudest", {}), episodes=1).mean_lqr.shape
    (1, 30)
    """

    t: int
    subslot: int
    nonempty: np.ndarray
    eta_plant: np.ndarray
    eta_controller: np.ndarray
    medium: RadioMedium
    p_max_mw: float
    episodes: np.ndarray | None = None
    seed: int = 0
    state: Any = field(default=None, repr=False)  # the engine's BatchState (feedback)
    packet_bits: float | np.ndarray = 0.0  # with subnetwork classes each plant's [E, N]
    last: Any = field(default=None, repr=False)  # (gain, power, mask, tx) of the last slot
    delivered_last: np.ndarray | None = field(default=None, repr=False)
    lost_last: np.ndarray | None = field(default=None, repr=False)

    def _state(self, what: str) -> Any:
        if self.state is None:
            raise AttributeError(f"SlotView.{what}: this view carries no engine state "
                                 "(a view made outside a simulation)")
        return self.state

    @property
    def sinr_db(self) -> np.ndarray:
        """[E, N] dB: the SINR of each link's last transmission (NaN before its first)."""
        sinr = self._state("sinr_db").sinr
        with np.errstate(divide="ignore"):
            return np.where(sinr > 0, 10.0 * np.log10(np.where(sinr > 0, sinr, 1.0)), np.nan)

    @property
    def sinr_db_subbands(self) -> np.ndarray:
        """[E, N, K] dB: with K sub-bands, the SINR each link's last transmission got on each
        sub-band it used (NaN elsewhere), from the gains and powers of that slot:
        p_{n,k} g_{n,n,k} / (sum_{m != n} p_{m,k} g_{m,n,k} + sigma_k^2), p_{n,k} = P_n / |S_n|
        (cosim/kernels/subband_medium.py)."""
        self._state("sinr_db_subbands")
        if self.last is None:
            subbands = self.medium.gain.shape[3] if self.medium.gain.ndim == 4 else 1
            return np.full(self.nonempty.shape + (subbands,), np.nan)
        gain, power, mask, tx = self.last
        if isinstance(self.medium, SparseMedium):  # the kept links and the background
            return sparse_subband_sinr_db(gain, self.medium.index, self.medium.dropped, power,
                                          mask, tx, self.medium.noise_mw)
        return subband_sinr_db(gain, power, mask, tx, self.medium.noise_mw)

    @property
    def transmitted(self) -> np.ndarray:
        """[E, N] bool: who transmitted in the last (sub-)slot."""
        return self._state("transmitted").tx.astype(bool)

    def _kept(self, what: str, value: np.ndarray | None) -> np.ndarray:
        """A per-TTI copy the engine keeps only for a scheme that asks (``FEEDBACK``)."""
        self._state(what)
        if value is None:
            raise AttributeError(f"SlotView.{what}: the scheme's class must set "
                                 "FEEDBACK = True for the engine to keep it")
        return value

    @property
    def delivered(self) -> np.ndarray:
        """[E, N] int: packets delivered to the controller in the previous TTI."""
        return self._kept("delivered", self.delivered_last)

    @property
    def lost(self) -> np.ndarray:
        """[E, N] bool: with ``radio.link_model: finite_blocklength``, a packet of the link
        was sent whole in the previous TTI but not decoded (it stays at the head of its
        buffer); always False with the Shannon link."""
        return self._kept("lost", self.lost_last)

    @property
    def age_ms(self) -> np.ndarray:
        """[E, N] ms: the age of information at the controller."""
        return (self.t - self._state("age_ms").got_time).astype(float)

    @property
    def age_actuator_ms(self) -> np.ndarray:
        """[E, N] ms: the age of information at the actuator (of the sample behind its force)."""
        return (self.t - self._state("age_actuator_ms").act_time).astype(float)

    @property
    def downlink_sinr_db(self) -> np.ndarray:
        """[E, N] dB: the SINR of each access point's last command over the air (NaN before
        its first, and always with the ideal downlink)."""
        last = self._state("downlink_sinr_db").dl_last
        with np.errstate(divide="ignore"):
            return np.where(last > 0, 10.0 * np.log10(np.where(last > 0, last, 1.0)), np.nan)

    @property
    def downlink_lost(self) -> np.ndarray:
        """[E, N] int: the commands each plant's downlink has lost so far (0 with the ideal
        downlink)."""
        from cosim.kernels.layout import DL_ERRORS

        return self._state("downlink_lost").plant_i[DL_ERRORS]

    @property
    def queue_packets(self) -> np.ndarray:
        """[E, N] int: packets in each buffer."""
        return self._state("queue_packets").count

    @property
    def queue_bits(self) -> np.ndarray:
        """[E, N] bits: what is left to send of each buffer's packets."""
        return self._state("queue_bits").backlog_bits(self.packet_bits)


def subband_sinr_db(gain: np.ndarray, power: np.ndarray, mask: np.ndarray, tx: np.ndarray,
                    noise_mw: float) -> np.ndarray:
    """[E, N, K] dB: the SINR of each transmitter on each sub-band it uses (NaN elsewhere)
    with the even split p_{n,k} = P_n / |S_n| over the sub-bands of its bit mask S_n."""
    gain = gain if gain.ndim == 4 else gain[..., None]
    subbands = gain.shape[3]
    on = ((mask[..., None] >> np.arange(subbands)) & 1).astype(bool) & tx[..., None]
    count = np.maximum(on.sum(axis=-1, keepdims=True), 1)
    p_k = np.where(on, power[..., None] / count, 0.0)  # [E, M, K]
    received = np.einsum("emk,emnk->enk", p_k, gain)
    signal = p_k * np.diagonal(gain, axis1=1, axis2=2).transpose(0, 2, 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        sinr = signal / (np.maximum(received - signal, 0.0) + noise_mw)
        return np.where(on, 10.0 * np.log10(sinr), np.nan)


def sparse_subband_sinr_db(gain: np.ndarray, index: np.ndarray, dropped: np.ndarray,
                           power: np.ndarray, mask: np.ndarray, tx: np.ndarray,
                           noise_mw: float) -> np.ndarray:
    """[`subband_sinr_db`][cosim.schemes.base.subband_sinr_db] on the sparse medium (gains
    ``gain[e, n, j(, k)]`` of transmitter ``index[e, n, j]``, slot 0 the own link): the
    interference of the kept links plus pbar_k D_n (docs/model.md#sparse-interference)."""
    from cosim.kernels.subband_sparse import heard_sparse

    gain = gain if gain.ndim == 4 else gain[..., None]
    subbands = gain.shape[3]
    on = ((mask[..., None] >> np.arange(subbands)) & 1).astype(bool) & tx[..., None]
    count = np.maximum(on.sum(axis=-1, keepdims=True), 1)
    p_k = np.where(on, power[..., None] / count, 0.0)  # [E, M, K]
    heard = np.empty(p_k.shape)
    heard_sparse(np.ascontiguousarray(gain), index, dropped, p_k, float(noise_mw), heard)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(on, 10.0 * np.log10(p_k * gain[:, :, 0, :] / heard), np.nan)


@dataclass
class Allocation:
    """A scheme's decision for one (sub-)slot, over the batch [E, N]:

    - ``power_mw`` (float [E, N], mW, finite, in [0, ``p_max_mw``]): each sensor's transmit
      power (with sub-bands, its total, split evenly over its sub-bands);
    - ``active`` (bool [E, N]): who may transmit (only those with data do);
    - ``isolated``: no interference at all (the no-interference benchmark);
    - ``only``: the one subnetwork that may transmit (round robin): the engine then works on
      that subnetwork alone, which must agree with ``active``;
    - ``subbands`` (int64 [E, N], K > 1 only): each subnetwork's sub-band bit mask (bit k:
      sub-band k, each in 1 .. 2^K - 1); ``None``: every sub-band;
    - ``downlink_power_mw`` (float [E, N], mW, in [0, the scenario's
      ``radio.downlink_power_dbm``], ``radio.downlink: over_the_air`` only): each access
      point's power for its command in the downlink part of the TTI (0: no command sent);
      ``None``: the scenario's fixed power. Read from the TTI's last sub-slot.

    The engine checks the first decision of every batch
    ([`check_allocation`][cosim.schemes.base.check_allocation]); an unusable one ends the run
    with a [`SchemeFailure`][cosim.errors.SchemeFailure] naming the scheme.

    Parameters
    ----------
    power_mw : numpy.ndarray
        float [E, N] mW, finite, in [0, ``p_max_mw``].
    active : numpy.ndarray
        bool [E, N]: who may transmit.
    isolated : bool, default False
        Every link sees noise only.
    only : int, optional
        The one subnetwork that may transmit.
    subbands : numpy.ndarray, optional
        int64 [E, N] sub-band bit masks (K > 1 only).
    downlink_power_mw : numpy.ndarray, optional
        float [E, N] mW: the access points' downlink powers (over the air only).

    Examples
    --------
    >>> import numpy as np
    >>> from cosim import Allocation
    >>> from cosim.schemes.base import check_allocation
    >>> ok = Allocation(power_mw=np.full((2, 3), 1.0), active=np.ones((2, 3), bool))
    >>> check_allocation(ok, (2, 3), p_max_mw=1.0, subbands=1)  # no error: usable
    >>> check_allocation(Allocation(ok.power_mw * 2, ok.active), (2, 3), 1.0, 1)
    Traceback (most recent call last):
    ...
    cosim.errors.AllocationError: Allocation.power_mw holds 2 mW, above the radio's Pmax of 1 mW
    """

    power_mw: np.ndarray
    active: np.ndarray
    isolated: bool = False
    only: int | None = None
    subbands: np.ndarray | None = None
    downlink_power_mw: np.ndarray | None = None


def check_allocation(alloc: Any, shape: tuple[int, int], p_max_mw: float, subbands: int,
                     downlink_max_mw: float | None = None) -> None:
    """[`AllocationError`][cosim.errors.AllocationError] unless ``alloc`` is an
    [`Allocation`][cosim.schemes.base.Allocation] whose fields have the shapes, dtypes and ranges
    its docstring states (``downlink_max_mw``: the access points' largest downlink power)."""
    if not isinstance(alloc, Allocation):
        raise AllocationError(f"allocate returned {type(alloc).__name__}, not an Allocation")
    for name, want in (("power_mw", "f"), ("active", "b")):
        v = getattr(alloc, name)
        if not isinstance(v, np.ndarray) or v.shape != shape:
            got = v.shape if isinstance(v, np.ndarray) else type(v).__name__
            raise AllocationError(f"Allocation.{name} must be an array of shape {shape} "
                                  f"[episodes, subnetworks], not {got}")
        if v.dtype.kind != want and not (want == "f" and v.dtype.kind in "iu"):
            raise AllocationError(f"Allocation.{name} must be of dtype "
                                  f"{'float' if want == 'f' else 'bool'}, not {v.dtype}")
    p = alloc.power_mw
    if not np.isfinite(p).all():
        raise AllocationError("Allocation.power_mw holds NaN or infinite powers")
    if (p < 0).any():
        raise AllocationError(f"Allocation.power_mw holds a negative power ({p.min():g} mW)")
    if (p > p_max_mw * (1 + 1e-12)).any():
        raise AllocationError(f"Allocation.power_mw holds {p.max():g} mW, above the radio's "
                              f"Pmax of {p_max_mw:g} mW")
    if alloc.subbands is not None:
        m = alloc.subbands
        if subbands < 2:
            raise AllocationError("Allocation.subbands given, but the radio has one band")
        if not isinstance(m, np.ndarray) or m.shape != shape or m.dtype.kind not in "iu":
            raise AllocationError(f"Allocation.subbands must be an int64 array of shape "
                                  f"{shape} (bit masks)")
        if ((m < 1) | (m >= 1 << subbands)).any():
            raise AllocationError(f"Allocation.subbands holds a mask outside 1 .. "
                                  f"{(1 << subbands) - 1} (an unknown or no sub-band of "
                                  f"K = {subbands})")
    d = alloc.downlink_power_mw
    if d is not None:
        if not isinstance(d, np.ndarray) or d.shape != shape or d.dtype.kind not in "fiu":
            raise AllocationError(f"Allocation.downlink_power_mw must be a float array of shape "
                                  f"{shape} [episodes, subnetworks]")
        top = p_max_mw if downlink_max_mw is None else downlink_max_mw
        if not np.isfinite(d).all() or (d < 0).any() or (d > top * (1 + 1e-12)).any():
            raise AllocationError(f"Allocation.downlink_power_mw must be finite and in "
                                  f"[0, {top:g}] mW (radio.downlink_power_dbm)")
    if alloc.only is not None and not 0 <= int(alloc.only) < shape[1]:
        raise AllocationError(f"Allocation.only = {alloc.only} is no subnetwork")


class Parameterised:
    """Declared, validated parameters: ``PARAMS`` maps each name to ``(type, default, check,
    explanation)`` (``check`` a predicate or ``None``); a class with tunable parameters names
    their typed policy in ``POLICY`` ([`cosim.policy`][cosim.policy]). Schemes, allocators and power
    policies share this, built-in or plugin alike.

    Parameters
    ----------
    name : str
        The name it goes by: a scheme's name in the scenario (``schemes.<name>``), or that of
        the scheme an allocator or a power policy serves.
    params : Mapping[str, Any]
        Its parameters, validated against ``PARAMS``
        ([`validate_params`][cosim.schemes.base.Parameterised.validate_params]).
    """

    PARAMS: ClassVar[Mapping[str, tuple[type, Any, Any, str]]] = {}
    POLICY: ClassVar[type[Policy] | None] = None
    MEDIA: ClassVar[tuple[str, ...]] = ("dense",)
    """The radio media (``radio.interference.medium``) the class runs on, of
    [`cosim.registry.MEDIA_KINDS`][cosim.registry.MEDIA_KINDS]: ``("dense",)`` unless it
    declares more. A class that reads ``view.medium`` only through what both media give
    alike (``direct``, ``noise_mw``,
    [`interferer_gain`][cosim.sparse_medium.interferer_gain]) or reads the sparse layout
    where it is sparse ([`SparseMedium`][cosim.sparse_medium.SparseMedium]) declares
    ``("dense", "sparse")``; one that does not is refused on the sparse medium in one line
    ([`cosim.engine.sparse_refusal`][cosim.engine.sparse_refusal])."""

    def __init__(self, name: str, params: Mapping[str, Any]) -> None:
        self.name = name
        self.params = dict(params)

    @classmethod
    def media(cls) -> tuple[str, ...]:
        """The media of ``MEDIA``, checked
        ([`PluginError`][cosim.registry.PluginError] if it is not a tuple of media names)."""
        return registry.check_media(cls.label(), cls)

    @classmethod
    def label(cls) -> str:
        """The class's ``kind`` or, for a plugin that sets none, its name."""
        return str(getattr(cls, "kind", None) or cls.__name__)

    @classmethod
    def validate_params(cls, params: Mapping[str, Any], prefix: str) -> dict[str, Any]:
        """Check ``params`` against ``PARAMS`` with the scenario's typed loader
        ([`cosim.schema.coerce`][cosim.schema.coerce]: the same types and messages as every scenario
        key); fill defaults; raise [`FieldError`][cosim.schema.FieldError] on unknown keys."""
        for k in params:
            check(k in cls.PARAMS, f"{prefix}.{k}", f"unknown parameter for {cls.label()} "
                  f"(known: {', '.join(sorted(cls.PARAMS)) or 'none'})")
        out: dict[str, Any] = {}
        for k, (tp, default, ok, why) in cls.PARAMS.items():
            v = coerce(params.get(k, default), tp, f"{prefix}.{k}")
            check(ok is None or bool(ok(v)), f"{prefix}.{k}", why)
            out[k] = v
        return out


class Scheme(Parameterised, ABC):
    """Base of all schemes: built-in (``kind`` is its scenario name) or plugin. A scheme
    decides, every (sub-)slot, who transmits at what power:
    [`allocate`][cosim.schemes.base.Scheme.allocate] gets a
    [`SlotView`][cosim.schemes.base.SlotView] and returns an
    [`Allocation`][cosim.schemes.base.Allocation]. ``subslots`` > 1 splits the TTI (round robin);
    ``FEEDBACK = True`` asks the engine to keep
    [`SlotView.delivered`][cosim.schemes.base.SlotView.delivered].

    A subclass sets ``kind`` (a plugin may leave it out: its class name is used), declares
    its parameters in ``PARAMS`` (name -> ``(type, default, check, explanation)``, validated
    by [`validate_params`][cosim.schemes.base.Parameterised.validate_params] like every
    scenario key) and implements [`allocate`][cosim.schemes.base.Scheme.allocate]. A scenario
    names it by kind, entry point or import path ([`cosim.registry`][cosim.registry]);
    [`simulate`][cosim.engine.simulate] also takes the class or an instance.

    Parameters
    ----------
    name : str
        The scheme's name in the scenario (``schemes.<name>``).
    params : Mapping[str, Any]
        Its parameters, validated against ``PARAMS`` (defaults filled in).

    Examples
    --------
    >>> import numpy as np
    >>> from cosim import Allocation, Scheme, load_scenario, simulate
    >>> class Share(Scheme):  # every sensor with data at a share of Pmax
    ...     kind = "share"
    ...     PARAMS = {"share": (float, 0.5, lambda v: 0 < v <= 1, "must be in (0, 1]")}
    ...     def allocate(self, view):
    ...         power = np.full(view.nonempty.shape, self.params["share"] * view.p_max_mw)
    ...         return Allocation(power_mw=power, active=view.nonempty.copy())
    >>> Share.validate_params({}, "schemes.share")
    {'share': 0.5}
    >>> sc = load_scenario("scenarios/n30.yaml", overrides=["horizon_steps=50"])
    >>> res = simulate(sc, Share("quarter", {"share": 0.25}), episodes=1)
    >>> res.scheme, res.mean_lqr.shape
    ('quarter', (1, 30))
    """

    kind: ClassVar[str]
    subslots: int = 1
    FEEDBACK: ClassVar[bool] = False

    @classmethod
    def media_refusal(cls, params: Mapping[str, Any], medium: str) -> tuple[str, str] | None:
        """Why the scheme with ``params`` cannot run on ``medium`` (``dense`` or ``sparse``):
        ``(part, why)``, ``part`` the key under ``schemes.<name>`` that is refused (``kind``
        for the scheme's own class; a ``subband`` scheme names its ``allocator`` or
        ``power``), or ``None`` if it runs there (its class's ``MEDIA``).

        Parameters
        ----------
        params : Mapping[str, Any]
            The scheme's validated parameters.
        medium : str
            ``dense`` or ``sparse``.

        Returns
        -------
        tuple of (str, str), or None
            The refused key's last part and why, in words.

        Examples
        --------
        >>> from cosim import Allocation, Scheme
        >>> class Reads(Scheme):  # no MEDIA: dense only
        ...     def allocate(self, view):
        ...         return Allocation(view.medium.gain.diagonal(0, 1, 2), view.nonempty)
        >>> Reads.media_refusal({}, "dense") is None
        True
        >>> Reads.media_refusal({}, "sparse")[0]
        'kind'
        """
        return _media_refusal("scheme", cls.label(), cls.media(), medium, "kind")

    def start_batch(self, medium: RadioMedium) -> None:  # noqa: B027 - optional hook
        """Called once per episode batch before the first TTI."""

    def channel_changed(self, medium: RadioMedium) -> None:  # noqa: B027 - optional hook
        """Called when the gains moved (block or AR(1) fading, motion)."""

    @abstractmethod
    def allocate(self, view: SlotView) -> Allocation:
        """Powers and transmitting set of one (sub-)slot.

        Parameters
        ----------
        view : SlotView
            What the scheme may look at (its arrays are reused by the engine: copy what you
            keep).

        Returns
        -------
        Allocation
            The decision, over the batch [E, N].
        """

    def stats(self) -> dict[str, Any]:
        """Scheme-specific counters for the run summary (e.g. solver fallbacks)."""
        return {}


class Allocator(Parameterised, ABC):
    """A sub-band allocator of a ``kind: subband`` scheme (``allocator: ...``): every TTI,
    the sub-bands each subnetwork uses, as bit masks (bit k: sub-band k). Its parameters sit
    beside the scheme's (``schemes.x: {kind: subband, allocator: mylab:Mine, alpha: 2}``).
    Built as every [`Parameterised`][cosim.schemes.base.Parameterised] is, from the name of the
    scheme it serves and its validated parameters.

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> from cosim import Allocator
    >>> class FirstBand(Allocator):
    ...     def assign(self, view):
    ...         return np.ones(view.nonempty.shape, dtype=np.int64)  # bit 0: sub-band 0
    >>> FirstBand.label()  # a plugin without a kind: its class name
    'FirstBand'
    >>> FirstBand("x", {}).assign(SimpleNamespace(nonempty=np.ones((1, 3), bool)))
    array([[1, 1, 1]])
    """

    def start_batch(self, medium: RadioMedium) -> None:  # noqa: B027 - optional hook
        """Called once per episode batch before the first TTI."""

    @abstractmethod
    def assign(self, view: SlotView) -> np.ndarray:
        """int64 [E, N]: each subnetwork's sub-band bit mask for this TTI (each in
        1 .. 2^K - 1; K = ``view.medium.gain.shape[3]``)."""


class PowerPolicy(Parameterised, ABC):
    """A power policy of a ``kind: subband`` scheme (``power: ...``): each subnetwork's total
    transmit power (mW, split evenly over its sub-bands), given the sub-bands it uses.

    Built as an [`Allocator`][cosim.schemes.base.Allocator] is.

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> from cosim import PowerPolicy
    >>> class PerBand(PowerPolicy):
    ...     PARAMS = {"mw": (float, 0.5, lambda v: v > 0, "must be > 0 mW")}
    ...     def power(self, view, masks):  # mw per sub-band used, at most Pmax
    ...         used = np.array([[bin(int(m)).count("1") for m in row] for row in masks])
    ...         return np.minimum(view.p_max_mw, self.params["mw"] * used)
    >>> policy = PerBand("x", PerBand.validate_params({}, "schemes.x"))
    >>> policy.power(SimpleNamespace(p_max_mw=1.0), np.array([[1, 3, 7]]))
    array([[0.5, 1. , 1. ]])
    """

    def start_batch(self, medium: RadioMedium) -> None:  # noqa: B027 - optional hook
        """Called once per episode batch before the first TTI."""

    @abstractmethod
    def power(self, view: SlotView, masks: np.ndarray) -> np.ndarray:
        """float [E, N] mW in [0, ``view.p_max_mw``]: the power of each subnetwork."""


def _media_refusal(role: str, name: str, media: tuple[str, ...], medium: str, part: str
                   ) -> tuple[str, str] | None:
    """(part, why) if ``media`` does not hold ``medium``: the one-line reason of
    [`Scheme.media_refusal`][cosim.schemes.base.Scheme.media_refusal]."""
    if medium in media:
        return None
    return part, (f"the plugin {role} {name!r} may read the whole gain matrix (its class "
                  f"declares MEDIA = {media!r}; one that reads the neighbour lists declares "
                  "('dense', 'sparse'): docs/extending.md#sparse)")


for _role, _base in (("scheme", Scheme), ("allocator", Allocator), ("power", PowerPolicy)):
    registry.register_base(_role, _base)
