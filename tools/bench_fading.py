"""Where a time-varying TTI goes: the fading and moving kernels timed alone, per link.

    python tools/bench_fading.py [--episodes 20] [--subnetworks 30] [--ttis 4000]

Times, in this process (CPU time, so a busy second core matters less), over one batch of
E episodes x N^2 links:

* ``ar1_gain_counter``: the AR(1) kernel of cosim/kernels/fading.py (the ziggurat's normal
  pairs, ``fading_generator: counter``), ns per link and TTI;
* its branch-free pass alone (the ziggurat's fast path, the AR(1) update and the gain, no
  redo): the floor of any exact normal pair drawn this way, ns per link and TTI;
* the share of pairs redone and what one redo costs (the difference over the redone links);
* ``ar1_gain_box_muller``: the AR(1) kernel of ``fading_generator: box_muller`` (one
  Box-Muller complex normal per link, no redo), ns per link and TTI;
* ``large_scale_moving``: one position update's large-scale gains (cosim/kernels/mobility.py),
  ms per update, on random positions and a random map;
* ``shadowing_map``: one episode's shadowing map of the 20 m x 20 m hall on the 0.1 m grid
  (cosim/shadow_map.py), ms per episode;
* with ``--lazy SCHEME``, the design docs/mobility.md#budget weighs and cosim does not use: AR(1)
  drawn only on the links whose two ends transmit in a TTI (taken from a traced AR(1) run of
  scenarios/n30.yaml with SCHEME, 1000 TTIs), with exact jumps h(t) = rho^k h(t-k) +
  sqrt(1 - rho^2k) w over the k TTIs a link was skipped, one exact normal pair per drawn
  link, beside the kernel over the same TTIs; once link by link, once as the kernel does it
  (the links listed, one branch-free pass over the list, the misses redone; same numbers).

``cosim bench`` gives the whole engine's plant-steps per second; this splits out the parts
docs/mobility.md#budget weighs against the time-varying channels' speed targets.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from numba import njit, uint64

from cosim.kernels.counter_rng import bits, normal_pair, normal_pair_fast
from cosim.kernels.fading import (
    ar1_fast_pass,
    ar1_gain_box_muller,
    ar1_gain_counter,
    ar1_scratch,
)
from cosim.kernels.mobility import large_scale_moving
from cosim.rng import Stream, counter_keys
from cosim.shadow_map import shadowing_map


@njit(cache=True)
def _run_kernel(h, keys, rho, innov, large, gain, scratch, t0, t1):
    for t in range(t0, t1):
        ar1_gain_counter(h, keys, t, (rho, innov), large, gain, scratch)


@njit(cache=True)
def _run_box_muller(h, keys, rho, innov, large, gain, t0, t1):
    for t in range(t0, t1):
        ar1_gain_box_muller(h, keys, t, (rho, innov), large, gain)


@njit(cache=True)
def _run_fast_pass(h, keys, rho, innov, large, gain, missed, t0, t1):
    s = 1.0 / math.sqrt(2.0)
    e_n, l_n = large.shape
    for t in range(t0, t1):
        base = uint64(t) * uint64(l_n)
        for e in range(e_n):
            ar1_fast_pass((h[0, e], h[1, e]), (keys[e, 0], keys[e, 1], base),
                          (rho, innov, s), (large[e], gain[e]), missed)


@njit(cache=True)
def _redone(keys, l_n, t0, t1):
    n = 0
    for t in range(t0, t1):
        base = uint64(t) * uint64(l_n)
        for e in range(keys.shape[0]):
            for lk in range(l_n):
                n += normal_pair_fast(bits(keys[e, 0], keys[e, 1], base + uint64(lk)))[2] >= 0.0
    return n


@njit(inline="always")
def _listed_links(tx_t, sel, lks):
    """The links m -> n with both m and n transmitting (``tx_t`` [N]) into ``lks``, row by
    row; returns how many."""
    n_n = tx_t.shape[0]
    c = 0
    for n in range(n_n):
        sel[c] = n
        c += tx_t[n]
    for i in range(c):
        row = sel[i] * n_n
        for j in range(c):
            lks[i * c + j] = row + sel[j]
    return c * c


@njit(cache=True)
def _run_lazy(h, last, keys, tx, rho_pow, q_pow, large, gain, sel, lks, t0, t1):
    """AR(1) on the links m -> n with both m and n transmitting at TTI t (``tx[e, t]``), each
    jumped over the k = t - last TTIs since it was last drawn, link by link."""
    e_n, n_n = tx.shape[0], tx.shape[2]
    s = 1.0 / math.sqrt(2.0)
    l_n = n_n * n_n
    for t in range(t0, t1):
        base = uint64(t) * uint64(l_n)
        for e in range(e_n):
            key, gamma, key2, gamma2 = keys[e, 0], keys[e, 1], keys[e, 2], keys[e, 3]
            for i in range(_listed_links(tx[e, t], sel, lks)):
                lk = lks[i]
                k = t - last[e, lk]
                a, b = normal_pair(key, gamma, key2, gamma2, base + uint64(lk))
                hr = rho_pow[k] * h[0, e, lk] + q_pow[k] * (a * s)
                hi = rho_pow[k] * h[1, e, lk] + q_pow[k] * (b * s)
                h[0, e, lk] = hr
                h[1, e, lk] = hi
                gain[e, lk] = large[e, lk] * (hr * hr + hi * hi)
                last[e, lk] = t


@njit(cache=True)
def _run_lazy_vec(h, last, keys, tx, rho_pow, q_pow, large, gain, sel, lks, xr, xi, miss, redo,
                  t0, t1):
    """The lazy design as the AR(1) kernel draws: the same links and numbers as
    :func:`_run_lazy`, but one branch-free pass over the list (fast path, jump, gain into
    scratch, gathering h and the last TTI), the misses redone exactly, and the scratch
    scattered back (measured slower than link by link: the gathers cost what the branches
    saved)."""
    e_n, n_n = tx.shape[0], tx.shape[2]
    s = 1.0 / math.sqrt(2.0)
    l_n = n_n * n_n
    for t in range(t0, t1):
        base = uint64(t) * uint64(l_n)
        for e in range(e_n):
            key, gamma, key2, gamma2 = keys[e, 0], keys[e, 1], keys[e, 2], keys[e, 3]
            cnt = _listed_links(tx[e, t], sel, lks)
            hr, hi, la = h[0, e], h[1, e], last[e]
            for i in range(cnt):
                lk = lks[i]
                k = t - la[lk]
                a, b, m = normal_pair_fast(bits(key, gamma, base + uint64(lk)))
                xr[i] = rho_pow[k] * hr[lk] + q_pow[k] * (a * s)
                xi[i] = rho_pow[k] * hi[lk] + q_pow[k] * (b * s)
                miss[i] = m
            n_redo = 0
            for i in range(cnt):
                redo[n_redo] = i
                n_redo += miss[i] >= 0.0
            for r in range(n_redo):
                i = redo[r]
                lk = lks[i]
                k = t - la[lk]
                a, b = normal_pair(key, gamma, key2, gamma2, base + uint64(lk))
                xr[i] = rho_pow[k] * hr[lk] + q_pow[k] * (a * s)
                xi[i] = rho_pow[k] * hi[lk] + q_pow[k] * (b * s)
            g = gain[e]
            lg = large[e]
            for i in range(cnt):
                lk = lks[i]
                hr[lk] = xr[i]
                hi[lk] = xi[i]
                g[lk] = lg[lk] * (xr[i] * xr[i] + xi[i] * xi[i])
                la[lk] = t


def lazy_versus_kernel(scheme: str, e: int) -> None:
    """Print the lazy design's time per TTI beside the kernel's, on a traced run's masks."""
    from cosim.engine import simulate
    from cosim.scenario import load_scenario

    steps = 1000
    sc = load_scenario("scenarios/n30.yaml", overrides=[
        "channel.fading_model=ar1", "channel.doppler_hz=60", f"horizon_steps={steps}"])
    tx = np.ascontiguousarray(simulate(sc, scheme, episodes=e, trace=True).trace.power_mw > 0)
    n = tx.shape[2]
    links = n * n
    keys = counter_keys(2024, list(range(e)), Stream.FADING_COUNTER)
    rho = 0.965
    rho_pow = rho ** np.arange(steps + 1)
    q_pow = np.sqrt(1.0 - rho_pow ** 2)
    large, gain = np.ones((e, links)), np.empty((e, links))
    h, last = np.zeros((2, e, links)), np.zeros((e, links), dtype=np.int64)
    sel = np.empty(n, dtype=np.int64)
    hh, scratch = np.zeros((2, e, links)), ar1_scratch()
    miss, redo = np.empty(links), np.empty(links, dtype=np.int64)
    hv, lastv = np.zeros((2, e, links)), np.zeros((e, links), dtype=np.int64)
    lks, xr, xi = np.empty(links, dtype=np.int64), np.empty(links), np.empty(links)
    gain_v = np.empty((e, links))
    _run_lazy(h, last, keys, tx, rho_pow, q_pow, large, gain, sel, lks, 0, 1)
    _run_lazy_vec(hv, lastv, keys, tx, rho_pow, q_pow, large, gain_v, sel, lks, xr, xi, miss,
                  redo, 0, 1)
    _run_kernel(hh, keys, rho, q_pow[1], large, gain, scratch, 0, 1)
    t0 = time.process_time()
    _run_lazy(h, last, keys, tx, rho_pow, q_pow, large, gain, sel, lks, 1, steps)
    lazy = (time.process_time() - t0) / (steps - 1) * 1e6
    t0 = time.process_time()
    _run_lazy_vec(hv, lastv, keys, tx, rho_pow, q_pow, large, gain_v, sel, lks, xr, xi, miss,
                  redo, 1, steps)
    vec = (time.process_time() - t0) / (steps - 1) * 1e6
    if not (np.array_equal(hv, h) and np.array_equal(lastv, last)):
        raise SystemExit("the listed lazy pass differs from the scalar one")
    t0 = time.process_time()
    _run_kernel(hh, keys, rho, q_pow[1], large, gain, scratch, 1, steps)
    full = (time.process_time() - t0) / (steps - 1) * 1e6
    share = float((tx.sum(axis=-1) ** 2).mean() / links)
    print(f"  lazy, {scheme}: {share * 100:.1f} % of the links drawn per TTI, {lazy:.1f} us per "
          f"TTI against the kernel's {full:.1f} us ({lazy / full:.2f}x); listed and "
          f"vectorised: {vec:.1f} us ({vec / full:.2f}x)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--subnetworks", type=int, default=30)
    ap.add_argument("--ttis", type=int, default=4000)
    ap.add_argument("--lazy", metavar="SCHEME", action="append", default=[],
                    help="also time the lazy design on SCHEME's transmit masks (repeatable)")
    args = ap.parse_args(argv)
    e, n, steps = args.episodes, args.subnetworks, args.ttis
    links = n * n
    keys = counter_keys(2024, list(range(e)), Stream.FADING_COUNTER)
    rng = np.random.default_rng(1)
    large = rng.random((e, links))
    h, gain = np.zeros((2, e, links)), np.empty((e, links))
    scratch = ar1_scratch()
    missed = np.empty(links, dtype=np.int8)
    rho = 0.96
    innov = math.sqrt(1 - rho * rho)
    _run_kernel(h, keys, rho, innov, large, gain, scratch, 0, 2)  # compile or load
    _run_fast_pass(h, keys, rho, innov, large, gain, missed, 0, 2)
    per = e * links * steps
    t0 = time.process_time()
    _run_kernel(h, keys, rho, innov, large, gain, scratch, 2, 2 + steps)
    kernel = (time.process_time() - t0) / per * 1e9
    t0 = time.process_time()
    _run_fast_pass(h, keys, rho, innov, large, gain, missed, 2, 2 + steps)
    fast = (time.process_time() - t0) / per * 1e9
    share = _redone(keys, links, 2, 2 + steps) / per
    _run_box_muller(h, keys, rho, innov, large, gain, 0, 2)
    t0 = time.process_time()
    _run_box_muller(h, keys, rho, innov, large, gain, 2, 2 + steps)
    box_muller = (time.process_time() - t0) / per * 1e9
    print(f"E = {e}, N = {n}: {e * links} links, {steps} TTIs (CPU time)")
    print(f"  ar1_gain_counter       {kernel:6.2f} ns per link and TTI")
    print(f"  its fast pass alone    {fast:6.2f} ns per link and TTI")
    print(f"  pairs redone           {share * 100:6.2f} %, "
          f"{(kernel - fast) / share:6.1f} ns per redone pair (with the list of them)")
    print(f"  ar1_gain_box_muller    {box_muller:6.2f} ns per link and TTI "
          f"({box_muller / kernel:.2f}x the ziggurat's kernel)")
    ap_xy = rng.uniform(0, 20, (e, n, 2))
    offset = rng.uniform(-2, 2, (e, n, 2))
    field = rng.standard_normal((e, 201, 201))
    los_until = rng.uniform(0, 15, (e, n, n))
    prm = np.array([6.0, 4.0, 7.2, 10.0, 0.5, 0.1, math.exp(-0.01),
                    math.exp(-0.1 * math.sqrt(2.0) / 10.0)])
    channel, scratch, out = (field, los_until, prm), np.empty((5, n)), np.empty((e, n, n))
    large_scale_moving(ap_xy, offset, channel, out, scratch)
    updates = max(steps // 10, 1)
    t0 = time.process_time()
    for _ in range(updates):
        large_scale_moving(ap_xy, offset, channel, out, scratch)
    moving = (time.process_time() - t0) / updates * 1e3
    print(f"  large_scale_moving     {moving:6.3f} ms per update "
          f"({moving * 1e6 / (e * links):.1f} ns per link)")
    maps = np.random.default_rng(2)
    shadowing_map((20.0, 20.0), 0.1, 10.0, maps)  # the spectral amplitudes, made once
    t0 = time.process_time()
    for _ in range(e):
        shadowing_map((20.0, 20.0), 0.1, 10.0, maps)
    per_map = (time.process_time() - t0) / e * 1e3
    print(f"  shadowing_map          {per_map:6.1f} ms per episode (20 m x 20 m hall, 0.1 m grid;"
          f" {per_map * 1e3 / steps:.2f} us per TTI of a {steps}-TTI episode)")
    for scheme in args.lazy:
        lazy_versus_kernel(scheme, e)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
