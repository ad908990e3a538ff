"""Sub-band allocators of the in-X subnetwork literature: which sub-bands each subnetwork uses.

Every function takes the medium's convention ``gain[m, n, k]`` = power gain from the
transmitter (sensor) of subnetwork m to the receiver (access point) of subnetwork n on
sub-band k, and returns ``assignment[n]``, the sub-band of each subnetwork (an integer in
[0, K)); [`masks`][cosim.allocators.masks] turns assignments into the engine's bit masks. Ties
always go to the lowest sub-band index, so each function is deterministic given its inputs.

- [`sisa`][cosim.allocators.sisa]: the centralised sequential iterative sub-band allocation of the
  authors' follow-up code (github abodedaniel/CADIC, ``Experiments_Scripts/
  Control_aware_joint_power_and_channel.py``);
- [`sequential_greedy`][cosim.allocators.sequential_greedy]: the authors' sequential greedy
  allocation (same file);
- [`colouring`][cosim.allocators.colouring]: centralised graph colouring of the strongest-interferer
  graph (the authors' ``System_Environments/static_infactory_env_wCartPole.py``, networkx);
- [`least_interfered`][cosim.allocators.least_interfered]: each access point takes the sub-band
  where it senses the least interference plus noise (the distributed greedy baseline of Adeogun et
  al.);
- [`random_assignment`][cosim.allocators.random_assignment]: uniform sub-bands.

[`sisa_batch`][cosim.allocators.sisa_batch], [`greedy_batch`][cosim.allocators.greedy_batch] and
[`colouring_batch`][cosim.allocators.colouring_batch] are the compiled forms the engine runs over
the [episode, subnetwork] batch ([`colouring`][cosim.allocators.colouring] itself calls networkx and
is the reference the compiled form is tested against).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numba import njit

if TYPE_CHECKING:
    import networkx as nx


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
    argmin_k sum_{m on k, m != n} (w[n, m, k] + w[m, n, k])
    ([`interference_weights`][cosim.allocators.interference_weights]; ties: the lowest k). Each move
    lowers (or keeps) the total weight sum over co-channel pairs, so the total never rises from
    sweep to sweep."""
    a, _ = sisa_trace(gain, init, sweeps)
    return a


def sisa_trace(gain: np.ndarray, init: np.ndarray, sweeps: int = 10
               ) -> tuple[np.ndarray, np.ndarray]:
    """[`sisa`][cosim.allocators.sisa] and the total weight sum_n sum_{m != n on n's sub-band} w[n,
    m, k] after each sweep."""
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


def interference_graph(gain: np.ndarray, subbands: int) -> nx.Graph[int]:
    """The graph of the colouring: each subnetwork linked to its K - 1 strongest interferers
    (the largest mean gain over the sub-bands from their sensor to its access point)."""
    import networkx as nx

    g = _check_gain(gain).mean(axis=2)
    n = g.shape[0]
    graph: nx.Graph[int] = nx.Graph()
    graph.add_nodes_from(range(n))
    for i in range(n):
        others = np.array([m for m in range(n) if m != i])
        strongest = others[np.argsort(-g[others, i], kind="stable")[:max(subbands - 1, 0)]]
        graph.add_edges_from((i, int(m)) for m in strongest)
    return graph


def colouring(gain: np.ndarray, subbands: int, rng: np.random.Generator) -> np.ndarray:
    """Centralised graph colouring (the authors' code): networkx ``greedy_color`` with the
    ``connected_sequential_bfs`` strategy and interchange on
    [`interference_graph`][cosim.allocators.interference_graph]; a colour c >= K (the graph needed
    more colours than there are sub-bands) is folded onto a sub-band drawn uniformly from ``rng``,
    as the authors remap it at random."""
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
    """[`sisa`][cosim.allocators.sisa] over a batch, in place: ``gain[e, m, n, k]``, ``a[e, n]`` the
    current assignment (the start of this run's sweeps)."""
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
    """[`sequential_greedy`][cosim.allocators.sequential_greedy] over a batch: ``gain[e, m, n, k]``
    -> ``a[e, n]``."""
    for e in range(gain.shape[0]):
        _greedy(gain[e], k_n, a[e])


@njit(inline="always")
def _breadth_first(adj, deg, source, seen, out, filled):
    """Append the breadth-first insertion sequence from ``source`` to ``out[filled:]``
    (neighbours in the order of ``adj[u, :deg[u]]``, nodes already ``seen`` skipped, as
    networkx's BFS visits them); returns the new fill."""
    seen[source] = True
    out[filled] = source
    head, filled = filled, filled + 1
    while head < filled:
        u = out[head]
        head += 1
        for j in range(deg[u]):
            w = adj[u, j]
            if not seen[w]:
                seen[w] = True
                out[filled] = w
                filled += 1
    return filled


@njit(cache=True)
def _strongest(gain, picks):
    """``pick[e, i, r]``: the r-th strongest interferer of i by mean gain over the sub-bands
    (ties: the lower index), r < ``picks`` (the edges of
    [`interference_graph`][cosim.allocators.interference_graph])."""
    e_n, n_n, kk = gain.shape[0], gain.shape[1], gain.shape[3]
    g = np.empty((n_n, n_n))
    seen = np.empty(n_n, dtype=np.bool_)
    pick = np.full((e_n, n_n, max(picks, 1)), -1, dtype=np.int64)
    for e in range(e_n):
        for m in range(n_n):
            for n in range(n_n):
                acc = 0.0
                for k in range(kk):
                    acc += gain[e, m, n, k]
                g[m, n] = acc / kk  # the mean over the sub-bands
        for i in range(n_n):
            seen[:] = False
            seen[i] = True
            for r in range(picks):
                best = -1
                for m in range(n_n):
                    if not seen[m] and (best < 0 or g[m, i] > g[best, i]):
                        best = m
                seen[best] = True
                pick[e, i, r] = best
    return pick


@njit(cache=True)
def _interference_graphs(pick, adj, deg, seq, bounds, count):
    """Per episode: the graph of [`interference_graph`][cosim.allocators.interference_graph]
    from the picks (each subnetwork i joined to ``pick[e, i, r]``, r in order, -1: none;
    ``adj[e, u, :deg[e, u]]`` the neighbours in the order they were first joined, as networkx
    keeps them) and its connected components as networkx's ``connected_components`` finds
    them: for each node v not yet seen, in order, the breadth-first insertion sequence from v
    (``seq[e, bounds[e, c]:bounds[e, c + 1]]``, ``count[e]`` components)."""
    e_n, n_n, picks = pick.shape
    seen = np.empty(n_n, dtype=np.bool_)
    for e in range(e_n):
        deg[e, :] = 0
        for i in range(n_n):
            for r in range(picks):  # the edges (i, m) in that order (an existing one: kept)
                a, b = i, pick[e, i, r]
                if b < 0:
                    break
                new = True
                for j in range(deg[e, a]):
                    if adj[e, a, j] == b:
                        new = False
                if new:
                    adj[e, a, deg[e, a]] = b
                    deg[e, a] += 1
                    adj[e, b, deg[e, b]] = a
                    deg[e, b] += 1
        seen[:] = False
        filled, c = 0, 0
        for v in range(n_n):
            if seen[v]:
                continue
            bounds[e, c] = filled
            filled = _breadth_first(adj[e], deg[e], v, seen, seq[e], filled)
            c += 1
        bounds[e, c] = filled
        count[e] = c


@njit(cache=True)
def _greedy_interchange(adj, deg, sources, count, colour):
    """Per episode: the nodes component by component, breadth first from each component's
    source, neighbours in adjacency order (networkx's ``connected_sequential_bfs``), coloured
    greedily with Kempe-chain interchange (Syslo, Deo and Kowalik 1983, pp. 415-424, as
    networkx's ``greedy_color(..., interchange=True)``): a node whose smallest free colour
    would open a new one first looks for colours col1 < col2 among those used whose
    (col1, col2) component of its col1-neighbours holds none of its col2-neighbours, swaps
    them there and takes col1."""
    e_n, n_n = colour.shape
    order = np.empty(n_n, dtype=np.int64)
    seen = np.empty(n_n, dtype=np.bool_)
    comp = np.empty(n_n, dtype=np.int64)
    for e in range(e_n):
        seen[:] = False
        filled = 0
        for c in range(count[e]):
            filled = _breadth_first(adj[e], deg[e], sources[e, c], seen, order, filled)
        col = colour[e]
        col[:] = -1
        k = 0
        for idx in range(n_n):
            v = order[idx]
            k1 = 0
            while True:  # the smallest colour no neighbour has
                used = False
                for j in range(deg[e, v]):
                    if col[adj[e, v, j]] == k1:
                        used = True
                        break
                if not used:
                    break
                k1 += 1
            if k1 > k:
                connected = True
                col1, col2, size = -1, -1, 0
                while connected and col1 < k:
                    col1 += 1
                    col2 = col1
                    while connected and col2 < k:
                        col2 += 1
                        seen[:] = False
                        size = 0
                        head = -1  # the chain: v's col1-neighbours, then breadth first
                        while head < size:  # through edges alternating col1 and col2
                            u = v if head < 0 else comp[head]
                            opp = col1 if head < 0 or col[u] == col2 else col2
                            head += 1
                            for j in range(deg[e, u]):
                                w = adj[e, u, j]
                                if col[w] == opp and not seen[w]:
                                    seen[w] = True
                                    comp[size] = w
                                    size += 1
                        connected = False
                        for j in range(deg[e, v]):
                            w = adj[e, v, j]
                            if col[w] == col2 and seen[w]:
                                connected = True
                                break
                if not connected:  # swap col1 and col2 there: v takes col1
                    for j in range(size):
                        u = comp[j]
                        col[u] = col2 if col[u] == col1 else col1
                    k1 = col1
            col[v] = k1
            k = max(k, k1)


def colouring_batch(gain: np.ndarray, subbands: int) -> np.ndarray:
    """[`colouring`][cosim.allocators.colouring]'s colours over a batch, ``gain[e, m, n, k]`` ->
    ``colour[e, n]`` (colours >= K not yet folded), compiled: the same graph, node order and greedy
    colouring with interchange as networkx, bit for bit (tested against it). networkx starts each
    component's search at ``arbitrary_element`` of the component's set, i.e. the first
    element in the set's iteration order; that choice is reproduced exactly by building the
    set from the same insertion sequence (it is the smallest node whenever the graph is
    connected; only disconnected episodes take this Python step)."""
    gain = np.ascontiguousarray(gain, dtype=float)
    pick = _strongest(gain, min(subbands - 1, gain.shape[1] - 1))
    return colour_picks(pick, gain.shape[1])


def colour_picks(pick: np.ndarray, width: int) -> np.ndarray:
    """The colours of the graphs whose edges are ``pick[e, i, r]`` (i joined to its picks in
    order, -1: none), as [`colouring_batch`][cosim.allocators.colouring_batch] colours them;
    ``width`` bounds a node's degree (N, or the picks plus the most receivers that keep one
    transmitter on the sparse medium)."""
    e_n, n_n = pick.shape[0], pick.shape[1]
    adj = np.empty((e_n, n_n, width), dtype=np.int64)
    deg = np.empty((e_n, n_n), dtype=np.int64)
    seq = np.empty((e_n, n_n), dtype=np.int64)
    bounds = np.zeros((e_n, n_n + 1), dtype=np.int64)
    count = np.empty(e_n, dtype=np.int64)
    _interference_graphs(pick, adj, deg, seq, bounds, count)
    # the first of each sequence (the entries past count[e] are not read)
    sources = seq[np.arange(e_n)[:, None], np.minimum(bounds[:, :n_n], n_n - 1)]
    for e in np.flatnonzero(count > 1):  # networkx's arbitrary_element of each component
        for c in range(count[e]):
            members = seq[e, bounds[e, c]:bounds[e, c + 1]].tolist()
            sources[e, c] = next(iter(set(members)))
    colour = np.empty((e_n, n_n), dtype=np.int64)
    _greedy_interchange(adj, deg, np.ascontiguousarray(sources), count, colour)
    return colour


def colouring_sparse_batch(gain: np.ndarray, index: np.ndarray, subbands: int,
                           lists: tuple[tuple[np.ndarray, np.ndarray], np.ndarray] | None = None
                           ) -> np.ndarray:
    """[`colouring_batch`][cosim.allocators.colouring_batch] on the sparse medium's neighbour
    lists (``gain[e, n, j, k]`` of transmitter ``index[e, n, j]``): each subnetwork joined to
    its K - 1 strongest kept interferers
    ([`cosim.kernels.subband_sparse.strongest_sparse`][cosim.kernels.subband_sparse.strongest_sparse]),
    then the same colouring. O(N k K) per episode; the dense colours whenever each receiver's
    K - 1 strongest faded interferers are kept (always when nothing is dropped). ``lists``:
    ([`in_order`][cosim.kernels.subband_sparse.in_order], the out-lists' ``start`` of
    [`out_lists`][cosim.kernels.subband_sparse.out_lists]) of ``index``, made once for the
    lists (made here if not given)."""
    from cosim.kernels.subband_sparse import in_order, out_lists, strongest_sparse

    gain = np.ascontiguousarray(gain, dtype=float)
    index = np.ascontiguousarray(index, dtype=np.int64)
    if lists is None:
        lists = (in_order(index), out_lists(index)[0])
    picks = min(subbands - 1, gain.shape[1] - 1)
    pick = strongest_sparse(gain, index, picks, lists[0])
    start = lists[1]
    width = max(1, min(gain.shape[1], picks + int(np.diff(start, axis=1).max(initial=0))))
    return colour_picks(pick, width)
