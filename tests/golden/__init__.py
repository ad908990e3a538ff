"""Golden outputs of the engine: the accumulators and traces of a fixed set of small runs,
recorded from the engine as it was when the previous numpy engine (v1) and the compiled one
(v2) agreed on them to 1e-12 (they were the same numbers; v1 then left the package).

Every committed result was computed by an engine that reproduces these numbers, so a change
that moves any of them moves the results too. Regenerate (only for a deliberate model
change, and say why in the commit) with ``python -m tests.golden``.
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
# the counter-based generator (issue 17), recorded when it was written (not from v1)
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


def write() -> None:
    arrays: dict[str, np.ndarray] = {}
    for name in cases():
        arrays.update(record(run_case(name), name))
    np.savez_compressed(GOLDEN, **arrays)
