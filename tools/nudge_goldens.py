"""How far the golden runs move when their inputs move by a relative 1e-14 to 1e-7: the
experiment behind the tolerance of tests/test_golden.py (docs/reproducibility.md).

    python -m tools.nudge_goldens [--relative 1e-14 1e-11 1e-9 1e-7] [--cases d0-cica ...]
    python -m tools.nudge_goldens --committed      # this machine's runs against tests/golden

For every golden case and every input of :mod:`tests.perturb` (the LQR gain, the channel
gains, the initial states) nudged by each relative size, it prints the largest difference of
any float accumulator or trace, relative to that field's magnitude, from the case's unnudged
run on this machine,
and how many integer entries (counts, histograms) changed. With ``--committed`` it prints
instead how far this machine's unnudged runs are from the committed golden file: run it under
another BLAS kernel (``OPENBLAS_CORETYPE=Haswell`` or ``Sandybridge``) to measure what a
machine that picks that kernel sees.
"""

from __future__ import annotations

import argparse

import numpy as np

from tests.golden import GOLDEN, cases, gap, record, run_case
from tests.perturb import INPUTS, nudged


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--relative", type=float, nargs="+", default=[1e-14, 1e-11, 1e-9, 1e-7])
    p.add_argument("--cases", nargs="+", default=list(cases()))
    p.add_argument("--committed", action="store_true",
                   help="compare this machine's runs with the committed golden file instead")
    args = p.parse_args(argv)
    if args.committed:
        return _against_committed(args.cases)
    heads = " ".join(f"in {u:7.0e}: out / ints" for u in args.relative)
    print(f"{'case':<22} {'input':<14} {heads}")
    overall = 0.0
    for name in args.cases:
        base = record(run_case(name), name)
        for what in INPUTS:
            cells = []
            for rel_in in args.relative:
                with nudged(what, rel_in):
                    got = record(run_case(name), name)
                rel, ints, _ = gap(got, base)
                overall = max(overall, rel)
                cells.append(f"{rel:>12.2e} / {ints:<4}")
            print(f"{name:<22} {what:<14} " + " ".join(cells), flush=True)
    print(f"largest relative difference: {overall:.2e}")
    return 0


def _against_committed(names: list[str]) -> int:
    golden = np.load(GOLDEN)
    overall = 0.0
    print(f"{'case':<22} {'relative':>10} {'ints':>5}")
    for name in names:
        want = {k: golden[k] for k in golden.files if k.startswith(f"{name}/")}
        rel, ints, where = gap(record(run_case(name), name), want)
        overall = max(overall, rel)
        print(f"{name:<22} {rel:>10.2e} {ints:>5}  {where}", flush=True)
    print(f"largest relative difference: {overall:.2e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
