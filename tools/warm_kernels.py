"""Fill numba's cache of cosim's kernels once, before the test suite's workers start.

    python -m tools.warm_kernels [--quiet]

Each compiled kernel is compiled the first time a process calls it, unless numba's cache
(``cosim/kernels/__pycache__``) already holds it; the cache is per install. In a fresh clone
the suite's two workers would each compile the kernels their first tests touch, often the same
ones at the same time. This runs tiny simulations (8 subnetworks, 3 TTIs, one episode) of every
scheme of every scenario preset, and of the paper's scenario on the sparse medium, with AR(1)
fading from both counter generators, block fading, short packets and the downlink over the air,
so that the kernels they reach are compiled once and loaded from the cache afterwards.
``.ci/run`` runs it beside the type check. It checks no result; a preset or variant that cannot
run at this size is skipped and named.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from cosim import load_scenario, simulate
from cosim.scenario import ScenarioError

ROOT = Path(__file__).resolve().parents[1]
TINY = ["horizon_steps=3", "episodes=1"]
VARIANTS = [  # on the paper's scenario, beside the presets as they are
    ["radio.interference.medium=sparse"],
    ["channel.fading_model=ar1", "channel.doppler_hz=10"],
    ["channel.fading_model=ar1", "channel.doppler_hz=10", "channel.fading_generator=box_muller"],
    ["channel.fading_model=block", "channel.fading_coherence_ms=2"],
    ["radio.link_model=finite_blocklength"],
    ["radio.downlink=over_the_air"],
    ["radio.interference.medium=sparse", "radio.downlink=over_the_air"],
    ["radio.interference.medium=sparse", "channel.fading_model=ar1", "channel.doppler_hz=10",
     "channel.fading_generator=box_muller"],
]


def _runs() -> list[tuple[Path, list[str]]]:
    presets = sorted((ROOT / "scenarios").glob("*.yaml"))
    runs = [(p, ["deployment.subnetworks=8", *TINY]) for p in presets]
    runs += [(ROOT / "scenarios" / "n30.yaml", ["deployment.subnetworks=8", *TINY, *v])
             for v in VARIANTS]
    return runs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quiet", action="store_true", help="print only the total")
    args = ap.parse_args(argv)
    start, done, skipped = time.perf_counter(), 0, []
    for path, over in _runs():
        try:
            sc = load_scenario(path, overrides=over)
        except ScenarioError as exc:  # a preset that does not shrink to 8 subnetworks
            skipped.append(f"{path.name} {' '.join(over[len(TINY) + 1:])}: {exc}")
            continue
        for name in sc.schemes:
            try:
                simulate(sc, name, episodes=1, seed=1)
                done += 1
            except ScenarioError as exc:  # refused on this variant (e.g. a medium)
                skipped.append(f"{path.name} {name}: {exc}")
    if not args.quiet:
        for line in skipped:
            print(f"skipped: {line}")
    print(f"warm_kernels: {done} tiny runs in {time.perf_counter() - start:.1f} s, "
          f"{len(skipped)} skipped")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
