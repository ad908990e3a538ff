"""The plant kernels timed alone, per call, on a real batch's arrays; and whole runs.

    python tools/bench_plant.py [--scenario scenarios/n30.yaml] [--scheme fixed]
        [--episodes 20] [--steps 1000] [--calls 200] [--repeats 60] [--set KEY=VALUE ...]
    python tools/bench_plant.py --whole [--schemes cica,fixed] [--episodes 20] [--steps 2000]

Kernel mode: one ``BatchSimulation`` of E episodes of the scheme is run for ``--steps`` ms
(so the states, forces and costs are those of a running batch), then ``kernels.advance``
and ``kernels.cost`` are called ``--calls`` times in a row on copies of its arrays, the
arrays restored before every repeat; the figure is the median over ``--repeats`` of the
mean time per call, in microseconds (this process's CPU time), with the minimum beside it.
Each repeat is paired with one of a fixed reference kernel (``_reference``: a 4-state
linear step on arrays of its own, the same code whatever cosim is imported), and the median
of the per-pair ratios is printed too: on a shared machine whose speed drifts between
processes, that ratio is the figure to compare across two checkouts.

Whole mode: the run of each scheme (E episodes x ``--steps`` ms, one process); prints each
run's CPU seconds and plant-steps per CPU second (the simulation alone, without the imports
and the deployment draw). Time it from outside as a whole process too.

The scenario path is read relative to the checkout of the ``cosim`` that is imported, so
``PYTHONPATH=/other/checkout python tools/bench_plant.py`` times another version of cosim
side by side with this one (the kernels' signatures are the same since the plant kernels
were written: ``advance(plant_f, model, w, row, has_w)`` and ``cost(plant_f, plant_bits,
model, meter_i, hist, edges, table)``).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
from numba import njit

import cosim
from cosim import engine, kernels
from cosim.scenario import load_scenario
from cosim.schemes import make_scheme


def _scenario(args: argparse.Namespace, steps: int):
    path = Path(args.scenario)
    if not path.is_absolute():
        path = Path(cosim.__file__).resolve().parents[1] / path
    return load_scenario(path, overrides=[f"horizon_steps={steps}", *args.set])


def _batch(sc, scheme: str, episodes: int) -> engine.BatchSimulation:
    spec = sc.scheme(scheme)
    return engine.BatchSimulation(sc, make_scheme(spec.name, spec.kind, spec.params), 1,
                                  list(range(episodes)))


@njit(cache=True)
def _reference(x, a, out):
    """out = clip(A x) for x [4, E, N]: the reference workload (fixed code, own arrays)."""
    for e in range(x.shape[1]):
        for i in range(4):
            s = out[i, e]
            s[:] = 0.0
            for j in range(4):
                aij = a[i, j]
                if aij != 0.0:
                    for n in range(x.shape[2]):
                        s[n] += aij * x[j, e, n]
            for n in range(x.shape[2]):
                v = s[n]
                s[n] = -1e3 if v < -1e3 else (1e3 if v > 1e3 else v)


def _per_call(fn, restore, calls: int, repeats: int, shape: tuple[int, int]
              ) -> tuple[float, float, float, float]:
    """(median, min) over the repeats of the mean CPU microseconds per call of ``fn()``, the
    median ratio of each repeat to a repeat of the reference kernel beside it, and the ratio
    of the two minima (the steadier one when other jobs load the machine)."""
    rng = np.random.default_rng(0)
    x, out = rng.normal(size=(4, *shape)), np.empty((4, *shape))
    a = np.eye(4) + 1e-3 * rng.normal(size=(4, 4))
    fn()  # compiled and warm
    _reference(x, a, out)
    got, ratios, ref = [], [], []
    for _ in range(repeats):
        restore()
        t0 = time.process_time_ns()
        for _ in range(calls):
            fn()
        t1 = time.process_time_ns()
        for _ in range(calls):
            _reference(x, a, out)
        t2 = time.process_time_ns()
        got.append((t1 - t0) / calls / 1e3)
        ref.append(max(t2 - t1, 1) / calls / 1e3)
        ratios.append(got[-1] / ref[-1])
    return statistics.median(got), min(got), statistics.median(ratios), min(got) / min(ref)


def kernels_mode(args: argparse.Namespace) -> None:
    sc = _scenario(args, args.steps)
    sim = _batch(sc, args.scheme, args.episodes)
    sim.run()
    st = sim.state
    plant_f, model = st.plant_f, sim.model_vec
    saved_f, saved_i, saved_h = plant_f.copy(), st.meter_i.copy(), st.hist.copy()
    bits = plant_f.view(np.int64)
    w, row = sim.process.block(0) if sim.process.active else sim._no_noise
    has_w = sim.process.active

    def restore() -> None:
        plant_f[:] = saved_f
        st.meter_i[:] = saved_i
        st.hist[:] = saved_h

    def advance() -> None:
        kernels.advance(plant_f, model, w, row, has_w)

    def cost() -> None:
        kernels.cost(plant_f, bits, model, st.meter_i, st.hist, sim.edges, sim.table)

    e, n = sim.shape
    for name, fn in (("advance", advance), ("cost", cost)):
        med, low, ratio, low_ratio = _per_call(fn, restore, args.calls, args.repeats, (e, n))
        print(f"{name:8s} E={e} N={n}: {med:7.2f} us per call (min {low:.2f}), "
              f"{1e3 * med / (e * n):6.2f} ns per plant-step; x the reference: {ratio:.3f} "
              f"(median), {low_ratio:.3f} (minima)")


def whole_mode(args: argparse.Namespace) -> None:
    sc = _scenario(args, args.steps)
    for scheme in args.schemes.split(","):
        sim = _batch(sc, scheme, args.episodes)
        t0 = time.process_time()
        sim.run()
        cpu = time.process_time() - t0
        steps = args.episodes * sc.deployment.subnetworks * args.steps
        print(f"{scheme:8s} E={args.episodes} {args.steps} steps: {cpu:.3f} s cpu, "
              f"{steps / cpu / 1e6:.2f} M plant-steps per cpu second")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="scenarios/n30.yaml")
    p.add_argument("--scheme", default="fixed")
    p.add_argument("--schemes", default="cica,fixed")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--steps", type=int, default=0, help="default: 1000 (kernels), 2000 (whole)")
    p.add_argument("--calls", type=int, default=200)
    p.add_argument("--repeats", type=int, default=60)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--whole", action="store_true")
    args = p.parse_args()
    if args.whole:
        args.steps = args.steps or 2000
        whole_mode(args)
    else:
        args.steps = args.steps or 1000
        kernels_mode(args)


if __name__ == "__main__":
    main()
