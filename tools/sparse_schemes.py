"""How far the sub-band allocators and MPR on the sparse medium's neighbour graph are from the
dense ones (the figures of docs/subbands.md#sparse and docs/mpr.md#sparse).

``allocators``: N = 300 at the paper's density (30 in 20 x 20 m), K = 3, 4 deployments of
seed 21 (dense channel); for k kept interferers per receiver, the share of subnetworks that
SISA (10 sweeps from the same random start), the sequential greedy and the colouring put on
the same sub-band as the dense allocator on the same gains, and SISA's objective (the total
co-channel weight sum_n sum_{m on n's sub-band} g_mn / g_nn) of SISA's and the greedy's
assignments on the whole gain matrix.

``mpr``: N = 300, k = 64, 6 episodes x 200 steps of seed 21 on the sparse medium: the mean
SINR, delivered share and median cost of fixed power and of MPR with neighbourhoods of
several sizes (and the dense MPR), with the seconds each took.

    python -m tools.sparse_schemes allocators
    python -m tools.sparse_schemes mpr
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from cosim import allocators, load_scenario, simulate
from cosim.episodes import draw_setup
from cosim.kernels.subband_sparse import greedy_sparse_batch, sisa_sparse_batch
from cosim.neighbours import from_dense
from cosim.scenario import Scenario

ROOT = Path(__file__).resolve().parents[1]


def grown(path: str, n: int, *extra: str) -> Scenario:
    """The scenario at ``path`` with n subnetworks at the paper's density."""
    side = 20.0 * (n / 30) ** 0.5
    return load_scenario(ROOT / path, overrides=[
        f"deployment.subnetworks={n}", f"deployment.area_m=[{side}, {side}]",
        "deployment.placement_attempts=1000000", *extra])


def co_channel_weight(gain: np.ndarray, a: np.ndarray) -> np.ndarray:
    """SISA's objective on the whole matrix: sum_n sum_{m != n, a_m = a_n} g[m, n, a_n] /
    g[n, n, a_n] (github abodedaniel/CADIC, Experiments_Scripts/
    Control_aware_joint_power_and_channel.py), per episode."""
    n = gain.shape[1]
    out = []
    for e in range(gain.shape[0]):
        k = a[e]
        w = gain[e][:, np.arange(n), k] / gain[e][np.arange(n), np.arange(n), k][None, :]
        same = k[:, None] == k[None, :]
        np.fill_diagonal(same, False)
        out.append(float((w * same).sum()))
    return np.array(out)


def allocator_table() -> None:
    sc = grown("scenarios/subbands-n30.yaml", 300)
    setup = draw_setup(sc, 21, range(4))
    gain = np.ascontiguousarray(setup.gain)
    start = np.random.default_rng(1).integers(0, 3, (4, 300))
    dense_sisa = start.copy()
    allocators.sisa_batch(gain, dense_sisa, 10)
    dense_greedy = np.zeros((4, 300), np.int64)
    allocators.greedy_batch(gain, 3, dense_greedy)
    dense_colour = allocators.colouring_batch(gain, 3)
    print("| k | same sub-band: SISA | greedy | colouring | co-channel weight: SISA (dense "
          f"{co_channel_weight(gain, dense_sisa).mean():.2f}; its random start "
          f"{co_channel_weight(gain, start).mean():.2f}) | greedy (dense "
          f"{co_channel_weight(gain, dense_greedy).mean():.2f}) |")
    print("|---:|---:|---:|---:|---:|---:|")
    for keep in (32, 64, 128, 299):
        lists = [from_dense(g, keep, 0.0) for g in setup.large_scale]
        index = np.stack([b.index for b in lists])
        dropped = np.stack([b.dropped for b in lists])
        e = np.arange(4)[:, None, None]
        rx = np.arange(300)[None, :, None]
        sg = np.ascontiguousarray(np.where((index >= 0)[..., None],
                                           gain[e, np.maximum(index, 0), rx], 0.0))
        s = start.copy()
        sisa_sparse_batch(sg, index, dropped, s, 10)
        g = np.zeros((4, 300), np.int64)
        greedy_sparse_batch(sg, index, dropped, 3, g)
        c = allocators.colouring_sparse_batch(sg, index, 3)
        print(f"| {keep} | {np.mean(s == dense_sisa):.3f} | {np.mean(g == dense_greedy):.3f} | "
              f"{np.mean(c == dense_colour):.3f} | {co_channel_weight(gain, s).mean():.2f} | "
              f"{co_channel_weight(gain, g).mean():.2f} |")


def mpr_table() -> None:
    print("| scheme | medium | mean SINR dB | delivered | median cost | seconds |")
    print("|---|---|---:|---:|---:|---:|")
    runs = [("fixed", "sparse", None), *[("mpr", "sparse", h) for h in (8, 32, 64, 128, 300)],
            ("mpr", "dense", None)]
    for scheme, medium, hood in runs:
        extra = [f"schemes.mpr.neighbourhood={hood}"] if hood else []
        sc = grown("scenarios/n30.yaml", 300, "horizon_steps=200",
                   f"radio.interference.medium={medium}", "radio.interference.neighbours=64",
                   *extra)
        t = time.perf_counter()
        r = simulate(sc, scheme, episodes=6, seed=21, batch_size=6, jobs=1)
        took = time.perf_counter() - t
        m = np.stack([r.sinr_db_sum / np.maximum(r.tx_count, 1),
                      r.delivered.sum(1) / r.generated.sum(1), np.median(r.mean_lqr, axis=1)])
        name = scheme if hood is None else f"mpr, neighbourhood {hood}"
        print(f"| {name} | {medium} | {m[0].mean():.2f} | {m[1].mean():.4f} | "
              f"{m[2].mean():.2f} | {took:.1f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("table", choices=("allocators", "mpr"))
    args = ap.parse_args()
    allocator_table() if args.table == "allocators" else mpr_table()


if __name__ == "__main__":
    main()
