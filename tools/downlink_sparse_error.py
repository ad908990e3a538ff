"""The per-command SINR error of the downlink on the sparse medium against the dense one, by k.

N = 300 at the paper's density (30 in 20 x 20 m), four deployments of seed 11 with static
Rayleigh fading, every access point sending with probability 1/2 at 1 mW (six TTIs): the
error in dB of each command's SINR from the sparse kernel
([`cosim.kernels.downlink.downlink_sparse`][cosim.kernels.downlink.downlink_sparse]) against the
dense kernel on the same gains, for the transposed uplink lists (the actuators at their
sensors: AP m heard at actuator n iff sensor n is in m's list, the uplink's dropped links by
transmitter as the background) and, for comparison, each actuator's own k strongest (the rule
of the placed actuators' lists, cosim/neighbours.py ``lists_of_rows``), with and without the
background. ``--hall``: the whole engine at N = 1,000 (one episode of 50 ms, seed 3, fixed
power, the downlink over the air) on the same gains for both media (no shadowing, threshold
LOS, no fading, so the cell list's draws are the dense channel's): the downlink's loss share and
mean SINR on the dense medium, the sparse medium's full pass and its cell list, at the sensors
and placed. docs/model.md#sparse-interference quotes its output. Usage::

    python tools/downlink_sparse_error.py            # k = 16, 32, 64, 128
    python tools/downlink_sparse_error.py 32 128
    python tools/downlink_sparse_error.py --hall
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def one_tti(kernel, arg, sends: np.ndarray, noise_mw: float) -> np.ndarray:
    """The commands' SINR of one downlink TTI of ``kernel`` (1 mW each, one band, Shannon)."""
    from cosim.kernels import layout

    e, n = sends.shape
    plant_i = np.zeros((layout.PLANT_I_ROWS, e, n), dtype=np.int64)
    plant_i[layout.GOT] = sends
    dl = np.zeros((2, e, n))
    meter = np.zeros((e, layout.METER_F_COLS))
    link = (np.array([noise_mw, 3e6, 1e-4, 256.0]), False, np.zeros((e, 4), dtype=np.uint64))
    kernel(plant_i, dl, meter, arg, np.ones((e, n)), np.ones((e, n), dtype=np.int64), False,
           link, 0)
    return dl[0]


def hall() -> int:
    """The ``--hall`` runs (module docstring)."""
    import cosim.neighbours as nbm
    from cosim import load_scenario, simulate

    n = 1000
    side = 20.0 * (n / 30) ** 0.5
    print("actuators  medium             loss share  mean downlink SINR dB")
    for placed in (False, True):
        for medium, full in (("dense", False), ("sparse", True), ("sparse", False)):
            sc = load_scenario(ROOT / "scenarios" / "n30.yaml", overrides=[
                f"deployment.subnetworks={n}", f"deployment.area_m=[{side}, {side}]",
                "deployment.placement_attempts=1000000", f"radio.interference.medium={medium}",
                "horizon_steps=50", "radio.downlink=over_the_air", "channel.fading=none",
                "channel.shadowing_std_db_los=0", "channel.shadowing_std_db_nlos=0",
                "channel.los_mode=threshold",
                *(["deployment.actuator_distance_m=[0.5,1.5]"] if placed else [])])
            exact_max = nbm.EXACT_MAX
            nbm.EXACT_MAX = 5000 if full else exact_max
            try:
                s = simulate(sc, "fixed", episodes=1, seed=3).summary()
            finally:
                nbm.EXACT_MAX = exact_max
            label = medium + (" (full pass)" if full else " (cell list)" if medium == "sparse"
                              else "")
            print(f"{'placed' if placed else 'at sensor':<10} {label:<18} "
                  f"{s['downlink_error_share']:10.4f}  {s['mean_downlink_sinr_db']:21.3f}")
    return 0


def main(argv: list[str]) -> int:
    from cosim import load_scenario
    from cosim.episodes import draw_setup
    from cosim.kernels import downlink, downlink_sparse
    from cosim.neighbours import from_dense, lists_of_rows
    from cosim.radio import noise_power_mw

    ks = [int(a) for a in argv] or [16, 32, 64, 128]
    n, episodes = 300, 4
    side = 20.0 * (n / 30) ** 0.5
    sc = load_scenario(ROOT / "scenarios" / "n30.yaml", overrides=[
        f"deployment.subnetworks={n}", f"deployment.area_m=[{side}, {side}]",
        "deployment.placement_attempts=1000000"])
    noise = noise_power_mw(sc.radio.subband_hz, sc.radio.noise_figure_db, sc.radio.temperature_k)
    setup = draw_setup(sc, 11, range(episodes))
    print("k    lists       background  mean error dB  p99 |error| dB")
    for keep in ks:
        for mode in ("transposed", "own k"):
            gains, index, dropped = [], [], []
            for e in range(episodes):
                if mode == "transposed":
                    nb = from_dense(setup.large_scale[e], keep, 0.0)
                    rows = np.arange(n)[:, None]
                    gains.append(np.where(nb.index >= 0,
                                          setup.gain[e][np.maximum(nb.index, 0), rows], 0.0))
                    assert nb.out is not None
                    dropped.append(nb.out)
                else:
                    nb, g = lists_of_rows(setup.large_scale[e], setup.gain[e], keep, 0.0)
                    gains.append(g)
                    dropped.append(nb.dropped)
                index.append(nb.index)
            g_a, i_a, d_a = np.stack(gains), np.stack(index), np.stack(dropped)
            for background in (True, False):
                rng = np.random.default_rng(0)
                errors = []
                for _ in range(6):
                    sends = rng.random((episodes, n)) < 0.5
                    a = one_tti(downlink, setup.gain[..., None], sends, noise)
                    b = one_tti(downlink_sparse, (g_a[..., None], i_a,
                                                  d_a if background else 0.0 * d_a,
                                                  mode == "transposed"), sends, noise)
                    errors.append(10 * np.log10(b[sends]) - 10 * np.log10(a[sends]))
                err = np.concatenate(errors)
                print(f"{keep:<4} {mode:<11} {'yes' if background else 'no':<11} "
                      f"{err.mean():+13.3f}  {np.percentile(np.abs(err), 99):14.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(hall() if "--hall" in sys.argv else main(sys.argv[1:]))
