"""The counter-based generator, written out again in plain Python integers (no numba, no code
shared with cosim/kernels/counter_rng.py), from its published algorithms:

* SplitMix64 (Steele, Lea, Flood, OOPSLA 2014; Vigna's splitmix64.c): word c of the stream
  (key, gamma) is mix(key + c gamma mod 2^64), mix the finaliser with shifts 30, 27, 31 and
  multipliers 0xBF58476D1CE4E5B9, 0x94D049BB133111EB;
* the ziggurat of Marsaglia and Tsang (J. Stat. Softw. 5(8), 2000), 128 layers, r =
  3.442619855899, v = 9.91256303526217e-3, fed with 32-bit halves: the layer from the low 7
  bits, the signed abscissa from the top 25 bits; rejections draw from (key2, gamma2) at
  counter (2 c + part) 64 + attempt, as cosim documents;
* the transform of Box and Muller (Ann. Math. Statist. 29(2), 1958) for ``box_muller``: one
  word gives w = sqrt(-ln u) e^(i phi), u from the low 32 bits, the phase from the high 32
  (29 bits of angle in the first octant, then 3 bits choosing its image among the eight
  octants), with the C library's log, sqrt, sin and cos.
"""

from __future__ import annotations

import math

M = (1 << 64) - 1
R, V, SCALE = 3.442619855899, 9.91256303526217e-3, float(1 << 24)


def _tables():
    k, w, f = [0.0] * 128, [0.0] * 128, [0.0] * 128
    dn = tn = R
    q = V / math.exp(-0.5 * dn * dn)
    k[0], w[0], w[127] = (dn / q) * SCALE, q / SCALE, dn / SCALE
    f[0], f[127] = 1.0, math.exp(-0.5 * dn * dn)
    for i in range(126, 0, -1):
        dn = math.sqrt(-2.0 * math.log(V / dn + math.exp(-0.5 * dn * dn)))
        k[i + 1] = (dn / tn) * SCALE
        tn = dn
        f[i] = math.exp(-0.5 * dn * dn)
        w[i] = dn / SCALE
    return k, w, f


K, W, F = _tables()


def word(key: int, gamma: int, c: int) -> int:
    z = (key + c * gamma) & M
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M
    return z ^ (z >> 31)


def uniform(w: int) -> float:
    return ((w >> 11) + 0.5) / 2.0 ** 53


def _split(half: int) -> tuple[int, int]:
    signed = half - (1 << 32) if half >= 1 << 31 else half
    return half & 127, signed >> 7  # Python's >> on a negative int is the arithmetic shift


def in_rectangle(half: int) -> bool:
    """The ziggurat's fast acceptance: the abscissa lies inside its layer's rectangle."""
    idx, j = _split(half)
    return abs(j) < K[idx]


def normal(half: int, key2: int, gamma2: int, c: int, part: int) -> float:
    idx, j = _split(half)
    if abs(j) < K[idx]:
        return j * W[idx]
    base, attempt = (2 * c + part) * 64, 0

    def nxt() -> int:
        nonlocal attempt
        attempt += 1
        return word(key2, gamma2, base + attempt - 1)

    while True:
        x = j * W[idx]
        u_word = nxt()
        if idx == 0:
            while True:
                xx = -math.log(uniform(u_word)) / R
                yy = -math.log(uniform(nxt()))
                u_word = nxt()
                if yy + yy > xx * xx or attempt >= 64:
                    return R + xx if j > 0 else -R - xx
        if F[idx] + uniform(u_word) * (F[idx - 1] - F[idx]) < math.exp(-0.5 * x * x):
            return x
        if attempt >= 64:
            return x
        idx, j = _split(nxt() >> 32)
        if abs(j) < K[idx]:
            return j * W[idx]


def normal_pair(keys, c: int) -> tuple[float, float]:
    key, gamma, key2, gamma2 = (int(v) for v in keys)
    w = word(key, gamma, c)
    return (normal(w & 0xFFFFFFFF, key2, gamma2, c, 0),
            normal(w >> 32, key2, gamma2, c, 1))


def complex_normal(keys, c: int) -> tuple[float, float]:
    """w ~ CN(0, 1) of counter c (Box and Muller): (re, im)."""
    w = word(int(keys[0]), int(keys[1]), c)
    radius = math.sqrt(-math.log(((w & 0xFFFFFFFF) + 0.5) / 2.0 ** 32))
    phi = (((w >> 32) & 0x1FFFFFFF) + 0.5) * (math.pi / 4.0) / 2.0 ** 29
    re, im = math.cos(phi), math.sin(phi)
    if (w >> 61) & 1:  # the reflection on the diagonal: phi -> pi / 2 - phi
        re, im = im, re
    if (w >> 62) & 1:
        re = -re
    if w >> 63:
        im = -im
    return radius * re, radius * im
