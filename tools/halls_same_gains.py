"""The sparse medium against the dense one on the same large-scale gains, at hall size.

    python -m tools.halls_same_gains simulate [--fading rayleigh|none] [--episodes 8]
        [--steps 100] [--subnetworks 3375] [--scenario scenarios/hall-300x150.yaml]
    python -m tools.halls_same_gains full-load [--episodes 3] [...]

The two media of a large hall normally differ in three ways at once: the shadowing (the dense
channel draws the field exactly at the 2N points, the sparse one reads the FFT map), the
random draws (LOS per link, static fading) and the sparse approximation itself (the k
strongest interferers kept, the others summed into D_n and heard at the slot's mean power).
This tool removes the first two so that only the third is left:

- both media read one shadowing field, the FFT map drawn from a generator seeded by the
  deployment's positions (the dense channel's Cholesky field and the sparse medium's map are
  both replaced by it), and LOS is by threshold (``channel.los_mode=threshold``, no draws);
- ``simulate``: fixed power on both media, the same episodes (seed 2024), printing per episode
  the mean SINR in dB of the transmissions and the fallen share, and their differences. With
  ``--fading none`` the gains are then identical; with ``rayleigh`` the static fading is drawn
  for every link (dense) or for the kept ones (sparse), the same distribution, other draws;
- ``full-load``: no simulation. Every sensor transmits at Pmax; per receiver the SINR with every
  link faded (dense) against the kept links with the same fading draws plus p D_n (sparse), on
  one large-scale gain matrix: the error of the background at its mean alone.

docs/halls.md#media gives the figures (``results/halls/same-gains.txt``).
"""

from __future__ import annotations

import argparse
import hashlib
from pathlib import Path

import numpy as np

import cosim.channel as channel
import cosim.neighbours as nbm
from cosim import deployment as dep
from cosim import load_scenario
from cosim.engine import simulate
from cosim.radio import noise_power_mw
from cosim.rng import Stream, generator
from cosim.scenario import Scenario
from cosim.shadow_map import field_at, shadowing_map

ROOT = Path(__file__).resolve().parents[1]


def hall(args: argparse.Namespace, extra: list[str]) -> Scenario:
    """The scenario with threshold LOS, at ``--subnetworks`` with the hall's density kept."""
    base = ["channel.los_mode=threshold", *extra]
    sc = load_scenario(args.scenario)
    if args.subnetworks != sc.deployment.subnetworks:
        w, h = sc.deployment.area_m
        scale = (args.subnetworks / sc.deployment.subnetworks) ** 0.5
        base += [f"deployment.subnetworks={args.subnetworks}",
                 f"deployment.area_m=[{w * scale:.2f}, {h * scale:.2f}]"]
    return load_scenario(args.scenario, base)


def one_field(sc: Scenario) -> None:
    """Both media read the FFT map seeded by the points it is read at (module docstring)."""
    cfg, area = sc.channel, sc.deployment.area_m

    def field(points: np.ndarray) -> np.ndarray:
        seed = int.from_bytes(hashlib.sha256(points.tobytes()).digest()[:8], "little")
        grid = shadowing_map(area, cfg.shadowing_grid_m, cfg.shadowing_correlation_m,
                             np.random.default_rng(seed))
        inside = np.clip(points, 0.0, np.asarray(area, dtype=float))
        return field_at(grid, inside, cfg.shadowing_grid_m, cfg.shadowing_correlation_m)

    channel.correlated_field = lambda points, corr, rng: field(points)  # type: ignore[assignment]
    nbm.shadowing_field = (  # type: ignore[assignment]
        lambda layout, c, a, rng: field(np.concatenate([layout.sensor, layout.ap])))


def run_simulate(args: argparse.Namespace) -> None:
    extra = [f"channel.fading={args.fading}", f"horizon_steps={args.steps}"]
    one_field(hall(args, extra))
    rows = {}
    for medium in ("dense", "sparse"):
        sc = hall(args, [*extra, f"radio.interference.medium={medium}"])
        res = simulate(sc, "fixed", episodes=args.episodes, seed=2024, batch_size=1)
        sinr = res.sinr_db_sum / np.maximum(res.tx_count, 1)
        fallen = (res.mean_lqr > sc.metrics.fallen_cost).mean(axis=1)
        rows[medium] = (sinr, fallen)
        print(f"{medium:6s} mean SINR dB by episode {np.round(sinr, 3)}; fallen "
              f"{np.round(100 * fallen, 2)} %", flush=True)
    root = np.sqrt(args.episodes)
    for k, (name, unit, scale) in enumerate((("mean SINR", "dB", 1.0),
                                             ("fallen share", "points", 100.0))):
        d = scale * (rows["sparse"][k] - rows["dense"][k])
        print(f"sparse - dense {name}: {np.round(d, 3)}; mean {d.mean():+.3f} +- "
              f"{d.std(ddof=1) / root:.3f} {unit}")


def run_full_load(args: argparse.Namespace) -> None:
    sc = hall(args, [])
    r = sc.radio
    noise = noise_power_mw(r.bandwidth_hz / r.subbands, r.noise_figure_db, r.temperature_k)
    p = 10.0 ** (r.p_max_dbm / 10.0)
    cutoff, k = nbm.cutoff_gain(sc, noise), r.interference.neighbours
    one_field(sc)
    rows = []
    for ep in range(args.episodes):
        layout = dep.place(sc.deployment, generator(sc.seed, ep, Stream.DEPLOYMENT))
        large = channel.large_scale_gain(layout, sc.channel,
                                         generator(sc.seed, ep, Stream.CHANNEL))  # [tx, rx]
        n = large.shape[0]
        faded = generator(sc.seed, ep, Stream.FADING).exponential(size=large.shape) * large
        lists = nbm.from_dense(large, k, cutoff)
        own = p * faded[np.arange(n), np.arange(n)]
        every = p * faded.sum(axis=0) - own
        rx = np.repeat(np.arange(n)[:, None], lists.index.shape[1] - 1, axis=1)
        slot = lists.index[:, 1:] >= 0
        kept = np.zeros(n)
        np.add.at(kept, rx[slot], p * faded[lists.index[:, 1:][slot], rx[slot]])
        sparse = kept + p * lists.dropped
        dense_db = 10 * np.log10(own / (every + noise))
        sparse_db = 10 * np.log10(own / (sparse + noise))
        rows.append([sparse_db.mean() - dense_db.mean(), np.mean(sparse_db < -5.0)
                     - np.mean(dense_db < -5.0), np.mean(p * lists.dropped / sparse)])
        print(f"episode {ep}: mean SINR sparse - dense {rows[-1][0]:+.5f} dB, share below "
              f"-5 dB {rows[-1][1]:+.5f}, background's share of the interference "
              f"{rows[-1][2]:.3f}", flush=True)
    a = np.array(rows)
    print(f"mean over {args.episodes} episodes: {np.round(a.mean(0), 5)} (se "
          f"{np.round(a.std(0, ddof=1) / np.sqrt(args.episodes), 5)})")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", choices=("simulate", "full-load"))
    ap.add_argument("--fading", choices=("rayleigh", "none"), default="rayleigh")
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--subnetworks", type=int, default=3375)
    ap.add_argument("--scenario", type=Path, default=ROOT / "scenarios/hall-300x150.yaml")
    args = ap.parse_args(argv)
    (run_simulate if args.mode == "simulate" else run_full_load)(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
