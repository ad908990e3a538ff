"""cosim.limits.batch_bytes on moving subnetworks: the per-episode shadowing map and the fading
state counted, held against the resident memory of real moving runs, and a batch that would not
fit refused in one line."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from cosim.cli import main
from cosim.limits import MAX_BATCH_BYTES, batch_bytes, fading_bytes
from cosim.scenario import load_scenario
from cosim.shadow_map import grid_shape
from tests.conftest import N30, ROOT

RD = ["deployment.mobility.model=random_direction", "deployment.mobility.speed_mps=3"]


def hall(n: int, medium: str, *extra: str) -> list[str]:
    """Overrides of the paper's scenario: n moving subnetworks at its density (30 in 20 x 20 m)."""
    side = 20.0 * (n / 30) ** 0.5
    return [f"deployment.subnetworks={n}", f"deployment.area_m=[{side}, {side}]",
            "deployment.placement_attempts=1000000", f"radio.interference.medium={medium}",
            *RD, *extra]


# a clean process per run: the kernels loaded by a small run first (the same overrides at
# N = 40), then the peak resident memory (VmHWM, reset through /proc/self/clear_refs) above
# the resident memory before the batch
PROBE = r"""
import json, sys
from cosim import load_scenario, simulate

def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1]) * 1024

overrides, episodes = json.loads(sys.argv[1])
small = overrides + ["deployment.subnetworks=40", "deployment.area_m=[23.1, 23.1]",
                     "radio.interference.neighbours=8"]
simulate(load_scenario(sys.argv[2], overrides=small), "fixed", episodes=1, seed=1)
sc = load_scenario(sys.argv[2], overrides=overrides)
base = status("VmRSS")
with open("/proc/self/clear_refs", "w") as f:
    f.write("5")
simulate(sc, "fixed", episodes=episodes, seed=1, batch_size=episodes, jobs=1)
print(status("VmHWM") - base)
"""


def peak_bytes(overrides: list[str], episodes: int) -> int:
    """The measured peak of one batch (PROBE in a process of its own)."""
    r = subprocess.run([sys.executable, "-c", PROBE, json.dumps([overrides, episodes]),
                        str(N30)], capture_output=True, text=True, timeout=300, cwd=ROOT,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 0, r.stderr
    return int(r.stdout.splitlines()[-1])


@pytest.mark.skipif(not os.access("/proc/self/clear_refs", os.W_OK),
                    reason="needs Linux's /proc/self/clear_refs to reset the peak memory")
def test_the_estimate_of_a_moving_batch_holds_its_measured_resident_memory():
    """N = 1,000 moving at 3 m/s on the sparse medium (k = 128), 6 episodes of 12 steps
    (AR(1) fading, one update of the positions and its refresh of the lists), whose maps
    (1,156 x 1,156 nodes, 10.7 MB each) are most of the batch: the estimate is at least the
    measured peak above the process's memory before the batch and at most 1.5x it (measured
    221 MB against 260 MB estimated, 1.18x; the dense medium's N = 300, 8 episodes of 30
    steps: 1.59x, part of its N x N arrays never touched); without the maps it would be
    below the measured peak."""
    overrides, episodes = hall(1000, "sparse", "horizon_steps=12"), 6
    peak = peak_bytes(overrides, episodes)
    sc = load_scenario(N30, overrides=overrides)
    estimate = batch_bytes(sc, episodes)
    nx, ny = grid_shape(sc.deployment.area_m, sc.channel.shadowing_grid_m)
    assert (nx, ny) == (1156, 1156)
    assert peak <= estimate <= 1.5 * peak, (peak / 1e6, estimate / 1e6)
    assert estimate - episodes * 8 * nx * ny < peak, (peak / 1e6, estimate / 1e6)


def test_the_per_link_terms_are_what_the_channel_allocates():
    """Per link and sub-band: AR(1) with counter draws one [2, E, L] state (16 bytes) and two
    gain buffers (16); the numpy stream two h arrays, the buffers and 16 complex innovations,
    stacked once (2 x 16 x 16); block fading |h|^2 and its gain (16 + 8); a static channel
    nothing, moving a copy per update (8). The per-episode map of a moving hall at N = 1,000:
    8 x 1,156^2 bytes."""
    def sc(*extra: str):
        return load_scenario(N30, overrides=list(extra))

    ar1 = ("channel.fading_model=ar1", "channel.doppler_hz=10")
    assert fading_bytes(sc(*ar1)) == 32
    assert fading_bytes(sc(*ar1, "radio.subbands=3")) == 96
    assert fading_bytes(sc(*ar1, "channel.fading_generator=stream")) == 32 + 2 * 16 * 16
    assert fading_bytes(sc(*ar1, "channel.fading_generator=box_muller")) == 32  # as counter
    assert fading_bytes(sc("channel.fading_model=block", "channel.fading_coherence_ms=5")) == 24
    assert fading_bytes(sc()) == 0
    assert fading_bytes(sc(*RD)) == 32  # moving: the static Rayleigh channel fades as AR(1)
    assert fading_bytes(sc(*RD, "channel.fading=none")) == 8
    moving = load_scenario(N30, overrides=hall(1000, "sparse"))
    still = load_scenario(N30, overrides=hall(1000, "sparse")[:-2])
    slope = batch_bytes(moving, 2) - batch_bytes(moving, 1)
    # per episode: the map, and per link 8 x 3 gains + 8 index + 32 AR(1) + 8 + 16 moving
    assert slope == 8 * 1156 * 1156 + 1000 * (129 * (24 + 8 + 32 + 24) + 1500)
    assert batch_bytes(still, 2) - batch_bytes(still, 1) == 1000 * (129 * 32 + 1500)


def test_a_moving_batch_that_would_not_fit_is_refused_in_one_line(capsys, tmp_path):
    """N = 10,000 moving on the sparse medium: 235 MB an episode, 107 MB of it the map (3,653^2
    nodes), so a batch of 100 needs about 24.3 GB, beyond the 4 GB limit (13 episodes at once);
    the maps alone would be 10.7 GB."""
    overrides = hall(10_000, "sparse", "horizon_steps=100")
    flags = [x for o in overrides for x in ("--set", o)]
    out = tmp_path / "run"
    assert main(["run", str(N30), *flags, "--episodes", "100", "--batch", "100",
                 "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["cosim: error: --batch: 100: a batch of 100 episodes at N = 10000 needs "
                   "about 24.3 GB, beyond cosim's limit of 4 GB (at most 13 episodes at once)"]
    assert not out.exists()
    sc = load_scenario(N30, overrides=overrides)
    nx, ny = grid_shape(sc.deployment.area_m, sc.channel.shadowing_grid_m)
    assert (nx, ny) == (3653, 3653)
    per_episode = (batch_bytes(sc, 100) - batch_bytes(sc, 0)) / 100
    assert per_episode == pytest.approx(235.3e6, rel=0.001)
    assert 8 * nx * ny == pytest.approx(106.8e6, rel=0.001)
    assert 100 * 8 * nx * ny > MAX_BATCH_BYTES  # the maps alone do not fit
