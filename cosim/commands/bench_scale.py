"""``cosim bench --subnetworks 30,300,...``: whole runs as the hall grows, at the density of the
scenario.

For each N the hall's sides are scaled by sqrt(N / N0) (N0 and the sides: the scenario's), so
the subnetworks per square metre stay those of the scenario (the paper's 30 in 20 x 20 m), and
one batch of E episodes of each scheme is run on each medium asked for, in a fresh interpreter
each: the time is the whole ``simulate`` call, the set-up (placement, channel, neighbour lists)
included, and the peak memory that interpreter's maximum resident set (its baseline, cosim and
numba imported, is printed once). A warm-up run fills the numba cache first, and each
interpreter loads its kernels with a tiny run (8 subnetworks, 2 steps) before the timed one, so
no figure includes compiling or loading the cache.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

from cosim.scenario import Scenario
from cosim.stopping import bound_preexec

_PROBE = """
import json, resource, time
from cosim import load_scenario, simulate
sc = load_scenario({path!r}, overrides={ov!r})
warm = load_scenario({path!r}, overrides={warm!r})
simulate(warm, {scheme!r}, episodes=1, seed={seed}, batch_size=1, jobs=1)  # load the kernels
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t0 = time.perf_counter()
r = simulate(sc, {scheme!r}, episodes={episodes}, seed={seed}, batch_size={episodes}, jobs=1)
wall = time.perf_counter() - t0
print(json.dumps({{"wall": wall, "steps": r.plant_steps, "base_kb": base,
                  "peak_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}}))
"""


def grown(scenario: Scenario, n: int) -> list[str]:
    """``--set`` overrides that make the hall hold ``n`` subnetworks at the scenario's density:
    each side times sqrt(n / N0) (the inner square with it), and an attempt budget of the
    scenario's per subnetwork."""
    dep = scenario.deployment
    f = math.sqrt(n / dep.subnetworks)
    w, h = (side * f for side in dep.area_m)
    attempts = max(dep.placement_attempts, math.ceil(dep.placement_attempts * n
                                                     / dep.subnetworks))
    return [f"deployment.subnetworks={n}", f"deployment.area_m=[{w:.6g}, {h:.6g}]",
            f"deployment.placement_attempts={attempts}"]


def probe(path: str, overrides: list[str], scheme: str, episodes: int, seed: int) -> dict:
    """One whole run in a fresh interpreter: wall seconds, plant-steps, resident set (kB)
    before and at the peak."""
    medium = [o for o in overrides if o.startswith("radio.interference.medium=")]
    warm = [*overrides, "deployment.subnetworks=8", "horizon_steps=2", *medium]
    code = _PROBE.format(path=path, ov=overrides, warm=warm, scheme=scheme, episodes=episodes,
                         seed=seed)
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True, preexec_fn=bound_preexec()).stdout
    return json.loads(out.strip().splitlines()[-1])


def scale_bench(path: str, scenario: Scenario, overrides: list[str], sizes: list[int],
                schemes: list[str], media: list[str], episodes: int, seed: int,
                refused: dict[tuple[int, str], str]) -> None:
    """Print plant-steps/s and peak memory of whole runs per N, scheme and medium; a size and
    medium in ``refused`` (beyond cosim's limits) is a row saying why instead."""
    print(f"cosim bench: {scenario.name} grown at its density "
          f"({scenario.deployment.subnetworks} in {scenario.deployment.area_m[0]:g} x "
          f"{scenario.deployment.area_m[1]:g} m), {scenario.horizon_steps} steps, E = {episodes},"
          f" whole runs (set-up included), one fresh interpreter each")
    for medium in media:  # the warm-up: compile every kernel into the numba cache
        for scheme in schemes:
            probe(path, [*overrides, *grown(scenario, 2 * scenario.deployment.subnetworks),
                         f"radio.interference.medium={medium}", "horizon_steps=5"],
                  scheme, 1, seed)
    print(f"{'N':>6} {'side m':>8} {'medium':>7} {'scheme':>12} {'wall s':>8} "
          f"{'plant-steps/s':>14} {'peak MB':>8}")
    base = None
    for n in sizes:
        grow = grown(scenario, n)
        side = scenario.deployment.area_m[0] * math.sqrt(n / scenario.deployment.subnetworks)
        for medium in media:
            if (n, medium) in refused:
                print(f"{n:6d} {side:8.1f} {medium:>7} {'all':>12}  refused: "
                      f"{refused[n, medium]}")
                continue
            for scheme in schemes:
                ov = [*overrides, *grow, f"radio.interference.medium={medium}"]
                r = probe(path, ov, scheme, episodes, seed)
                base = r["base_kb"] if base is None else base
                print(f"{n:6d} {side:8.1f} {medium:>7} {scheme:>12} {r['wall']:8.2f} "
                      f"{r['steps'] / r['wall']:14,.0f} {r['peak_kb'] / 1024:8.0f}", flush=True)
    if base is not None:
        print(f"(peak MB: the interpreter's maximum resident set; {base / 1024:.0f} MB of it is "
              "python, numpy, numba and cosim before the run)")
