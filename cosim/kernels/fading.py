"""The fading of a TTI and the gains |h|^2 times the large-scale gain (cosim/fading.py): the
AR(1) step h(t) = rho h(t-1) + sqrt(1 - rho^2) w(t), and block redraws, with the draws either
given (the numpy ``stream`` generator: [`ar1_gain`][cosim.kernels.fading.ar1_gain]) or made here
from a counter-based generator (``counter``, ziggurat normal pairs:
[`ar1_gain_counter`][cosim.kernels.fading.ar1_gain_counter]; ``box_muller``, one complex normal
per word: [`ar1_gain_box_muller`][cosim.kernels.fading.ar1_gain_box_muller]; block fading:
[`block_gain_counter`][cosim.kernels.fading.block_gain_counter] for both).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, uint64

from cosim.kernels.counter_rng import (
    bits,
    complex_normal,
    normal_halves_fast,
    normal_of,
    normal_second_look,
    unit,
)


@njit(cache=True)
def ar1_gain(hr, hi, w, rho, innov, large, gain, first):
    """AR(1) fading of one TTI ([`cosim.fading.ChannelState`][cosim.fading.ChannelState]): h <- w
    (first TTI) or h <- rho h + sqrt(1 - rho^2) w, kept as real and imaginary parts ``hr``, ``hi``;
    then gain = large |h|^2. The arithmetic of the numpy expression ``rho * h + innov * w`` with a
    real rho: each part is rho x + innov y (numpy's complex products add only signed zeros)."""
    e_n, m_n, n_n = large.shape
    for e in range(e_n):
        for m in range(m_n):
            for n in range(n_n):
                wc = w[e, m, n]
                if first:
                    a, b = wc.real, wc.imag
                else:
                    a = rho * hr[e, m, n] + innov * wc.real
                    b = rho * hi[e, m, n] + innov * wc.imag
                hr[e, m, n] = a
                hi[e, m, n] = b
                gain[e, m, n] = large[e, m, n] * (a * a + b * b)


AR1_BLOCK = 2048
"""Links per block of [`ar1_gain_counter`][cosim.kernels.fading.ar1_gain_counter]: the block's
scratch (the halves' miss flags, the list of missed halves and their second looks, 2048 + 5 x
2048 x 8 bytes) stays in the second-level cache; 512 measured 10 % slower (more blocks, each
with its slices), 8192 no faster (``tools/bench_fading.py``)."""


@njit(inline="always")
def ar1_fast_pass(h, word, step, gain, missed):
    """The branch-free loop of [`ar1_gain_counter`][cosim.kernels.fading.ar1_gain_counter] over one
    block of links [B]: the fast-path pair (a, b) of word base + l
    ([`normal_halves_fast`][cosim.kernels.counter_rng.normal_halves_fast]), h <- r h + q s (a + i b)
    in place for each half that hit its rectangle (a half that missed keeps h(t-1), for its
    redo), gain = large |h|^2 and ``missed`` = 1 (low half missed) + 2 (high half missed).
    Inlined, so that the compiler vectorises it in place (``tools/bench_fading.py`` times it
    alone).

    ``h`` = (real, imaginary) parts of h [B] each; ``word`` = (key, gamma, base): the episode's
    key pair and the counter of the block's first link; ``step`` = (r, q, s): h = r h0 + q s (a
    + i b); ``gain`` = (large, gain) [B] each; ``missed`` [B] int8. (The arrays are 1-d slices
    of contiguous rows: numba keeps them contiguous and the loop loads them whole; a slice of a
    3-d array, or an index lo + i, is loaded with gathers. Keeping h(t-1) in place of the missed
    halves instead of copying every h(t-1) to a scratch, and one int8 flag instead of two float
    misses, measured 0.85x the kernel's time: five stores per link instead of seven.)"""
    hr, hi = h
    key, gamma, base = word
    r, q, s = step
    large, g = gain
    for i in range(hr.shape[0]):
        a, b, ma, mb = normal_halves_fast(bits(key, gamma, base + uint64(i)))
        xr, xi = hr[i], hi[i]
        a = r * xr + q * (a * s)
        b = r * xi + q * (b * s)
        hr[i] = a if ma < 0.0 else xr
        hi[i] = b if mb < 0.0 else xi
        g[i] = large[i] * (a * a + b * b)
        missed[i] = np.int8(ma >= 0.0) | (np.int8(mb >= 0.0) << np.int8(1))


@njit(cache=True)
def ar1_gain_counter(h, keys, t, ar1, large, gain, scratch):
    """AR(1) fading of TTI ``t`` with counter-based innovations (the default generator,
    [`cosim.kernels.counter_rng`][cosim.kernels.counter_rng]): for episode e and link l (flattened
    (m N + n) K + k), w = (a + i b) / sqrt(2) with (a, b) = normal_pair of counter t L + l from the
    episode's keys ``keys[e]``, so w ~ CN(0, 1) (paper Sec. IV-A1); h(0) = w at t = 0, else
    h(t) = rho h(t-1) + sqrt(1 - rho^2) w(t) (Gauss-Markov, Jakes' rho; cosim/fading.py);
    gain = large |h|^2. ``h`` [2, E, L] (the real then the imaginary parts) holds h(t-1) and
    is overwritten with h(t); ``ar1`` = (rho, sqrt(1 - rho^2)); ``large``, ``gain`` [E, L];
    ``scratch`` = ([B] int8, [2 B] int64, [2, 2 B] floats), B =
    [`AR1_BLOCK`][cosim.kernels.fading.AR1_BLOCK].

    Per episode and block of B links: (1) every link with the ziggurat's branch-free fast path
    ([`ar1_fast_pass`][cosim.kernels.fading.ar1_fast_pass]): h(t) and the gain written, h(t-1)
    left where a half missed its rectangle (the compiler vectorises this loop); (2) the links
    where a half missed are listed (5.4 %), then their missed halves (2.76 % of halves); (3)
    each missed half takes
    [`normal_second_look`][cosim.kernels.counter_rng.normal_second_look] (the wedge test and the
    second candidate without a branch or a call: vectorised), which settles 96.7 % of them;
    (4) the others take the exact [`normal_of`][cosim.kernels.counter_rng.normal_of]; each missed
    half's part of h(t) is made from the h(t-1) it kept, and the listed links' gains again. The
    numbers are those of [`normal_pair`][cosim.kernels.counter_rng.normal_pair] for every link,
    bit for bit. (At t = 0, r = 0 and q = 1: 0 h + 1 w = w exactly.)"""
    rho, innov = ar1
    e_n, l_n = large.shape
    missed, redo, look = scratch
    b_n = missed.shape[0]
    value, settled = look[0], look[1]
    s = 1.0 / math.sqrt(2.0)
    base = uint64(t) * uint64(l_n)
    r = rho if t > 0 else 0.0
    q = innov if t > 0 else 1.0
    for e in range(e_n):
        key, gamma = keys[e, 0], keys[e, 1]
        key2, gamma2 = keys[e, 2], keys[e, 3]
        hr_e, hi_e, lg, g = h[0, e], h[1, e], large[e], gain[e]
        for lo in range(0, l_n, b_n):
            nb = min(b_n, l_n - lo)
            c0 = base + uint64(lo)
            hr, hi, gl, gg = hr_e[lo:lo + nb], hi_e[lo:lo + nb], lg[lo:lo + nb], g[lo:lo + nb]
            ar1_fast_pass((hr, hi), (key, gamma, c0), (r, q, s), (gl, gg), missed)
            n_links = 0
            for i in range(nb):  # the links with a miss (into redo[B:]), then their missed
                redo[b_n + n_links] = i  # halves 2 i + part (into redo[:2 n_links]: each
                n_links += missed[i] != 0  # read before it is written)
            n_redo = 0
            for k in range(n_links):
                i = redo[b_n + k]
                f = missed[i]
                redo[n_redo] = 2 * i
                n_redo += f & 1
                redo[n_redo] = 2 * i + 1
                n_redo += f >> 1
            for k in range(n_redo):  # vectorised: no branch, no call
                i, part = redo[k] >> 1, redo[k] & 1
                c = c0 + uint64(i)
                half = (bits(key, gamma, c) >> (uint64(32) * uint64(part))) & uint64(0xFFFFFFFF)
                v, ok = normal_second_look(half, key2, gamma2, c, part)
                value[k] = v
                settled[k] = 1.0 if ok else 0.0
            for k in range(n_redo):
                i, part = redo[k] >> 1, redo[k] & 1
                v = value[k]
                if settled[k] == 0.0:  # 0.09 % of halves: the whole sampler
                    c = c0 + uint64(i)
                    half = (bits(key, gamma, c) >> uint64(32 * part)) & uint64(0xFFFFFFFF)
                    v = normal_of(half, key2, gamma2, c, part)
                if part:  # h(t-1) kept by the fast pass
                    hi[i] = r * hi[i] + q * (v * s)
                else:
                    hr[i] = r * hr[i] + q * (v * s)
            for k in range(n_links):
                i = redo[b_n + k]
                gg[i] = gl[i] * (hr[i] * hr[i] + hi[i] * hi[i])


@njit(cache=True, error_model="numpy")
def ar1_gain_box_muller(h, keys, t, ar1, large, gain):
    """AR(1) fading of TTI ``t`` with ``fading_generator: box_muller``: for episode e and link l
    (flattened (m N + n) K + k), w ~ CN(0, 1) is
    [`complex_normal`][cosim.kernels.counter_rng.complex_normal] of counter t L + l of the
    episode's keys ``keys[e]``; h(0) = w at t = 0, else h(t) = rho h(t-1) + sqrt(1 - rho^2) w(t)
    (Gauss-Markov, Jakes' rho; cosim/fading.py); gain = large |h|^2. ``h`` [2, E, L] (the real
    then the imaginary parts) holds h(t-1) and is overwritten with h(t); ``ar1`` = (rho,
    sqrt(1 - rho^2)); ``large``, ``gain`` [E, L]. One pass per episode, no redo: the compiler
    vectorises it whole (``error_model="numpy"``: no zero-division branch;
    ``tools/bench_fading.py`` times it beside the ziggurat's kernel)."""
    rho, innov = ar1
    e_n, l_n = large.shape
    base = uint64(t) * uint64(l_n)
    r = rho if t > 0 else 0.0
    q = innov if t > 0 else 1.0
    for e in range(e_n):
        key, gamma = keys[e, 0], keys[e, 1]
        hr, hi, lg, g = h[0, e], h[1, e], large[e], gain[e]
        for i in range(l_n):
            a, b = complex_normal(bits(key, gamma, base + uint64(i)))
            xr = r * hr[i] + q * a
            xi = r * hi[i] + q * b
            hr[i] = xr
            hi[i] = xi
            g[i] = lg[i] * (xr * xr + xi * xi)


def ar1_scratch() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The scratch of [`ar1_gain_counter`][cosim.kernels.fading.ar1_gain_counter] (one per
    batch, reused every TTI)."""
    return (np.empty(AR1_BLOCK, dtype=np.int8), np.empty(2 * AR1_BLOCK, dtype=np.int64),
            np.empty((2, 2 * AR1_BLOCK)))


@njit(cache=True)
def block_gain_counter(keys, block, large, gain):
    """Block fading of block ``block`` with counter-based draws: |h|^2 ~ Exp(1) (h ~ CN(0, 1):
    |h|^2 is exponential with mean 1) as -log(u), u the uniform of counter block L + l of the
    episode's keys; gain = large |h|^2. Arrays are [E, L]."""
    e_n, l_n = large.shape
    base = uint64(block) * uint64(l_n)
    for e in range(e_n):
        key, gamma = keys[e, 0], keys[e, 1]
        for lk in range(l_n):
            gain[e, lk] = large[e, lk] * -math.log(unit(bits(key, gamma, base + uint64(lk))))
