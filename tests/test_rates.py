"""`cosim rates`: the fully loaded snapshot behind the MPR-vs-fixed comparison."""

import numpy as np
import pytest

from cosim.cli import main
from cosim.episodes import draw_setup
from cosim.full_load import full_load_rates
from cosim.radio import noise_power_mw
from tests.conftest import N30, small


def test_no_interference_rates_are_the_noise_limited_shannon_rates():
    sc = small()
    r = full_load_rates(sc, "no_interference", episodes=3, seed=5)
    g = np.diagonal(draw_setup(sc, 5, range(3)).gain, axis1=1, axis2=2)
    np.testing.assert_allclose(r, 3e6 * np.log2(1 + g * 1.0 / noise_power_mw(3e6, 10, 290)))


def test_mpr_never_loses_the_product_of_rates_to_fixed_power():
    sc = small("deployment.subnetworks=8")
    fixed = full_load_rates(sc, "fixed", episodes=10, seed=2)
    mpr = full_load_rates(sc, "mpr", episodes=10, seed=2)
    # fixed power (all at Pmax = 1 mW) is feasible for MPR, so per deployment sum log R >=
    assert np.all(np.log(mpr).sum(axis=1) >= np.log(fixed).sum(axis=1) - 1e-9)
    assert np.log(mpr).sum() > np.log(fixed).sum()


def test_rates_cli(capsys):
    assert main(["rates", str(N30), "--episodes", "2", "--schemes", "fixed,mpr",
                 "--set", "deployment.subnetworks=5"]) == 0
    out = capsys.readouterr().out
    assert "geo mean" in out and "mpr" in out
    assert main(["rates", str(N30), "--schemes", "nope"]) == 2


def _hand_rates(sc, seed: int, episodes: int, power_mw: float) -> np.ndarray:
    """Every sensor at ``power_mw``: B log2(1 + p g_nn / (sum_{m != n} p g_mn + kTBF))."""
    g = draw_setup(sc, seed, range(episodes)).gain
    noise = 1.380649e-23 * 290 * 3e6 * 10.0 * 1e3  # k T B F in mW (F = 10 dB)
    out = np.zeros((episodes, g.shape[1]))
    for e in range(episodes):
        for n in range(g.shape[1]):
            interference = sum(power_mw * g[e, m, n] for m in range(g.shape[1]) if m != n)
            out[e, n] = 3e6 * np.log2(1 + power_mw * g[e, n, n] / (interference + noise))
    return out


def _table(out: str) -> dict[str, list[float]]:
    rows = {}
    for line in out.splitlines()[2:]:
        name, *vals = line.split()
        rows[name] = [float(v) for v in vals]
    return rows


def test_rates_table_values_are_the_hand_computed_ones(capsys):
    """The printed mean, median, 5th percentile and geometric mean (Mbit/s) of fixed power
    equal those of the rates computed by hand from the gains (eq. (4))."""
    assert main(["rates", str(N30), "--episodes", "3", "--schemes", "fixed", "--seed", "4",
                 "--set", "deployment.subnetworks=6"]) == 0
    row = _table(capsys.readouterr().out)["fixed"]
    r = _hand_rates(small(), 4, 3, 1.0).ravel() / 1e6
    want = [r.mean(), np.median(r), np.percentile(r, 5), np.exp(np.log(r).mean())]
    np.testing.assert_allclose(row, want, atol=5e-4)  # printed with 3 decimals


def test_rates_eta_sets_the_cica_power(capsys):
    """--eta is the cost CICA sees: at eta = eta0 every sensor sends Pmax / 2, so CICA's
    rates are fixed power's at 0.5 mW; at eta = 0 they are lower (a far weaker signal
    against the same noise)."""
    args = ["rates", str(N30), "--episodes", "2", "--schemes", "cica,fixed", "--seed", "4",
            "--set", "deployment.subnetworks=6", "--set", "schemes.fixed.power_mw=0.5"]
    assert main([*args, "--eta", "56"]) == 0
    at_mid = _table(capsys.readouterr().out)
    assert at_mid["cica"] == at_mid["fixed"]
    r = _hand_rates(small(), 4, 2, 0.5).ravel() / 1e6
    assert at_mid["cica"][0] == pytest.approx(r.mean(), abs=5e-4)
    assert main([*args, "--eta", "0"]) == 0
    at_zero = _table(capsys.readouterr().out)
    assert at_zero["fixed"] == at_mid["fixed"] and at_zero["cica"][0] < at_mid["cica"][0]
    sc = small()
    low = full_load_rates(sc, "cica", episodes=2, seed=4, eta=0.0)
    p0 = 1.0 / (1.0 + np.exp(0.12 * 56))  # Pmax expit(k (0 - eta0)), the scenario's k, eta0
    np.testing.assert_allclose(low, _hand_rates(sc, 4, 2, p0), rtol=1e-9)
