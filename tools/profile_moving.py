"""Where a moving batch's time goes: cProfile of one batch of moving subnetworks (random
direction at 3 m/s) at N subnetworks grown at the paper's density, on the sparse or the dense
medium, after its set-up; the kernels are compiled first on a small batch. Prints the set-up
time, the run's time and the functions that took the most of it (docs/mobility.md#sparse).

    python tools/profile_moving.py sparse            # N = 1,000, E = 2, 200 steps, fixed
    python tools/profile_moving.py dense --subnetworks 300 --steps 400
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import time
from pathlib import Path

from cosim import load_scenario
from cosim.engine import BatchSimulation
from cosim.schemes import make_scheme

ROOT = Path(__file__).resolve().parents[1]
MOVING = ["deployment.mobility.model=random_direction", "deployment.mobility.speed_mps=3"]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("medium", choices=["sparse", "dense"])
    p.add_argument("--subnetworks", type=int, default=1000)
    p.add_argument("--episodes", type=int, default=2)
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--scheme", default="fixed")
    p.add_argument("--top", type=int, default=8)
    a = p.parse_args()
    path = ROOT / "scenarios" / "n30.yaml"
    side = 20.0 * (a.subnetworks / 30) ** 0.5  # the paper's density: 30 in 20 x 20 m
    sc = load_scenario(path, overrides=[
        f"deployment.subnetworks={a.subnetworks}", f"deployment.area_m=[{side}, {side}]",
        "deployment.placement_attempts=1000000", f"radio.interference.medium={a.medium}",
        f"horizon_steps={a.steps}", *MOVING])
    spec = sc.scheme(a.scheme)
    warm = load_scenario(path, overrides=["horizon_steps=20", "radio.interference.neighbours=8",
                                          f"radio.interference.medium={a.medium}", *MOVING])
    BatchSimulation(warm, make_scheme(spec.name, spec.kind, spec.params), 1, range(2)).run()
    t = time.perf_counter()
    sim = BatchSimulation(sc, make_scheme(spec.name, spec.kind, spec.params), sc.seed,
                          range(a.episodes))
    print(f"set-up {time.perf_counter() - t:.2f} s")
    prof = cProfile.Profile()
    t = time.perf_counter()
    prof.runcall(sim.run)
    print(f"run {time.perf_counter() - t:.2f} s")
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(a.top)
    print(out.getvalue())


if __name__ == "__main__":
    main()
