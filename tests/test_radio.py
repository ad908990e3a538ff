import numpy as np
import pytest

from cosim.medium import RadioMedium
from cosim.radio import mw_to_dbm, noise_power_mw, shannon_rate


def test_noise_power_is_minus_99_2_dbm():
    # k T B 10^(NF/10) = 1.380649e-23 * 290 * 3e6 * 10 W
    assert float(mw_to_dbm(noise_power_mw(3e6, 10, 290))) == pytest.approx(-99.2, abs=0.05)


def test_shannon_rate():
    assert shannon_rate(np.array(1.0), 3e6) == pytest.approx(3e6)
    assert shannon_rate(np.array(3.0), 3e6) == pytest.approx(6e6)
    assert shannon_rate(np.array(0.0), 3e6) == 0.0


def test_medium_sinr_by_hand():
    # two links; g[m, n] from sensor m to AP n
    g = np.array([[[1e-6, 1e-8], [2e-8, 4e-6]]])
    med = RadioMedium(g, noise_mw=1e-9, bandwidth_hz=1.0)
    p = np.array([[1.0, 0.5]])
    both = med.sinr(p, np.array([[True, True]]))
    assert both[0, 0] == pytest.approx(1e-6 / (0.5 * 2e-8 + 1e-9))
    assert both[0, 1] == pytest.approx(0.5 * 4e-6 / (1.0 * 1e-8 + 1e-9))
    one = med.sinr(p, np.array([[True, False]]))
    assert one[0, 0] == pytest.approx(1e-6 / 1e-9) and one[0, 1] == 0.0
    iso = med.sinr(p, np.array([[True, True]]), isolated=True)
    assert iso[0, 1] == pytest.approx(0.5 * 4e-6 / 1e-9)
