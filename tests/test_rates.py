"""`cosim rates`: the fully loaded snapshot behind the MPR-vs-fixed comparison."""

import numpy as np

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
