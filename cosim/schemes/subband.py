"""Joint sub-band and power allocation: a scheme is an allocator (which sub-bands) plus a
power policy (how much), the paper's future work and the authors' follow-up.

``kind: subband`` with ``allocator`` and ``power`` (and their parameters beside them), e.g.
``schemes.sisa_cica: {kind: subband, allocator: sisa, power: cica, update_ms: 10}``. The
radio has K = ``radio.subbands`` sub-bands; a subnetwork's total power is split evenly over
the sub-bands it uses and each used sub-band sees co-channel interference only
([`cosim.kernels.subband_medium`][cosim.kernels.subband_medium]). Allocators (the algorithms:
[`cosim.allocators`][cosim.allocators]):

- ``fixed_random``: one uniform sub-band per subnetwork, drawn once per episode;
- ``random``: redrawn every ``update_ms``;
- ``sisa``: the authors' sequential iterative allocation, ``sweeps`` sweeps re-run every
  ``update_ms`` on the current gains from the current assignment (a random one at t = 0);
- ``sequential_greedy``: the authors' sequential greedy, re-run every ``update_ms``;
- ``colouring``: centralised graph colouring (networkx's greedy colouring with interchange,
  compiled over the batch: [`cosim.allocators.colouring_batch`][cosim.allocators.colouring_batch]),
  re-run every ``update_ms``;
- ``least_interfered``: each access point the sub-band of least interference plus noise it
  sensed, averaged over the last ``sensing_window_ms`` TTIs, re-chosen every ``update_ms``;
- ``control_aware``: the authors' control-aware switching
  ([`cosim.policy.ControlAwarePolicy`][cosim.policy.ControlAwarePolicy]): from the sensed averages,
  a plant with LQR cost J < S2 uses its best sub-band, S2 <= J < S3 its two best, J >= S3 all (for K
  != 3: 1, min(2, K) and K), each TTI, at the logistic power on J (its ``power`` parameter is not
  used).

Power policies: ``fixed`` (``power_mw``), ``cica`` (``k``, ``eta0`` on the plant's cost) and
``mpr``: max product rate within each sub-band's co-channel set (paper Sec. IV-B per
sub-band): on sub-band k the subnetworks assigned to it with data get the powers that
maximise the product of their rates on k, the solver and cache of
[`cosim.schemes.mpr`][cosim.schemes.mpr] run once per sub-band on that sub-band's gains
(``p_min_dbm`` as MPR's). It needs one sub-band per subnetwork, so every allocator but
``control_aware``. Sensing: what an access point n hears on sub-band k in a TTI is the interference
plus noise sum_{m != n} p_{m,k} g_{m,n,k} + sigma_k^2 of that TTI's transmissions (before any). The
centralised allocators use the channel of the TTI they run in (their channel knowledge).

On the sparse medium ([`cosim.sparse_medium.SparseMedium`][cosim.sparse_medium.SparseMedium])
the allocators and the sensing read the neighbour lists only
([`cosim.kernels.subband_sparse`][cosim.kernels.subband_sparse]; docs/subbands.md#sparse) and
``power: mpr`` solves within each interference neighbourhood of each sub-band (of at most
``neighbourhood`` subnetworks, [`cosim.schemes.mpr`][cosim.schemes.mpr]'s parameter).
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np

from cosim import allocators, registry
from cosim.errors import AllocationError
from cosim.kernels.subband_sparse import (
    greedy_sparse_run,
    heard_sparse,
    in_order,
    out_lists,
    sisa_graph,
    sisa_sparse_run,
)
from cosim.medium import RadioMedium
from cosim.policy import CicaPolicy, ControlAwarePolicy
from cosim.rng import Stream, generator
from cosim.schema import FieldError, check
from cosim.schemes.base import (
    Allocation,
    Allocator,
    PowerPolicy,
    Scheme,
    SlotView,
    _media_refusal,
)
from cosim.schemes.cica import cica_power
from cosim.schemes.mpr import MaxProdRate
from cosim.sparse_medium import SparseMedium

ALLOCATORS = ("fixed_random", "random", "sisa", "sequential_greedy", "colouring",
              "least_interfered", "control_aware")
POWERS = ("fixed", "cica", "mpr")
for _name in ALLOCATORS:  # on the sparse medium: the neighbour graph (module docstring)
    registry.declare_media("allocator", _name, ("dense", "sparse"))
for _name in POWERS:
    registry.declare_media("power", _name, ("dense", "sparse"))


class SubbandScheme(Scheme):
    """An allocator plus a power policy on K sub-bands (the module docstring)."""

    kind = "subband"
    MEDIA = ("dense", "sparse")  # its allocator's and power's own: media_refusal
    _gens: list[np.random.Generator]  # the allocation streams of the batch's episodes
    _gens_for: np.ndarray | None
    PARAMS = {
        "allocator": (str, "fixed_random", None, ""),  # resolved by cosim.registry
        "power": (str, "fixed", None, ""),
        "update_ms": (int, 10, lambda v: 1 <= v <= 10**6, "must be a whole number of ms >= 1"),
        "sweeps": (int, 10, lambda v: 1 <= v <= 1000, "must be in [1, 1000]"),
        "sensing_window_ms": (int, 10, lambda v: 1 <= v <= 1000, "must be in [1, 1000] ms"),
        "power_mw": (float, 1.0, lambda v: v > 0, "must be > 0 mW"),
        "k": (float, CicaPolicy.PAPER["k"], lambda v: v > 0, "must be > 0"),
        "eta0": (float, CicaPolicy.PAPER["eta0"], lambda v: v >= 0, "must be >= 0"),
        "s2": (float, 100.0, lambda v: v >= 0, "must be >= 0"),
        "s3": (float, 150.0, lambda v: v >= 0, "must be >= 0"),
        "p_min_dbm": (float, -40.0, lambda v: -200.0 < v < 100.0,
                      "must be a power in dBm (power mpr: the lower bound p_lo > 0)"),
        "neighbourhood": (int, 64, lambda v: 1 <= v <= 10**6,
                          "must be a whole number >= 1 (power mpr on the sparse medium: "
                          "subnetworks per problem)"),
    }

    @staticmethod
    def plugins(params: Any, prefix: str) -> dict[str, type[Allocator] | type[PowerPolicy]]:
        """The plugin classes of ``params``' allocator and power (role -> class; a built-in
        is not listed), resolved by [`cosim.registry`][cosim.registry];
        [`FieldError`][cosim.schema.FieldError] naming the key when one cannot be."""
        out = {}
        for role, default in (("allocator", "fixed_random"), ("power", "fixed")):
            try:
                found = registry.resolve(role, params.get(role, default))
            except registry.PluginError as exc:
                raise FieldError(f"{prefix}.{role}", exc.message) from None
            if isinstance(found.target, type):
                out[role] = found.target
        return out

    @classmethod
    def media_refusal(cls, params: Any, medium: str) -> tuple[str, str] | None:
        """[`Scheme.media_refusal`][cosim.schemes.base.Scheme.media_refusal]: the allocator's
        and the power's media ([`cosim.registry.media`][cosim.registry.media]: a plugin's
        ``MEDIA``, a built-in's declaration), then the scheme's own."""
        for role, default in (("allocator", "fixed_random"), ("power", "fixed")):
            name = params.get(role, default)
            refused = _media_refusal(role, name, registry.media(role, name), medium, role)
            if refused is not None:
                return refused
        return super().media_refusal(params, medium)

    @classmethod
    def validate_params(cls, params: Any, prefix: str) -> dict[str, Any]:
        """The parameters ([`Scheme.validate_params`][cosim.schemes.base.Scheme.validate_params])
        and S2 <= S3; a plugin allocator's or power's own parameters (its ``PARAMS``) sit beside
        them."""
        plugins = cls.plugins(params, prefix)
        theirs = {k for p in plugins.values() for k in p.PARAMS}
        out = super().validate_params({k: v for k, v in params.items() if k in cls.PARAMS
                                       or k not in theirs}, prefix)
        for plugin in plugins.values():
            out.update(plugin.validate_params({k: v for k, v in params.items()
                                               if k in plugin.PARAMS}, prefix))
        check(out["s3"] >= out["s2"], f"{prefix}.s3",
              f"must be >= s2 = {out['s2']:g} (a plant uses more sub-bands as its cost grows)")
        check(not (out["power"] == "mpr" and out["allocator"] == "control_aware"),
              f"{prefix}.power", "mpr needs one sub-band per subnetwork; control_aware "
              "switching uses several (it has its own logistic power)")
        return out

    def __init__(self, name: str, params: Any) -> None:
        super().__init__(name, params)
        p = self.params
        self.allocator, self.update = p["allocator"], p["update_ms"]
        self.policy = (ControlAwarePolicy.of(p) if self.allocator == "control_aware"
                       else CicaPolicy.of(p) if p["power"] == "cica" else None)
        plugins = self.plugins(p, f"schemes.{name}")
        allocator, power = plugins.get("allocator"), plugins.get("power")
        self.own_allocator = None if allocator is None else cast(Allocator, allocator(name, p))
        self.own_power = None if power is None else cast(PowerPolicy, power(name, p))

    # ---- per batch ---------------------------------------------------------------------
    def start_batch(self, medium: RadioMedium) -> None:
        self.medium = medium
        self._graph_of: np.ndarray | None = None  # the sparse lists' walks are made anew
        for plugin in (self.own_allocator, self.own_power):
            if plugin is not None:
                plugin.start_batch(medium)
        self.subbands = medium.gain.shape[3] if medium.gain.ndim == 4 else 1
        self.assign: np.ndarray | None = None  # [E, N] sub-band of each subnetwork
        self.mask: np.ndarray | None = None
        self.sensed: np.ndarray | None = None  # ring of the last W sensed [E, N, K]
        self.last: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        if self.params["power"] == "mpr":  # one MPR (solver, cache, warm start) per sub-band
            mpr_params = MaxProdRate.validate_params(
                {"p_min_dbm": self.params["p_min_dbm"],
                 "neighbourhood": self.params["neighbourhood"]}, f"schemes.{self.name}")
            self.mpr = [MaxProdRate(f"{self.name}/{k}", mpr_params) for k in range(self.subbands)]
            for k, m in enumerate(self.mpr):
                m.start_batch(self._band(medium, k))

    @staticmethod
    def _band(medium: RadioMedium, k: int) -> RadioMedium:
        """Sub-band k of the medium as a single-band medium (its gains [E, M, N]; on the
        sparse medium its kept links [E, N, slot] and the same lists)."""
        gain = np.ascontiguousarray(medium.gain[..., k])
        if isinstance(medium, SparseMedium):
            return SparseMedium(gain, medium.index, medium.dropped, medium.noise_mw,
                                medium.bandwidth_hz)
        return RadioMedium(gain, medium.noise_mw, medium.bandwidth_hz)

    def channel_changed(self, medium: RadioMedium) -> None:
        """The gains moved (block, AR(1), motion): the per-sub-band MPR problems follow."""
        if self.params["power"] == "mpr":
            for k, m in enumerate(self.mpr):
                m.channel_changed(self._band(medium, k))

    def _rngs(self, view: SlotView) -> list[np.random.Generator]:
        if not hasattr(self, "_gens") or self._gens_for is not view.episodes:
            eps = view.episodes if view.episodes is not None else range(view.nonempty.shape[0])
            self._gens = [generator(view.seed, int(e), Stream.ALLOCATION) for e in eps]
            self._gens_for = view.episodes
        return self._gens

    def _random(self, view: SlotView) -> np.ndarray:
        n = view.nonempty.shape[1]
        return np.stack([allocators.random_assignment(g, n, self.subbands)
                         for g in self._rngs(view)])

    # ---- sensing -----------------------------------------------------------------------
    def _sense(self, view: SlotView) -> np.ndarray:
        """The mean over the window of the interference plus noise each AP heard per sub-band
        in the TTIs before this one (noise only before any transmission)."""
        e, n = view.nonempty.shape
        noise = self.medium.noise_mw
        if self.sensed is None:
            w = self.params["sensing_window_ms"]
            self.sensed = np.full((w, e, n, self.subbands), noise)
            self.filled = 0
        if self.last is not None:  # last TTI: who sent what on which sub-band
            power, mask, tx = self.last
            share = np.where(tx, power / _popcount(mask), 0.0)
            on = ((mask[..., None] >> np.arange(self.subbands)) & 1).astype(bool) & tx[..., None]
            p_k = np.where(on, share[..., None], 0.0)  # [E, M, K]
            g = self.medium.gain  # [E, M, N, K]; sparse: [E, N, slot, K]
            if isinstance(self.medium, SparseMedium):  # the kept links and the background
                heard_sparse(g, self.medium.index, self.medium.dropped,
                             np.ascontiguousarray(p_k), noise,
                             self.sensed[self.filled % len(self.sensed)])
            else:
                heard = np.einsum("emk,emnk->enk", p_k, g)
                own = p_k * np.diagonal(g, axis1=1, axis2=2).transpose(0, 2, 1)
                self.sensed[self.filled % len(self.sensed)] = heard - own + noise
            self.filled += 1
        rows = min(max(self.filled, 1), len(self.sensed))
        return self.sensed[:rows].mean(axis=0)

    # ---- the decision of a TTI ---------------------------------------------------------
    def allocate(self, view: SlotView) -> Allocation:
        if self.subbands == 1:
            raise ValueError(f"scheme {self.name!r} (kind subband) needs radio.subbands >= 2")
        t = view.t
        due = t % self.update == 0
        sensed = self._sense(view) if self.allocator in ("least_interfered",
                                                          "control_aware") else None
        a = self.allocator
        if self.own_allocator is not None:  # a plugin's masks, every TTI
            self.mask = np.asarray(self.own_allocator.assign(view))
            if self.params["power"] == "mpr":
                self.assign = _single_band(self.mask, self.name)
        elif self.assign is None or (due and a not in ("fixed_random",)):
            self.assign = self._assignment(view, sensed)
            self.mask = allocators.masks(self.assign)
        mask = self.mask
        assert mask is not None  # made with the first assignment above
        eta = view.eta_plant
        if self.own_power is not None:
            power = np.asarray(self.own_power.power(view, mask), dtype=np.float64)
        elif a == "control_aware":
            pol = self.policy
            assert isinstance(pol, ControlAwarePolicy) and sensed is not None  # __init__, above
            mask = self._switching(eta, sensed, pol)
            power = cica_power(eta, pol.k, pol.eta0, view.p_max_mw)
        elif self.params["power"] == "mpr":
            power = np.zeros(eta.shape)
            for k, m in enumerate(self.mpr):  # the co-channel sets are disjoint
                on = view.nonempty & (self.assign == k)
                power = np.where(on, np.exp(m.optimise(on, view.p_max_mw)), power)
        elif self.policy is not None:
            power = cica_power(eta, self.policy.k, self.policy.eta0, view.p_max_mw)
        else:
            power = np.full(eta.shape, min(self.params["power_mw"], view.p_max_mw))
        self.last = (power, mask, view.nonempty.copy())
        return Allocation(power, view.nonempty, subbands=mask)

    def _assignment(self, view: SlotView, sensed: np.ndarray | None) -> np.ndarray:
        a, g = self.allocator, np.ascontiguousarray(self.medium.gain)
        sparse = self.medium if isinstance(self.medium, SparseMedium) else None
        if a in ("fixed_random", "random"):
            return self._random(view)
        if a == "sisa":
            start = self._random(view) if self.assign is None else self.assign.copy()
            if sparse is not None:  # on the neighbour graph (cosim/kernels/subband_sparse.py)
                sisa_sparse_run(g, self._graph(sparse, "sisa"), sparse.dropped, start,
                                self.params["sweeps"])
            else:
                allocators.sisa_batch(g, start, self.params["sweeps"])
            return start
        if a == "sequential_greedy":
            out = np.zeros(view.nonempty.shape, dtype=np.int64)
            if sparse is not None:
                greedy_sparse_run(g, sparse.index, sparse.dropped, self.subbands, out,
                                  self._graph(sparse, "in"))
            else:
                allocators.greedy_batch(g, self.subbands, out)
            return out
        if a == "colouring":  # compiled over the batch (networkx's algorithm, bit for bit)
            colour = (allocators.colouring_batch(g, self.subbands) if sparse is None else
                      allocators.colouring_sparse_batch(
                          g, sparse.index, self.subbands,
                          (self._graph(sparse, "in"), self._graph(sparse, "out")[0])))
            over = colour >= self.subbands
            gens = self._rngs(view)
            for e in np.flatnonzero(over.any(axis=1)):  # fold them as colouring() does
                colour[e, over[e]] = gens[e].integers(0, self.subbands, int(over[e].sum()))
            return colour
        # least_interfered and control_aware: the least sensed sub-band
        assert sensed is not None  # allocate senses for these two allocators
        return allocators.least_interfered(sensed)

    def _graph(self, medium: SparseMedium, what: str) -> Any:
        """The neighbour graph's walks (``sisa``:
        [`sisa_graph`][cosim.kernels.subband_sparse.sisa_graph], ``in``:
        [`in_order`][cosim.kernels.subband_sparse.in_order], ``out``:
        [`out_lists`][cosim.kernels.subband_sparse.out_lists]) of the medium's lists, made once
        and again only when the lists change."""
        held = getattr(self, "_graph_of", None)
        if held is None or not np.array_equal(held, medium.index):
            self._graph_of = medium.index.copy()
            self._graphs: dict[str, Any] = {}
        if what not in self._graphs:
            make = {"sisa": sisa_graph, "in": in_order, "out": out_lists}[what]
            self._graphs[what] = make(np.ascontiguousarray(medium.index))
        return self._graphs[what]

    def _switching(self, eta: np.ndarray, sensed: np.ndarray,
                   policy: ControlAwarePolicy) -> np.ndarray:
        """The control-aware masks: J < S2: the best sensed sub-band; S2 <= J < S3: the
        min(2, K) best; J >= S3: all K."""
        subbands = self.subbands
        order = np.argsort(sensed, axis=-1, kind="stable")  # best (least heard) first
        count = np.where(eta < policy.s2, 1, np.where(eta < policy.s3, min(2, subbands),
                                                       subbands))
        rank = np.empty_like(order)
        np.put_along_axis(rank, order, np.arange(subbands), axis=-1)  # rank of each sub-band
        use = rank < count[..., None]
        return np.sum(use * (np.int64(1) << np.arange(subbands)), axis=-1).astype(np.int64)

    def stats(self) -> dict[str, Any]:
        if self.params["power"] != "mpr":
            return {}
        out: dict[str, Any] = {}
        for m in self.mpr:  # summed over the sub-bands' solvers
            for key, v in m.stats().items():
                out[key] = out.get(key, 0) + v
        return out


def _single_band(mask: np.ndarray, name: str) -> np.ndarray:
    """The sub-band index of one-bit masks (power mpr needs one sub-band per subnetwork)."""
    mask = np.asarray(mask, dtype=np.int64)
    if ((mask <= 0) | (mask & (mask - 1) != 0)).any():
        raise AllocationError(f"scheme {name!r}: power mpr needs one sub-band per subnetwork, "
                              "but the allocator gave a mask of several (or none)")
    return np.log2(mask).astype(np.int64)


def _popcount(mask: np.ndarray) -> np.ndarray:
    out = np.zeros(mask.shape, dtype=np.int64)
    m = mask.copy()
    while np.any(m):
        out += m & 1
        m >>= 1
    return np.maximum(out, 1)
