"""Where one batch's time goes: a whole run under cProfile, the kernels by their own time.

    python tools/profile_run.py scenarios/n30.yaml --subnetworks 1000 --episodes 4 \\
        --steps 1000 --scheme fixed --medium sparse --set channel.shadowing_grid_m=0.5 \\
        [--set channel.fading_model=ar1 --set channel.doppler_hz=10] [--top 12]

The hall is grown to ``--subnetworks`` at the scenario's density as ``cosim bench
--subnetworks`` grows it (cosim/commands/bench_scale.py); the kernels are loaded first by a run
of 8 subnetworks and 2 steps, so that no compilation is timed. Prints the wall and CPU seconds
of the batch and the functions with the most time of their own (each compiled kernel is one
call per event: its own time is the kernel's). cProfile adds about 1 us per Python call, a few
per cent of these runs.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

from cosim import load_scenario, simulate
from cosim.commands.bench_scale import grown


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--subnetworks", type=int, required=True)
    ap.add_argument("--episodes", type=int, default=4)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--scheme", default="fixed")
    ap.add_argument("--medium", default="sparse")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--top", type=int, default=12)
    args = ap.parse_args(argv)
    base = load_scenario(args.scenario)
    over = [f"episodes={args.episodes}", f"horizon_steps={args.steps}",
            *grown(base, args.subnetworks), f"radio.interference.medium={args.medium}",
            *args.overrides]
    sc = load_scenario(args.scenario, overrides=over)
    warm = load_scenario(args.scenario, overrides=[*over, "deployment.subnetworks=8",
                                                   "horizon_steps=2"])
    simulate(warm, args.scheme, episodes=1, seed=args.seed, batch_size=1, jobs=1)
    prof = cProfile.Profile()
    wall, cpu = time.perf_counter(), time.process_time()
    prof.enable()
    r = simulate(sc, args.scheme, episodes=args.episodes, seed=args.seed,
                 batch_size=args.episodes, jobs=1)
    prof.disable()
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    print(f"{args.scheme}, N = {args.subnetworks}, E = {args.episodes}, {args.steps} steps: "
          f"{wall:.2f} s wall, {cpu:.2f} s CPU, {r.plant_steps / wall:,.0f} plant-steps/s")
    pstats.Stats(prof).sort_stats("tottime").print_stats(args.top)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
