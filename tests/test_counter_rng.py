"""The counter-based generator of the kernels (cosim/kernels/counter_rng.py): the same words
and normals as a plain-Python transcription of SplitMix64 and the ziggurat, N(0, 1) and
uniform marginals, and draws that are functions of (seed, episode, counter) alone."""

import numpy as np
import pytest
from scipy import stats

from cosim.kernels.counter_rng import ZIGGURAT, normals, normals_fast, uniforms
from cosim.rng import Stream, counter_keys
from tests.reference import counter as ref

KEYS = counter_keys(2024, [3], Stream.FADING_COUNTER)[0]


def test_splitmix64_matches_the_published_reference_output():
    # Vigna's splitmix64.c with state 1234567 (x += 0x9E3779B97F4A7C15, then mix): the first
    # outputs, as printed by the C program; gamma = the golden increment, key = the seed
    gamma = 0x9E3779B97F4A7C15
    got = [ref.word(1234567, gamma, c) for c in (1, 2, 3)]
    assert got == [6457827717110365317, 3203168211198807973, 9817491932198370423]
    keys = np.array([1234567, gamma, 1, 1], dtype=np.uint64)
    u = uniforms(keys, np.array([1, 2, 3], dtype=np.uint64))
    np.testing.assert_array_equal(u, [ref.uniform(w) for w in got])


def test_kernel_normals_equal_the_plain_python_transcription():
    counters = np.arange(20000, dtype=np.uint64)
    z = normals(KEYS, counters)
    want = np.array([ref.normal_pair(KEYS, int(c)) for c in counters])
    np.testing.assert_array_equal(z, want)  # the same bits, slow paths included
    slow = (np.abs(z) > 3.442619855899).sum()  # tail draws happened (and agree)
    assert slow > 0


def test_the_branch_free_fast_path_agrees_with_the_normals_wherever_it_accepts():
    # the vectorised loop of the AR(1) kernel keeps (a, b) where miss < 0 and redoes the rest
    counters = np.arange(200_000, dtype=np.uint64)
    fast, z = normals_fast(KEYS, counters), normals(KEYS, counters)
    kept = fast[:, 2] < 0
    np.testing.assert_array_equal(fast[kept, :2], z[kept])
    # miss >= 0 exactly where a half of the plain transcription leaves its rectangle
    words = [ref.word(int(KEYS[0]), int(KEYS[1]), int(c)) for c in counters[:20000]]
    want = np.array([ref.in_rectangle(w & 0xFFFFFFFF) and ref.in_rectangle(w >> 32)
                     for w in words])
    np.testing.assert_array_equal(kept[:20000], want)
    # the share redone is the tables' 1 - (mean k / 2^24)^2 = 5.44 %, within 4 std errors
    p = 1 - np.minimum(ZIGGURAT[0] / 2 ** 24, 1).mean() ** 2
    assert abs((~kept).mean() - p) < 4 * np.sqrt(p * (1 - p) / kept.size)
    assert p == pytest.approx(0.0544, abs=5e-4)


def test_the_ziggurat_layers_have_equal_areas():
    """Marsaglia and Tsang's construction: 128 layers of area v under f(x) = exp(-x^2/2), the
    base strip x_127 f(x_127) plus the tail integral beyond r = x_127."""
    k, w, f = ZIGGURAT
    x = w * 2.0 ** 24
    v = 9.91256303526217e-3
    np.testing.assert_allclose(x[1:] * (f[:-1] - f[1:]), v, rtol=1e-8)  # v is given to 15 digits
    r = x[127]
    base = r * f[127] + np.sqrt(2 * np.pi) * stats.norm.sf(r)
    assert base == pytest.approx(v, rel=1e-9)
    assert f[0] == 1.0 and k[1] == 0.0 and np.all(np.diff(x[1:]) > 0)


def test_normals_are_standard_normal():
    z = normals(KEYS, np.arange(500_000, dtype=np.uint64)).ravel()  # 10^6 values
    n = z.size
    assert abs(z.mean()) < 4.0 / np.sqrt(n)
    assert abs(z.var() - 1.0) < 4.0 * np.sqrt(2.0 / n)
    assert stats.kstest(z, "norm").pvalue > 1e-3
    # the tail beyond the base strip r (drawn by the slow path) has its normal share
    tail = np.mean(np.abs(z) > 3.442619855899)
    p = 2 * stats.norm.sf(3.442619855899)
    assert abs(tail - p) < 4.0 * np.sqrt(p / n)
    pair = normals(KEYS, np.arange(200_000, dtype=np.uint64))
    assert abs(np.corrcoef(pair[:, 0], pair[:, 1])[0, 1]) < 4.0 / np.sqrt(2e5)


def test_uniforms_are_uniform_and_never_zero():
    u = uniforms(KEYS, np.arange(200_000, dtype=np.uint64))
    assert u.min() > 0.0 and u.max() < 1.0
    assert stats.kstest(u, "uniform").pvalue > 1e-3


@pytest.mark.parametrize("stream", [Stream.FADING_COUNTER, Stream.LINK_ERROR])
def test_keys_are_a_function_of_seed_episode_and_stream(stream):
    a = counter_keys(7, [0, 5, 9], stream)
    b = counter_keys(7, [9], stream)
    np.testing.assert_array_equal(a[2], b[0])
    assert np.all(a[:, 1] & np.uint64(1) == 1) and np.all(a[:, 3] & np.uint64(1) == 1)
    assert len({int(v) for v in a[:, 0]}) == 3
    assert not np.array_equal(counter_keys(8, [0], stream), a[:1])


def test_kernel_caches_are_dropped_when_any_kernel_source_changes(tmp_path):
    """An edit of one module (e.g. the draws inlined into the fading kernel) empties the
    cache folder of the whole package once; an unchanged tree keeps its caches."""
    from cosim.kernels import drop_stale_caches

    pkg, cache = tmp_path / "kernels", tmp_path / "kernels" / "__pycache__"
    cache.mkdir(parents=True)
    (pkg / "helper.py").write_text("x = 1\n")
    (pkg / "caller.py").write_text("y = 2\n")
    (cache / "caller.f-1.py311.nbi").write_text("old")
    assert drop_stale_caches(pkg, [cache]) == [cache]  # no stamp yet: dropped
    assert not list(cache.glob("*.nbi"))
    (cache / "caller.f-1.py311.nbi").write_text("fresh")
    assert drop_stale_caches(pkg, [cache]) == []  # unchanged sources: kept
    assert (cache / "caller.f-1.py311.nbi").read_text() == "fresh"
    (pkg / "helper.py").write_text("x = 3\n")  # the helper, not the caller, changes
    assert drop_stale_caches(pkg, [cache]) == [cache]
    assert not list(cache.glob("*.nb*"))
    fresh = tmp_path / "nothing-yet"  # a new install: stamped, so its first caches are kept
    assert drop_stale_caches(pkg, [fresh]) == []
    assert (fresh / "cosim-kernels.sha256").is_file()
    (fresh / "caller.f-1.py311.nbi").write_text("first")
    assert drop_stale_caches(pkg, [fresh]) == [] and (fresh / "caller.f-1.py311.nbi").exists()


def test_the_wedge_bounds_bracket_libm_exp():
    """exp_bounds (the AR(1) kernel's second look): lo < exp(z) < hi on a grid of 2e6 points
    of the ziggurat's range z = -x^2 / 2 in [-7.5, 0], the bounds 1e-12 apart relative, and
    their midpoint within 1e-14 of exp."""
    from numba import njit

    from cosim.kernels.counter_rng import exp_bounds

    @njit
    def bounds(zs):
        out = np.empty((zs.size, 2))
        for i in range(zs.size):
            out[i, 0], out[i, 1] = exp_bounds(zs[i])
        return out

    z = -np.linspace(0.0, 7.5, 2_000_001)
    lo, hi = bounds(z).T
    e = np.exp(z)
    assert np.all(lo < e) and np.all(e < hi)
    np.testing.assert_allclose((lo + hi) / 2, e, rtol=1e-14)
    np.testing.assert_allclose(hi / lo - 1, 2e-12, rtol=1e-3)


def test_the_second_look_settles_the_missed_halves_exactly():
    """normal_second_look on every half that misses its rectangle: where it says ok, the value
    of normal_of (the exact sampler, via the pairs of ``normals``) bit for bit; ok for 96.7 %
    of them (the wedge accepts or the second candidate lands in its rectangle)."""
    from numba import njit, uint64

    from cosim.kernels.counter_rng import bits, normal_halves_fast, normal_second_look

    @njit
    def looks(keys, n):
        out = np.empty((2 * n, 4))  # counter, part, value, ok
        m = 0
        for c in range(n):
            word = bits(keys[0], keys[1], uint64(c))
            a, b, ma, mb = normal_halves_fast(word)
            for part, miss in ((0, ma), (1, mb)):
                if miss >= 0.0:
                    half = (word >> uint64(32 * part)) & uint64(0xFFFFFFFF)
                    v, ok = normal_second_look(half, keys[2], keys[3], uint64(c), part)
                    out[m, 0], out[m, 1], out[m, 2] = c, part, v
                    out[m, 3] = 1.0 if ok else 0.0
                    m += 1
        return out[:m]

    rows = looks(KEYS, 400_000)
    counters, part, value, ok = rows[:, 0].astype(np.uint64), rows[:, 1].astype(int), \
        rows[:, 2], rows[:, 3] > 0
    want = normals(KEYS, counters)[np.arange(len(rows)), part]
    np.testing.assert_array_equal(value[ok], want[ok])
    assert len(rows) == pytest.approx(2 * 400_000 * 0.0276, rel=0.03)  # 2.76 % of halves
    assert ok.mean() == pytest.approx(0.967, abs=0.006)
