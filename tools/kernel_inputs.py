"""Which of the engine's inputs change with the BLAS kernel or numpy's SIMD loops, and by how
much: the experiment behind docs/reproducibility.md.

    OPENBLAS_CORETYPE=SkylakeX python -m tools.kernel_inputs --save /tmp/skx.npz
    OPENBLAS_CORETYPE=Haswell  python -m tools.kernel_inputs --against /tmp/skx.npz
    NPY_DISABLE_CPU_FEATURES=X86_V4 python -m tools.kernel_inputs --against /tmp/skx.npz

It computes, for a scenario (default scenarios/n30.yaml) and a few episodes, the plant's A and
B, the LQR gain K (the DARE solve, in scipy's LAPACK), and each episode's set-up (large-scale
and small-scale gains, initial states); ``--save`` writes them, ``--against`` prints for each
the largest relative difference from a saved file and how many entries differ.
"""

from __future__ import annotations

import argparse

import numpy as np

from cosim.episodes import draw_setup
from cosim.plant import build_plant
from cosim.provenance import blas_kernels
from cosim.scenario import load_scenario


def inputs(scenario: str, episodes: int) -> dict[str, np.ndarray]:
    sc = load_scenario(scenario)
    model = build_plant(sc.plant)
    setup = draw_setup(sc, sc.seed, list(range(episodes)))
    return {"A": model.A, "B": model.B, "K": model.K, "large_scale": setup.large_scale,
            "gain": setup.gain, "x0": setup.x0}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="scenarios/n30.yaml")
    p.add_argument("--episodes", type=int, default=4)
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--save", metavar="FILE.npz")
    what.add_argument("--against", metavar="FILE.npz")
    args = p.parse_args(argv)
    got = inputs(args.scenario, args.episodes)
    print("BLAS:", ", ".join(f"{k}: {v}" for k, v in blas_kernels().items()))
    print("K:", " ".join(float(v).hex() for v in got["K"].ravel()))
    if args.save:
        np.savez(args.save, **got)
        return 0
    want = np.load(args.against)
    for name, w in want.items():
        diff = np.abs(got[name] - w)
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.where(diff > 0, diff / np.abs(w), 0.0)
        print(f"{name:>12}: largest relative difference {rel.max():.2e}, "
              f"{np.count_nonzero(diff)} of {diff.size} entries differ")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
