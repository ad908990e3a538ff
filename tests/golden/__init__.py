"""Golden outputs of the engine: the accumulators and traces of a fixed set of small runs,
recorded from the engine as it was when the previous numpy engine (v1) and the compiled one
(v2) agreed on them to 1e-12 (they were the same numbers; v1 then left the package).

Every committed result was computed by an engine that reproduces these numbers, so a change
that moves any of them moves the results too. They were recorded with OpenBLAS's SkylakeX
kernel; elsewhere they hold within :data:`RTOL` of each field's magnitude, not bit for bit
(docs/reproducibility.md). Regenerate (only for a deliberate model change, and say why in
the commit) with ``python -m tests.golden``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cosim import engine
from tests.conftest import small

GOLDEN = Path(__file__).with_name("golden.npz")

ACCUMULATORS = ("mean_lqr", "exceed_x", "exceed_theta", "tx_count", "updates", "generated",
                "delivered", "dropped", "hist_x", "hist_theta", "age_sum", "sinr_db_sum")
TRACED = ("eta", "x", "theta", "force", "power_mw", "sinr_db", "backlog")
TRACE_EVERY = 3  # keep every 3rd step of the traces (the file stays small)

MOVING = ("horizon_steps=200", "plant.control_delay_ms=2", "plant.process_noise_std=0.01",
          "plant.wrap_angle=true", "channel.fading_model=ar1", "channel.doppler_hz=100",
          "traffic.buffer_packets=2", "schemes.cica.cost_source=controller",
          "channel.fading_generator=stream")
BLOCK = ("horizon_steps=120", "channel.fading_model=block", "channel.fading_coherence_ms=9",
         "channel.fading_generator=stream")
# the counter-based generator, recorded when it was written (not from v1)
COUNTER = ("horizon_steps=200", "channel.fading_model=ar1", "channel.doppler_hz=60")
COUNTER_BLOCK = ("horizon_steps=120", "channel.fading_model=block",
                 "channel.fading_coherence_ms=9")


def cases() -> dict[str, tuple[tuple[str, ...], str, int, int, bool]]:
    """name -> (overrides of the small scenario, scheme, episodes, seed, traced)."""
    out = {}
    for delay in (0, 1):
        for scheme in ("no_interference", "fixed", "rr5", "cica", "mpr"):
            out[f"d{delay}-{scheme}"] = (("horizon_steps=250", f"plant.control_delay_ms={delay}"),
                                         scheme, 3, 8, False)
    for scheme in ("fixed", "rr10", "cica", "mpr"):
        out[f"moving-{scheme}"] = (MOVING, scheme, 2, 3, False)
    for scheme in ("fixed", "rr5"):
        out[f"block-{scheme}"] = (BLOCK, scheme, 2, 6, True)
    for scheme in ("fixed", "cica", "mpr"):
        out[f"counter-ar1-{scheme}"] = (COUNTER, scheme, 2, 5, False)
    out["counter-block-rr5"] = (COUNTER_BLOCK, "rr5", 2, 6, True)
    return out


def run_case(name: str):
    overrides, scheme, episodes, seed, traced = cases()[name]
    return engine.simulate(small(*overrides), scheme, episodes=episodes, seed=seed,
                           trace=traced)


def record(res, name: str) -> dict[str, np.ndarray]:
    """The arrays of one case kept in the golden file, keyed ``<case>/<field>``."""
    out = {f"{name}/{f}": np.asarray(getattr(res, f)) for f in ACCUMULATORS}
    out[f"{name}/p99"] = np.asarray(res.summary()["p99_mean_lqr"])
    if res.trace is not None:
        for f in TRACED:
            out[f"{name}/trace.{f}"] = getattr(res.trace, f)[:, ::TRACE_EVERY]
    return out


RTOL = 1e-9
"""How far a float field of a golden run may be from the committed one, relative to the field's
largest magnitude (docs/reproducibility.md). Measured with ``python -m tools.nudge_goldens``:
another BLAS kernel (OpenBLAS Haswell or Sandybridge against the SkylakeX kernel that recorded
the file) moves the LQR gain by about 5e-12 relative (the DARE solve) and the fields by at
most 9.3e-12 of their magnitude; nudging the gain, the channel gains or the initial states by
1e-11 moves them by at most 3.8e-11 (block fading with a trace is the most sensitive case).
1e-9 leaves a margin of 26x over the worst nudge and 100x over the measured kernels, while a
relative 1e-7 change of the gain or the initial states moves every case past it by 100x.
Integer fields (counts, histograms) never moved in these experiments and are compared
exactly."""


def gap(got: dict[str, np.ndarray], want: dict[str, np.ndarray]) -> tuple[float, int, str]:
    """How far ``got`` is from ``want``: (the largest ``|got - want|`` of a float field relative to
    that field's largest finite magnitude, the count of integer entries that differ, the key
    of the float field where the largest gap is). A gap of ``inf`` means a float field's
    pattern of non-finite entries changed (a plant that fell in one run and not the other).

    Relative to the field, not to each entry: a trace that crosses zero has entries whose own
    relative error is meaningless (a force of 1e-6 N off by 1e-16 N)."""
    worst, where, changed = 0.0, "", 0
    for key, w in want.items():
        g = np.asarray(got[key])
        if w.dtype.kind in "iu":
            changed += int(np.count_nonzero(g != w))
            continue
        finite = np.isfinite(w)
        same_pattern = np.array_equal(finite, np.isfinite(g))
        if not same_pattern or not np.array_equal(g[~finite], w[~finite], equal_nan=True):
            return float("inf"), changed, key
        if not finite.any():
            continue
        scale = float(np.abs(w[finite]).max())
        diff = float(np.abs(g[finite] - w[finite]).max())
        rel = diff / scale if scale > 0 else (0.0 if diff == 0 else float("inf"))
        if rel > worst:
            worst, where = rel, key
    return worst, changed, where


def write() -> None:
    arrays: dict[str, np.ndarray] = {}
    for name in cases():
        arrays.update(record(run_case(name), name))
    np.savez_compressed(GOLDEN, **arrays)
