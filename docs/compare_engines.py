"""Every scheme of a scenario with the previous engine (cosim.engine_v1) and the compiled one
(cosim.engine), side by side: same fallen plants? p99 and the largest relative difference
of any plant's mean LQR cost. The comparison of docs/engine-v2.md:

    PYTHONPATH=. python docs/compare_engines.py scenarios/n30.yaml --set episodes=20 \\
        --set horizon_steps=4000 --set seed=2024 --set plant.control_delay_ms=0
"""

from __future__ import annotations

import argparse

import numpy as np

from cosim import engine, engine_v1
from cosim.scenario import load_scenario


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scenario")
    p.add_argument("--set", dest="overrides", action="append", default=[])
    args = p.parse_args()
    sc = load_scenario(args.scenario, overrides=args.overrides)
    print(f"{'scheme':>16} {'p99 v1':>14} {'p99 v2':>14} {'max rel diff':>12} "
          f"{'fallen v1/v2':>12} {'same fallen':>11} {'same bins+packets':>17}")
    for spec in sc.schemes:
        a, b = engine_v1.simulate(sc, spec.name), engine.simulate(sc, spec.name)
        fa, fb = a.mean_lqr > sc.metrics.diverged_cost, b.mean_lqr > sc.metrics.diverged_cost
        rel = float(np.max(np.abs(a.mean_lqr - b.mean_lqr) / np.abs(a.mean_lqr)))
        same = all(np.array_equal(getattr(a, f), getattr(b, f)) for f in
                   ("hist_x", "hist_theta", "delivered", "dropped", "updates"))
        print(f"{spec.name:>16} {a.summary()['p99_mean_lqr']:14.6g} "
              f"{b.summary()['p99_mean_lqr']:14.6g} {rel:12.1e} "
              f"{f'{fa.sum()}/{fb.sum()}':>12} {str(np.array_equal(fa, fb)):>11} "
              f"{str(same):>17}")


if __name__ == "__main__":
    main()
