"""``cosim bench``: plant-steps per second of each scheme (one process)."""

from __future__ import annotations

import argparse
import os
import platform
import tempfile

from cosim.commands.common import (
    add_batch_arg,
    add_scenario_args,
    batch_of,
    check_seed,
    placement_errors_as_scenario_errors,
    positive_int,
    scenario_from_args,
    selected_schemes,
)


def add_parser(sub, name: str) -> None:
    p = sub.add_parser(name, help="measure simulation speed per scheme", description=__doc__)
    add_scenario_args(p)
    p.add_argument("--episodes", type=positive_int, default=100,
                   help="episodes per scheme (default 100)")
    p.add_argument("--steps", type=positive_int, help="horizon (default: the scenario's)")
    add_batch_arg(p, "episodes per batch")
    p.add_argument("--record-overhead", action="store_true",
                   help="also time recording one episode to Rerun (as cosim run --record does)")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from cosim.engine import simulate

    args.batch = batch_of(args)
    if args.steps:
        args.overrides = [*args.overrides, f"horizon_steps={args.steps}"]
    scenario = scenario_from_args(args)
    check_seed(args.seed)
    print(f"cosim bench: {scenario.name}, N = {scenario.deployment.subnetworks}, "
          f"{args.episodes} episodes x {scenario.horizon_steps} steps, batch {args.batch}, "
          f"1 process on {platform.processor() or platform.machine()} ({os.cpu_count()} cores)")
    print(f"{'scheme':>16} {'seconds':>9} {'plant-steps/s':>14} {'s per 500 ep':>13}")
    for name in selected_schemes(scenario, args.schemes):
        with placement_errors_as_scenario_errors(scenario):
            r = simulate(scenario, name, episodes=args.episodes, seed=args.seed,
                         batch_size=args.batch)
        rate = r.plant_steps / r.elapsed_s
        per500 = r.elapsed_s * 500 / args.episodes * 4000 / scenario.horizon_steps
        print(f"{name:>16} {r.elapsed_s:9.2f} {rate:14,.0f} {per500:13.1f}", flush=True)
        if args.record_overhead:
            from cosim.recording import format_overhead, measure_overhead

            with tempfile.TemporaryDirectory() as tmp:
                print(format_overhead(name, measure_overhead(scenario, name, tmp, args.seed)))
    return 0
