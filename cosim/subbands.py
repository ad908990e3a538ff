"""Sub-band allocators of the in-X subnetwork literature: which sub-bands each subnetwork uses.

Every function takes the medium's convention ``gain[m, n, k]`` = power gain from the
transmitter (sensor) of subnetwork m to the receiver (access point) of subnetwork n on
sub-band k, and returns ``assignment[n]``, the sub-band of each subnetwork (an integer in
[0, K)); :func:`masks` turns assignments into the engine's bit masks. Ties always go to the
lowest sub-band index, so each function is deterministic given its inputs.

- :func:`sisa`: the centralised sequential iterative sub-band allocation of the authors'
  follow-up code (github abodedaniel/CADIC, ``Experiments_Scripts/
  Control_aware_joint_power_and_channel.py``);
- :func:`sequential_greedy`: the authors' sequential greedy allocation (same file);
- :func:`colouring`: centralised graph colouring of the strongest-interferer graph (the
  authors' ``System_Environments/static_infactory_env_wCartPole.py``, networkx);
- :func:`least_interfered`: each access point takes the sub-band where it senses the least
  interference plus noise (the distributed greedy baseline of Adeogun et al.);
- :func:`random_assignment`: uniform sub-bands.

:func:`sisa_batch` and :func:`greedy_batch` are the compiled forms the engine runs over the
[episode, subnetwork] batch.
"""

from __future__ import annotations

import numpy as np
from numba import njit


def _check_gain(gain: np.ndarray) -> np.ndarray:
    g = np.asarray(gain, dtype=float)
    if g.ndim != 3 or g.shape[0] != g.shape[1]:
        raise ValueError(f"gain must be [N, N, K] (transmitter, receiver, sub-band), "
                         f"not {g.shape}")
    return g


def interference_weights(gain: np.ndarray) -> np.ndarray:
    """w[n, m, k] = g[m, n, k] / g[n, n, k]: the interference of m at n relative to n's own
    signal on sub-band k (SISA's weights; the diagonal is 1 and never used)."""
    g = _check_gain(gain)
    direct = np.diagonal(g, axis1=0, axis2=1).T  # [N, K]: g[n, n, k]
    return np.transpose(g, (1, 0, 2)) / direct[:, None, :]


@njit(cache=True)
def _sisa_sweeps(w, a, sweeps, total):
    """In place: ``sweeps`` sweeps of n = 0..N-1, each moving n to the sub-band of least
    sum_{m on k, m != n} (w[n, m, k] + w[m, n, k]) (ties: lowest k); ``total[s]`` receives
    the summed weight of the assignment after sweep s (for its monotone decrease)."""
    n_n, k_n = w.shape[0], w.shape[2]
    cost = np.empty(k_n)
    for s in range(sweeps):
        for n in range(n_n):
            cost[:] = 0.0
            for m in range(n_n):
                if m != n:
                    cost[a[m]] += w[n, m, a[m]] + w[m, n, a[m]]
            best = 0
            for k in range(1, k_n):
                if cost[k] < cost[best]:
                    best = k
            a[n] = best
        t = 0.0
        for n in range(n_n):
            for m in range(n_n):
                if m != n and a[m] == a[n]:
                    t += w[n, m, a[n]]
        total[s] = t


def sisa(gain: np.ndarray, init: np.ndarray, sweeps: int = 10) -> np.ndarray:
    """Sequential iterative sub-band allocation (the authors' SISA): from the assignment
    ``init``, ``sweeps`` sweeps over n = 0..N-1, each moving n to
    argmin_k sum_{m on k, m != n} (w[n, m, k] + w[m, n, k]) (:func:`interference_weights`;
    ties: the lowest k). Each move lowers (or keeps) the total weight sum over co-channel
    pairs, so the total never rises from sweep to sweep."""
    a, _ = sisa_trace(gain, init, sweeps)
    return a


def sisa_trace(gain: np.ndarray, init: np.ndarray, sweeps: int = 10
               ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`sisa` and the total weight sum_n sum_{m != n on n's sub-band} w[n, m, k] after
    each sweep."""
    w = interference_weights(gain)
    a = np.array(init, dtype=np.int64)
    if a.shape != (w.shape[0],) or a.min(initial=0) < 0 or a.max(initial=0) >= w.shape[2]:
        raise ValueError(f"init must hold one sub-band in [0, {w.shape[2]}) per subnetwork")
    total = np.zeros(sweeps)
    _sisa_sweeps(np.ascontiguousarray(w), a, sweeps, total)
    return a, total


@njit(cache=True)
def _greedy(g, k_n, a):
    n_n = g.shape[0]
    load = np.empty(k_n)
    for i in range(n_n):
        if i < k_n:
            a[i] = i
            continue
        load[:] = 0.0
        for j in range(i):  # the gain at i from those placed, on their sub-band
            load[a[j]] += g[j, i, a[j]]
        best = 0
        for k in range(1, k_n):
            if load[k] < load[best]:
                best = k
        a[i] = best


def sequential_greedy(gain: np.ndarray, subbands: int) -> np.ndarray:
    """The authors' sequential greedy allocation: subnetworks 0..K-1 take sub-bands 0..K-1;
    each next subnetwork i takes the sub-band k with the least summed gain
    sum_{j < i, a_j = k} g[j, i, k] from those already placed (ties: the lowest k)."""
    g = _check_gain(gain)
    a = np.zeros(g.shape[0], dtype=np.int64)
    _greedy(np.ascontiguousarray(g), int(subbands), a)
    return a


def interference_graph(gain: np.ndarray, subbands: int):
    """The graph of the colouring: each subnetwork linked to its K - 1 strongest interferers
    (the largest mean gain over the sub-bands from their sensor to its access point)."""
    import networkx as nx

    g = _check_gain(gain).mean(axis=2)
    n = g.shape[0]
    graph = nx.Graph()
    graph.add_nodes_from(range(n))
    for i in range(n):
        others = np.array([m for m in range(n) if m != i])
        strongest = others[np.argsort(-g[others, i], kind="stable")[:max(subbands - 1, 0)]]
        graph.add_edges_from((i, int(m)) for m in strongest)
    return graph


def colouring(gain: np.ndarray, subbands: int, rng: np.random.Generator) -> np.ndarray:
    """Centralised graph colouring (the authors' code): networkx ``greedy_color`` with the
    ``connected_sequential_bfs`` strategy and interchange on :func:`interference_graph`;
    a colour c >= K (the graph needed more colours than there are sub-bands) is folded onto
    a sub-band drawn uniformly from ``rng``, as the authors remap it at random."""
    import networkx as nx

    graph = interference_graph(gain, subbands)
    colour = nx.coloring.greedy_color(graph, strategy="connected_sequential_bfs",
                                      interchange=True)
    a = np.array([colour[n] for n in range(graph.number_of_nodes())], dtype=np.int64)
    over = a >= subbands
    a[over] = rng.integers(0, subbands, int(over.sum()))
    return a


def least_interfered(sensed: np.ndarray) -> np.ndarray:
    """The sub-band of least sensed interference plus noise at each access point:
    argmin_k sensed[n, k] (ties: the lowest k)."""
    return np.argmin(np.asarray(sensed), axis=-1).astype(np.int64)


def random_assignment(rng: np.random.Generator, subnetworks: int, subbands: int) -> np.ndarray:
    """A uniform sub-band for each subnetwork."""
    return rng.integers(0, subbands, subnetworks).astype(np.int64)


def masks(assignment: np.ndarray) -> np.ndarray:
    """Bit masks 1 << a of assignments (the engine's form: bit k = sub-band k used)."""
    return np.left_shift(np.int64(1), np.asarray(assignment, dtype=np.int64))


@njit(cache=True)
def sisa_batch(gain, a, sweeps):
    """:func:`sisa` over a batch, in place: ``gain[e, m, n, k]``, ``a[e, n]`` the current
    assignment (the start of this run's sweeps)."""
    e_n, n_n, k_n = gain.shape[0], gain.shape[1], gain.shape[3]
    w = np.empty((n_n, n_n, k_n))
    total = np.empty(sweeps)
    for e in range(e_n):
        for n in range(n_n):
            for m in range(n_n):
                for k in range(k_n):
                    w[n, m, k] = gain[e, m, n, k] / gain[e, n, n, k]
        _sisa_sweeps(w, a[e], sweeps, total)


@njit(cache=True)
def greedy_batch(gain, k_n, a):
    """:func:`sequential_greedy` over a batch: ``gain[e, m, n, k]`` -> ``a[e, n]``."""
    for e in range(gain.shape[0]):
        _greedy(gain[e], k_n, a[e])
