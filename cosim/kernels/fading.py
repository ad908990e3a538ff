"""The fading of a TTI and the gains |h|^2 times the large-scale gain (cosim/fading.py): the
AR(1) step h(t) = rho h(t-1) + sqrt(1 - rho^2) w(t), and block redraws, with the draws either
given (the numpy ``stream`` generator: [`ar1_gain`][cosim.kernels.fading.ar1_gain]) or made here
from a counter-based generator (``counter``, the default:
[`ar1_gain_counter`][cosim.kernels.fading.ar1_gain_counter],
[`block_gain_counter`][cosim.kernels.fading.block_gain_counter]).
"""

from __future__ import annotations

import math

from numba import njit, uint64

from cosim.kernels.counter_rng import bits, normal_halves_fast, normal_of, normal_second_look, unit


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


AR1_BLOCK = 512
"""Links per block of [`ar1_gain_counter`][cosim.kernels.fading.ar1_gain_counter]: the block's
scratch (h(t), the two halves' misses, the list of missed halves: 6 x 512 x 8 bytes) stays in
the first-level cache."""


@njit(inline="always")
def ar1_fast_pass(h0, x, word, step, miss):
    """The branch-free loop of [`ar1_gain_counter`][cosim.kernels.fading.ar1_gain_counter] over one
    block of links [B]: the fast-path pair (a, b) of word base + l
    ([`normal_halves_fast`][cosim.kernels.counter_rng.normal_halves_fast]), h = r h0 + q s (a + i b)
    into ``x`` and each half's miss into ``miss`` (>= 0: that half must be redone). Inlined, so
    that the compiler vectorises it in place (``tools/bench_fading.py`` times it alone).

    ``h0`` = (real, imaginary) parts of h(t-1) and ``x`` those of h(t), [B] each; ``word`` =
    (key, gamma, base): the episode's key pair and the counter of the block's link 0; ``step``
    = (r, q, s): h = r h0 + q s (a + i b); ``miss`` = (low half's, high half's) [B] each."""
    hr0, hi0 = h0
    xr, xi = x
    key, gamma, base = word
    r, q, s = step
    miss_a, miss_b = miss
    for lk in range(hr0.shape[0]):
        a, b, ma, mb = normal_halves_fast(bits(key, gamma, base + uint64(lk)))
        xr[lk] = r * hr0[lk] + q * (a * s)
        xi[lk] = r * hi0[lk] + q * (b * s)
        miss_a[lk] = ma
        miss_b[lk] = mb


@njit(cache=True)
def ar1_gain_counter(h, keys, t, ar1, large, gain, scratch):
    """AR(1) fading of TTI ``t`` with counter-based innovations (the default generator,
    [`cosim.kernels.counter_rng`][cosim.kernels.counter_rng]): for episode e and link l (flattened
    (m N + n) K + k), w = (a + i b) / sqrt(2) with (a, b) = normal_pair of counter t L + l from the
    episode's keys ``keys[e]``, so w ~ CN(0, 1) (paper Sec. IV-A1); h(0) = w at t = 0, else
    h(t) = rho h(t-1) + sqrt(1 - rho^2) w(t) (Gauss-Markov, Jakes' rho; cosim/fading.py);
    gain = large |h|^2. ``h`` [2, E, L] (the real then the imaginary parts) holds h(t-1) and
    is overwritten with h(t); ``ar1`` = (rho, sqrt(1 - rho^2)); ``large``, ``gain`` [E, L];
    ``scratch`` = ([4, B] floats, [2 B] int64), B = [`AR1_BLOCK`][cosim.kernels.fading.AR1_BLOCK].

    Per episode and block of B links, in four loops: (1) every link with the ziggurat's
    branch-free fast path ([`normal_halves_fast`][cosim.kernels.counter_rng.normal_halves_fast];
    the compiler vectorises this loop), h(t) into the block's scratch; (2) the halves that missed
    their rectangle are listed (2.76 % of halves); (3) each is redone from the unchanged h(t-1):
    [`normal_second_look`][cosim.kernels.counter_rng.normal_second_look] (the wedge test and the
    second candidate without a branch) settles about 90 % of them, the exact
    [`normal_of`][cosim.kernels.counter_rng.normal_of] the rest; (4) h(t) and the gains are written
    (vectorised). The numbers are those of
    [`normal_pair`][cosim.kernels.counter_rng.normal_pair] for every link, bit for bit. (At t = 0,
    r = 0 and q = 1: 0 h + 1 w = w exactly.)"""
    rho, innov = ar1
    e_n, l_n = large.shape
    buf, redo = scratch
    b_n = buf.shape[1]
    xr, xi, miss_a, miss_b = buf[0], buf[1], buf[2], buf[3]
    s = 1.0 / math.sqrt(2.0)
    base = uint64(t) * uint64(l_n)
    r = rho if t > 0 else 0.0
    q = innov if t > 0 else 1.0
    for e in range(e_n):
        key, gamma = keys[e, 0], keys[e, 1]
        key2, gamma2 = keys[e, 2], keys[e, 3]
        lg, g = large[e], gain[e]
        for lo in range(0, l_n, b_n):
            nb = min(b_n, l_n - lo)
            h0 = h[:, e, lo:lo + nb]
            c0 = base + uint64(lo)
            ar1_fast_pass((h0[0], h0[1]), (xr, xi), (key, gamma, c0), (r, q, s),
                          (miss_a, miss_b))
            n_redo = 0
            for i in range(nb):  # the missed halves, 2 i + part
                redo[n_redo] = 2 * i
                n_redo += miss_a[i] >= 0.0
                redo[n_redo] = 2 * i + 1
                n_redo += miss_b[i] >= 0.0
            for k in range(n_redo):
                i, part = redo[k] >> 1, redo[k] & 1
                c = c0 + uint64(i)
                half = (bits(key, gamma, c) >> uint64(32 * part)) & uint64(0xFFFFFFFF)
                v, ok = normal_second_look(half, key2, gamma2, c, part)
                if not ok:  # about 0.3 % of halves: the whole sampler
                    v = normal_of(half, key2, gamma2, c, part)
                buf[part, i] = r * h0[part, i] + q * (v * s)
            gl = lg[lo:lo + nb]
            gg = g[lo:lo + nb]
            for i in range(nb):
                a, b = xr[i], xi[i]
                h0[0, i] = a
                h0[1, i] = b
                gg[i] = gl[i] * (a * a + b * b)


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
