"""Fixed-bin log10 histograms of |x| and |theta| without a log10 per element: a table over the
top bits of |v| gives the bin of the cell's smallest value, and one or two comparisons
against the exact edges finish it (the same bins as floor((log10|v| - lo) * bins/(hi-lo))).
"""

from __future__ import annotations

import numpy as np
from numba import njit


def histogram_edges(lo: float, hi: float, bins: int) -> np.ndarray:
    """Edges c_0 < ... < c_bins of the log10 histogram, so that the bin of |v| is the number
    of edges <= |v| (0: underflow, bins + 1: overflow), the same bin as
    clip(floor((log10|v| - lo) * bins / (hi - lo)), -1, bins) + 1 (the fixed log10 bins of
    the CCDFs of Fig. 3). c_k is the smallest double whose bin by that formula is >= k + 1: found
    from 10^(lo + k (hi - lo) / bins) by stepping ulps, so the two agree exactly (the formula
    is monotone in |v|)."""
    scale = bins / (hi - lo)

    def formula_bin(v: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            idx = np.floor((np.log10(np.abs(v)) - lo) * scale)
        return np.clip(idx, -1, bins).astype(np.int64) + 1

    k = np.arange(bins + 1)
    c = 10.0 ** (lo + k / scale)
    for _ in range(64):  # a few ulps at most; bounded for safety
        low = formula_bin(c) >= k + 1
        c = np.where(low, np.nextafter(c, 0.0), c)
        if not low.any():
            break
    for _ in range(64):
        high = formula_bin(c) < k + 1
        c = np.where(high, np.nextafter(c, np.inf), c)
        if not high.any():
            break
    return c


CELL_SHIFT = 46  # a cell: the sign-less bit pattern >> 46 (11 exponent + 6 mantissa bits)


def histogram_table(edges: np.ndarray) -> np.ndarray:
    """For each cell of doubles sharing their top 17 magnitude bits (1/64 of an octave),
    the bin of its smallest value: with ``_bin`` the bin of |v| is one table lookup and
    a comparison or two against the edges, no log10 per element."""
    lows = (np.arange(1 << (63 - CELL_SHIFT), dtype=np.int64) << CELL_SHIFT).view(np.float64)
    return np.searchsorted(edges, lows, side="right").astype(np.int32)


@njit(cache=True, inline="always")
def _bin(edges, table, a, bits):
    """Number of edges <= a = |v| (``bits``: the int64 pattern of v): the table's bin of a's
    cell, moved up past the edges inside the cell."""
    k = table[(bits & 0x7FFFFFFFFFFFFFFF) >> CELL_SHIFT]
    while k < edges.size and edges[k] <= a:
        k += 1
    return k


@njit(cache=True)
def hist_bins(edges, table, v):
    """Bins of the values ``v`` (1-D float64) by ``_bin`` (for tests)."""
    out = np.empty(v.size, dtype=np.int64)
    vb = v.view(np.int64)
    for i in range(v.size):
        out[i] = _bin(edges, table, abs(v[i]), vb[i])
    return out
