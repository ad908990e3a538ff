"""Max product rate (MPR): at every TTI the sensors with data get the powers that maximise
the product of their Shannon rates (paper Sec. IV-B, the "Max Prod Rate" benchmark).

    p* = argmax_{p_lo <= p_n <= Pmax}  sum_{n in A} log R_n(p)               (eq. (5))

The scheme knows the full channel gain matrix (CICA does not). The optimiser is the batched
projected-Newton method of [`cosim.schemes.mpr_solver`][cosim.schemes.mpr_solver], which works in
the log-power domain where the problem is concave, so its optimum is the global one.

Two things keep it cheap inside the TTI loop:

* the channel is static within an episode, so the optimum depends only on the active set A:
  solutions are cached per (episode, A) and a repeated set costs one lookup;
* a set not seen before is solved warm-started from the episode's previous TTI's powers.

The cache key packs A into the bits of an integer, so it is used when the bit count of
``N`` plus that of the batch size fits in 62 bits (N <= 55 for batches of 100); beyond that
MPR solves every TTI. Each episode caches at most ``cache_per_episode`` sets, so an
episode's result never depends on which other episodes share its batch.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cosim.medium import RadioMedium
from cosim.radio import dbm_to_mw
from cosim.schemes.base import Allocation, Scheme, SlotView
from cosim.schemes.mpr_solver import SolverSettings, cross_gain_t, solve, solve_compiled
from cosim.sparse_medium import SparseMedium


class _SetCache:
    """Solutions keyed by an int64 (episode, active set) code: a sorted main array plus a
    small sorted pending array merged in now and then, searched with ``searchsorted``."""

    MERGE_AT = 4096

    def __init__(self, n: int, episodes: int, per_episode: int) -> None:
        self.n = n
        self.per_episode = per_episode
        self.count = np.zeros(episodes, dtype=np.int64)
        self.keys = np.zeros(0, dtype=np.int64)
        self.vals = np.zeros((0, n))
        self.pkeys = np.zeros(0, dtype=np.int64)
        self.pvals = np.zeros((0, n))

    def lookup(self, codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hit mask and cached log-powers (rows of misses are garbage) for ``codes``."""
        hit = np.zeros(codes.size, dtype=bool)
        out = np.zeros((codes.size, self.n))
        for keys, vals in ((self.keys, self.vals), (self.pkeys, self.pvals)):
            if keys.size == 0:
                continue
            pos = np.minimum(np.searchsorted(keys, codes), keys.size - 1)
            found = ~hit & (keys[pos] == codes)
            out[found] = vals[pos[found]]
            hit |= found
        return hit, out

    def insert(self, codes: np.ndarray, episodes: np.ndarray, q: np.ndarray) -> None:
        """Store new (distinct) codes, up to ``per_episode`` entries per episode."""
        room = self.count[episodes] < self.per_episode
        if not room.any():
            return
        codes, episodes, q = codes[room], episodes[room], q[room]
        self.count[episodes] += 1  # episodes are distinct within one TTI
        keys = np.concatenate([self.pkeys, codes])
        vals = np.concatenate([self.pvals, q])
        order = np.argsort(keys, kind="stable")
        self.pkeys, self.pvals = keys[order], vals[order]
        if self.pkeys.size >= self.MERGE_AT:
            keys = np.concatenate([self.keys, self.pkeys])
            vals = np.concatenate([self.vals, self.pvals])
            order = np.argsort(keys, kind="stable")
            self.keys, self.vals = keys[order], vals[order]
            self.pkeys, self.pvals = self.pkeys[:0], self.pvals[:0]


class MaxProdRate(Scheme):
    """The MPR benchmark: per-TTI global optimum of the sum of log rates."""

    kind = "mpr"
    MEDIA = ("dense", "sparse")
    PARAMS = {
        "p_min_dbm": (float, -40.0, lambda v: -200.0 < v < 100.0,
                      "must be a power in dBm (the lower bound p_lo > 0; default -40 dBm)"),
        "grad_tol": (float, 1e-6, lambda v: v > 0,
                     "must be > 0 (projected-gradient stopping tolerance in log-power)"),
        "max_iter": (int, 50, lambda v: v >= 1, "must be >= 1 (Newton iterations per solve)"),
        "max_backtracks": (int, 30, lambda v: v >= 1,
                           "must be >= 1 (step halvings per line search)"),
        "armijo": (float, 1e-4, lambda v: 0 < v < 0.5, "must be in (0, 0.5)"),
        "damping": (float, 1e-9, lambda v: v >= 0,
                    "must be >= 0 (relative Levenberg damping of the Newton system)"),
        "solver": (str, "compiled", lambda v: v in ("compiled", "numpy"),
                   "must be compiled (per-problem kernel on the active set) or numpy "
                   "(the batched reference)"),
        "cache": (bool, True, None, "must be true or false"),
        "cache_per_episode": (int, 4096, lambda v: v >= 0,
                              "must be >= 0 (active sets cached per episode)"),
        "neighbourhood": (int, 64, lambda v: 1 <= v <= 10**6,
                          "must be a whole number >= 1 (subnetworks per MPR problem on the "
                          "sparse medium)"),
    }

    def __init__(self, name: str, params: dict[str, Any]) -> None:
        super().__init__(name, params)
        self._reset_stats()

    def _reset_stats(self) -> None:
        self._stats = {"solves": 0, "cache_hits": 0, "newton_iterations": 0, "fallbacks": 0}

    def start_batch(self, medium: RadioMedium) -> None:
        """Precompute the interference gains (on the sparse medium: the interference
        neighbourhoods, docs/mpr.md#sparse); reset warm starts, cache and counters."""
        e, n = medium.direct.shape
        self.sparse = medium if isinstance(medium, SparseMedium) else None
        if self.sparse is not None:
            self._sparse_batch(self.sparse)
            return
        self.cross_t = cross_gain_t(medium.gain)
        self.direct = medium.direct
        self.noise_mw = medium.noise_mw
        self.q: np.ndarray | None = None  # the previous TTI's log-powers (first allocation)
        self.settings: SolverSettings | None = None
        ep_bits = max(1, int(e - 1).bit_length())
        use = self.params["cache"] and self.params["cache_per_episode"] > 0 and n + ep_bits <= 62
        self.cache = _SetCache(n, e, self.params["cache_per_episode"]) if use else None
        self.weights = (np.int64(1) << np.arange(n, dtype=np.int64)) if use else None
        self.episodes = e
        self._reset_stats()

    def _sparse_batch(self, medium: SparseMedium) -> None:
        """The sparse medium's MPR: no cache (a neighbourhood's optimum also depends on the
        powers outside it), neighbourhoods from the kept links."""
        from cosim.kernels.subband_sparse import out_lists
        from cosim.schemes.mpr_kernel import neighbourhoods

        self.gain = np.ascontiguousarray(medium.gain)
        index = np.ascontiguousarray(medium.index)
        self.hood = neighbourhoods(self.gain, index, self.params["neighbourhood"])
        self.outs = out_lists(index)  # who keeps each transmitter: the prices' receivers
        self.noise_mw = medium.noise_mw
        self.q = None
        self.settings = None
        self.cache, self.weights = None, None
        self.episodes = medium.gain.shape[0]
        self._reset_stats()

    def channel_changed(self, medium: RadioMedium) -> None:
        """Block fading redrew the gains: new interference gains and an empty cache (the
        cached optima belong to the old channel); the warm start is kept."""
        if isinstance(medium, SparseMedium):  # the neighbourhoods follow the kept links
            q, settings, stats = self.q, self.settings, dict(self._stats)
            self._sparse_batch(medium)
            self.q, self.settings, self._stats = q, settings, stats
            return
        self.cross_t = cross_gain_t(medium.gain)
        self.direct = medium.direct
        if self.cache is not None:
            e, n = medium.direct.shape
            self.cache = _SetCache(n, e, self.params["cache_per_episode"])

    def _settings(self, p_max_mw: float) -> SolverSettings:
        pr = self.params
        p_min = min(float(dbm_to_mw(pr["p_min_dbm"])), p_max_mw)
        return SolverSettings(p_min_mw=p_min, p_max_mw=p_max_mw, grad_tol=pr["grad_tol"],
                              max_iter=pr["max_iter"], armijo=pr["armijo"],
                              max_backtracks=pr["max_backtracks"], damping=pr["damping"])

    def optimise(self, active: np.ndarray, p_max_mw: float) -> np.ndarray:
        """Optimal log-powers ``q[E, N]`` (log mW) for the active sets, from cache or solver."""
        if self.settings is None or self.settings.p_max_mw != p_max_mw or self.q is None:
            self.settings = self._settings(p_max_mw)
            self.q = np.full(active.shape, np.log(p_max_mw))  # cold start: everyone at Pmax
        if self.sparse is not None:
            return self._optimise_sparse(active)
        q = self.q.copy()
        busy = np.flatnonzero(active.any(axis=1))
        todo = busy
        codes = None
        cache, weights = self.cache, self.weights  # both set, or both None
        if cache is not None and weights is not None and busy.size:
            # code = (bit pattern of A) * E + episode: unique per (episode, set)
            codes = (active[busy].astype(np.int64) @ weights) * self.episodes + busy
            hit, cached = cache.lookup(codes)
            q[busy[hit]] = np.where(active[busy[hit]], cached[hit], q[busy[hit]])
            self._stats["cache_hits"] += int(hit.sum())
            todo, codes = busy[~hit], codes[~hit]
        if todo.size:
            solver = solve_compiled if self.params["solver"] == "compiled" else solve
            res = solver(self.cross_t[todo], self.direct[todo], active[todo], self.noise_mw,
                         q[todo], self.settings)
            q[todo] = res.q
            self._stats["solves"] += int(todo.size)
            self._stats["newton_iterations"] += int(res.iterations.sum())
            self._stats["fallbacks"] += int((~res.converged).sum())
            if cache is not None and codes is not None:
                # only converged optima are worth reusing; a fallback is solved afresh next time
                ok = res.converged
                cache.insert(codes[ok], todo[ok], res.q[ok])
        self.q = q
        return q

    def _optimise_sparse(self, active: np.ndarray) -> np.ndarray:
        """MPR within each interference neighbourhood
        ([`solve_neighbourhoods`][cosim.schemes.mpr_kernel.solve_neighbourhoods])."""
        from cosim.schemes.mpr_kernel import solve_neighbourhoods

        medium, st = self.sparse, self.settings
        assert medium is not None and st is not None and self.q is not None  # optimise()
        lo, hi = float(np.log(st.p_min_mw)), float(np.log(st.p_max_mw))
        q, it, conv, solves = solve_neighbourhoods(
            self.gain, medium.index, medium.dropped, np.ascontiguousarray(active), self.q,
            self.hood, self.outs, float(self.noise_mw),
            (lo, hi, st.grad_tol, st.max_iter, st.armijo, st.max_backtracks, st.damping))
        self._stats["solves"] += int(solves.sum())
        self._stats["newton_iterations"] += int(it.sum())
        self._stats["fallbacks"] += int((~conv).sum())
        self.q = q
        return q

    def allocate(self, view: SlotView) -> Allocation:
        active = view.nonempty
        q = self.optimise(active, view.p_max_mw)
        return Allocation(np.where(active, np.exp(q), 0.0), active)

    def stats(self) -> dict[str, Any]:
        return dict(self._stats)
