"""Counter-based random numbers inside the kernels: a draw is a pure function of its key and
its counter, so no generator state is carried, no draw loop runs in Python, and an episode's
numbers do not depend on its batch, its process or on which other draws were made.

The bits. ``bits(key, gamma, c) = mix64(key + c * gamma)`` (mod 2^64) is SplitMix64
(Steele, Lea and Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014;
Vigna's ``splitmix64.c``): the c-th output of the SplitMix stream with state ``key`` and odd
increment ``gamma``. Every episode and purpose has its own (key, gamma) pair, derived from
``SeedSequence(seed, spawn_key=(episode, stream))``
([`cosim.rng.counter_keys`][cosim.rng.counter_keys]); two streams with different increments are
different sequences, not shifted copies of one.

The counter of a draw names what it is for, e.g. ((t L + l) K + k) for the fading of link l,
sub-band k at TTI t (the caller's docstring says which); retries of a rejection sampler use
the second pair of the episode (key2, gamma2) with counter (2 c + part) 64 + attempt.

The normals. [`normal_pair`][cosim.kernels.counter_rng.normal_pair] turns one 64-bit word into two
standard normals with the ziggurat method of Marsaglia and Tsang ("The Ziggurat Method for
Generating Random Variables", J. Stat. Softw. 5(8), 2000), 128 layers: each 32-bit half gives its
layer from its low 7 bits and a signed 25-bit abscissa from the rest (layer and value from disjoint
bits, the fix of Doornik 2005 for the original's overlap); about 98.8 % are accepted at once,
the rest take the exact wedge/tail tests with further counter draws. The result is exactly
N(0, 1) up to the 2^-24 resolution of the abscissa.

The complex normals of ``fading_generator: box_muller``.
[`complex_normal`][cosim.kernels.counter_rng.complex_normal] turns one 64-bit word into one
w ~ CN(0, 1) by the transform of Box and Muller ("A note on the generation of random normal
deviates", Ann. Math. Statist. 29(2), 1958): |w|^2 = -ln u ~ Exp(1) and an independent
uniform phase, without a rejection, so that a loop of them vectorises whole.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, uint64

from cosim.kernels.elementary import log_positive, sin_cos_small

M64 = (1 << 64) - 1
"""Mask of a 64-bit word (for the Python twins in tests and key derivation)."""

_R = 3.442619855899  # the ziggurat's base strip edge (Marsaglia and Tsang 2000, 128 layers)
_V = 9.91256303526217e-3  # the area of each layer
_SCALE = float(1 << 24)  # the signed abscissa has 25 bits: j in [-2^24, 2^24)


def ziggurat_tables() -> np.ndarray:
    """The 128-layer tables of Marsaglia and Tsang's ``zigset`` (their Fig. 1 code), for a
    signed 25-bit abscissa: rows k (acceptance bounds), w (widths), f (densities)."""
    k, w, f = np.zeros(128), np.zeros(128), np.zeros(128)
    dn = tn = _R
    q = _V / math.exp(-0.5 * dn * dn)
    k[0], k[1] = (dn / q) * _SCALE, 0.0
    w[0], w[127] = q / _SCALE, dn / _SCALE
    f[0], f[127] = 1.0, math.exp(-0.5 * dn * dn)
    for i in range(126, 0, -1):
        dn = math.sqrt(-2.0 * math.log(_V / dn + math.exp(-0.5 * dn * dn)))
        k[i + 1] = (dn / tn) * _SCALE
        tn = dn
        f[i] = math.exp(-0.5 * dn * dn)
        w[i] = dn / _SCALE
    return np.stack([k, w, f])


ZIGGURAT = ziggurat_tables()
"""The tables, a global constant: numba freezes it into the compiled code (no array argument,
so no reference counting per call: an array argument measured 6x slower per normal)."""
_ZK, _ZW, _ZF = ZIGGURAT[0].copy(), ZIGGURAT[1].copy(), ZIGGURAT[2].copy()

_GOLDEN = 0x9E3779B97F4A7C15


@njit(inline="always")
def mix64(z):
    """SplitMix64's finaliser (Vigna, splitmix64.c): a bijection of 64-bit words."""
    z = (z ^ (z >> uint64(30))) * uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> uint64(27))) * uint64(0x94D049BB133111EB)
    return z ^ (z >> uint64(31))


@njit(inline="always")
def bits(key, gamma, c):
    """The c-th 64-bit word of the SplitMix stream (key, gamma): mix64(key + c gamma)."""
    return mix64(key + uint64(c) * gamma)


@njit(inline="always")
def unit(word):
    """A uniform in (0, 1) from the top 53 bits of ``word`` (never 0: log(u) is finite)."""
    return (float(word >> uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)


@njit(inline="always")
def _abscissa(half):
    """The signed top 25 bits of a 32-bit ``half``, j in [-2^24, 2^24): the 32-bit word read
    as a signed integer, shifted right by the 7 layer bits (arithmetic shift)."""
    return float(np.int64(np.int32(np.uint32(half))) >> 7)


@njit
def _normal_slow(half, key2, gamma2, c, part):
    """The rejection branch of the ziggurat (Marsaglia and Tsang's ``nfix``): the wedge test
    in layers 1..127, the tail beyond r in layer 0 (Marsaglia 1964), each new 32-bit candidate
    and uniform taken from the retry stream at counter (2 c + part) 64 + attempt."""
    base = (uint64(c) * uint64(2) + uint64(part)) * uint64(64)
    attempt = 0
    while True:
        idx = half & uint64(127)
        j = _abscissa(half)
        x = j * _ZW[idx]
        word = bits(key2, gamma2, base + uint64(attempt))
        attempt += 1
        if idx == 0:  # the tail: x = r + e1 / r with e2 > e1^2 / 2 (exact)
            while True:
                xx = -math.log(unit(word)) / _R
                word = bits(key2, gamma2, base + uint64(attempt))
                attempt += 1
                yy = -math.log(unit(word))
                word = bits(key2, gamma2, base + uint64(attempt))
                attempt += 1
                if yy + yy > xx * xx or attempt >= 64:
                    return _R + xx if j > 0 else -_R - xx
        u = unit(word)
        if _ZF[idx] + u * (_ZF[idx - 1] - _ZF[idx]) < math.exp(-0.5 * x * x):
            return x
        if attempt >= 64:  # probability < 1e-100: stop with the last candidate
            return x
        half = bits(key2, gamma2, base + uint64(attempt)) >> uint64(32)
        attempt += 1
        idx = half & uint64(127)
        j = _abscissa(half)
        if abs(j) < _ZK[idx]:
            return j * _ZW[idx]


@njit(inline="always")
def normal_of(half, key2, gamma2, c, part):
    """One N(0, 1) from a 32-bit ``half`` (in the low bits of a uint64): the ziggurat's fast
    path |j| < k[layer] -> j w[layer], else ``_normal_slow``."""
    idx = half & uint64(127)
    j = _abscissa(half)
    if abs(j) < _ZK[idx]:
        return j * _ZW[idx]
    return _normal_slow(half, key2, gamma2, c, part)


_EXP_STEPS = 8.0  # exp(z) = exp(-k / 8) exp(z + k / 8), k = floor(-8 z)
_EXP_TABLE = np.array([math.exp(-k / _EXP_STEPS) for k in range(64)])  # z down to -8
_EXP_MARGIN = 1e-12  # relative: the bounds' own error is below 1e-14 (exp_bounds)


@njit(inline="always")
def exp_bounds(z):
    """(lo, hi) with lo < exp(z) < hi for z in [-7.9, 0], exp being libm's (the ziggurat's
    wedge test, ``_normal_slow``), from a table and a polynomial, so that a loop of them
    vectorises: exp(z) = exp(-k / 8) exp(u), k = floor(-8 z), u = z + k / 8 in (-1/8, 0],
    exp(u) by its Taylor polynomial of degree 9 (remainder below (1/8)^10 / 10! = 2.9e-16,
    relative), Horner's rounding a few ulp, the table entry and libm's exp within 1 ulp each:
    all far below the +-1e-12 relative margin of the bounds
    (``tests/test_counter_rng.py`` checks them on a grid of 2e6 points)."""
    k = np.int64(-z * _EXP_STEPS)
    u = z + k / _EXP_STEPS
    p = 1.0 + u * (1.0 + u * (0.5 + u * (1.0 / 6.0 + u * (1.0 / 24.0 + u * (
        1.0 / 120.0 + u * (1.0 / 720.0 + u * (1.0 / 5040.0 + u * (
            1.0 / 40320.0 + u * (1.0 / 362880.0)))))))))
    e = _EXP_TABLE[k] * p
    return e * (1.0 - _EXP_MARGIN), e * (1.0 + _EXP_MARGIN)


@njit(inline="always")
def normal_second_look(half, key2, gamma2, c, part):
    """The first steps of [`normal_of`][cosim.kernels.counter_rng.normal_of] for a 32-bit
    ``half``, without a branch or a library call, so that a loop of them vectorises:
    (value, ok). Where ok is true the ziggurat stops within these steps, and value is exactly
    what ``normal_of`` returns: the fast path |j| < k[layer] (value j w[layer]); else, in
    ``_normal_slow``'s order, the wedge test of layers 1..127 with the uniform of retry counter
    (2 c + part) 64 (value x = j w[layer]), decided by the bounds of
    [`exp_bounds`][cosim.kernels.counter_rng.exp_bounds] on exp(-x^2 / 2): y < lo accepts and
    y >= hi rejects exactly as y < exp(-x^2 / 2) would; after a rejection the second candidate,
    the high half of retry counter (2 c + part) 64 + 1, inside its rectangle (its j w). Where ok
    is false (the tail of layer 0, two misses, or y within 1e-12 of the bound: 3.3 % of the
    halves that miss the fast path, 0.09 % of all) the caller calls ``normal_of``."""
    base = (uint64(c) * uint64(2) + uint64(part)) * uint64(64)
    idx = half & uint64(127)
    j = _abscissa(half)
    x = j * _ZW[idx]
    fast = abs(j) < _ZK[idx]
    u = unit(bits(key2, gamma2, base))
    below = max(idx, uint64(1)) - uint64(1)  # layer 0 has no wedge (its result is not used)
    y = _ZF[idx] + u * (_ZF[below] - _ZF[idx])
    lo, hi = exp_bounds(max(-0.5 * x * x, -7.5))
    layered = idx != uint64(0)
    wedge = layered & (y < lo)
    rejected = layered & (y >= hi)
    half2 = bits(key2, gamma2, base + uint64(1)) >> uint64(32)
    idx2 = half2 & uint64(127)
    j2 = _abscissa(half2)
    again = rejected & (abs(j2) < _ZK[idx2])
    first = fast | wedge
    return (x if first else j2 * _ZW[idx2]), first | again


@njit(inline="always")
def normal_halves_fast(word):
    """The ziggurat's fast path for both halves of one 64-bit ``word``, without a branch:
    (a, b, miss_a, miss_b) with a, b the candidates j w[layer] of the low and the high half
    and miss = |j| - k[layer] of each
    ([`normal_pair_fast`][cosim.kernels.counter_rng.normal_pair_fast] takes their maximum)."""
    ia = word & uint64(127)
    ib = (word >> uint64(32)) & uint64(127)
    ja = float(np.int64(word << uint64(32)) >> np.int64(39))
    jb = float(np.int64(word) >> np.int64(39))
    return ja * _ZW[ia], jb * _ZW[ib], abs(ja) - _ZK[ia], abs(jb) - _ZK[ib]


@njit(inline="always")
def normal_pair_fast(word):
    """The ziggurat's fast path for both halves of one 64-bit ``word``, without a branch, so
    that the compiler can vectorise a loop of them: (a, b, miss) with a, b the candidates
    j w[layer] of the low and the high half and miss = max(|j| - k[layer]) over the halves.
    Where miss < 0 both halves lie inside their layer's rectangle and (a, b) is exactly what
    [`normal_pair`][cosim.kernels.counter_rng.normal_pair] returns for the word (the same products;
    |j| - k < 0 iff |j| < k); where miss >= 0 the caller redoes the pair with
    [`normal_pair`][cosim.kernels.counter_rng.normal_pair] (about 5.4 % of pairs: 2.76 % of halves
    miss, layer 1 always). The abscissae are the signed top 25 bits of each half by arithmetic
    shifts of the word: (word << 32) >> 39 and word >> 39."""
    a, b, miss_a, miss_b = normal_halves_fast(word)
    return a, b, max(miss_a, miss_b)


@njit(inline="always")
def normal_pair(key, gamma, key2, gamma2, c):
    """Two independent N(0, 1) of counter c for the stream (key, gamma) with retries from
    (key2, gamma2): the low and the high half of bits(key, gamma, c). (Callers pass the
    four words as scalars read once per episode: reading them from an array on every call
    measured 6x slower.)"""
    word = bits(key, gamma, c)
    a = normal_of(word & uint64(0xFFFFFFFF), key2, gamma2, c, 0)
    b = normal_of(word >> uint64(32), key2, gamma2, c, 1)
    return a, b


@njit(cache=True)
def normals(keys, counters):
    """N(0, 1) pairs for an array of counters (tests and the statistical checks): [n, 2]."""
    out = np.empty((counters.shape[0], 2))
    key, gamma, key2, gamma2 = keys[0], keys[1], keys[2], keys[3]
    for i in range(counters.shape[0]):
        a, b = normal_pair(key, gamma, key2, gamma2, uint64(counters[i]))
        out[i, 0] = a
        out[i, 1] = b
    return out


@njit(cache=True)
def normals_fast(keys, counters):
    """The branch-free fast path of each counter's pair
    ([`normal_pair_fast`][cosim.kernels.counter_rng.normal_pair_fast]): [n, 3] rows (a, b, miss),
    for the tests that it agrees with [`normals`][cosim.kernels.counter_rng.normals] where miss <
    0."""
    out = np.empty((counters.shape[0], 3))
    for i in range(counters.shape[0]):
        a, b, miss = normal_pair_fast(bits(keys[0], keys[1], uint64(counters[i])))
        out[i, 0] = a
        out[i, 1] = b
        out[i, 2] = miss
    return out


@njit(cache=True)
def uniforms(keys, counters):
    """Uniforms in (0, 1) for an array of counters: ``unit(bits(key, gamma, c))``."""
    out = np.empty(counters.shape[0])
    for i in range(counters.shape[0]):
        out[i] = unit(bits(keys[0], keys[1], uint64(counters[i])))
    return out


_UNIT32 = 1.0 / 4294967296.0  # 2^-32
_OCTANT = (math.pi / 4.0) / float(1 << 29)  # the angle step of a 29-bit abscissa in an octant


@njit(inline="always")
def complex_normal(word):
    """One w ~ CN(0, 1) from a 64-bit ``word`` (Box and Muller 1958), as (re, im): the radius
    sqrt(-ln u), u = (low 32 bits + 1/2) 2^-32 in (0, 1), so that |w|^2 = -ln u ~ Exp(1) (E|w|^2
    = 1); the phase uniform on the circle from the high 32 bits: an angle phi = (j + 1/2) (pi /
    4) 2^-29 in the first octant from bits 32-60, then the octant by bits 61-63 (swap re and im:
    the reflection on the diagonal, then the signs of re and im: the eight symmetries of the
    square map the first octant onto the other seven). Each part is N(0, 1/2), the two
    independent. No branch and no library call
    (``cosim.kernels.elementary``): a loop of them vectorises when
    compiled with ``error_model="numpy"``. The resolution is 2^-32 in u (|w|^2 up to 32 ln 2 =
    22.2) and 2^-32 of the turn in the phase."""
    u = (float(np.int64(word & uint64(0xFFFFFFFF))) + 0.5) * _UNIT32
    radius = math.sqrt(-log_positive(u))
    j = (word >> uint64(32)) & uint64(0x1FFFFFFF)
    sine, cosine = sin_cos_small((float(np.int64(j)) + 0.5) * _OCTANT)
    swap = (word >> uint64(61)) & uint64(1)
    re = sine if swap else cosine
    im = cosine if swap else sine
    re = -re if (word >> uint64(62)) & uint64(1) else re
    im = -im if word >> uint64(63) else im
    return radius * re, radius * im


@njit(cache=True, error_model="numpy")
def complex_normals(keys, counters):
    """The CN(0, 1) of [`complex_normal`][cosim.kernels.counter_rng.complex_normal] for an array
    of counters of the stream (keys[0], keys[1]) (tests and the statistical checks): [n, 2]
    (re, im)."""
    out = np.empty((counters.shape[0], 2))
    for i in range(counters.shape[0]):
        re, im = complex_normal(bits(keys[0], keys[1], uint64(counters[i])))
        out[i, 0] = re
        out[i, 1] = im
    return out
