import math

import numpy as np
import pytest

from cosim.medium import RadioMedium
from cosim.schemes import SlotView, cica_power, make_scheme
from cosim.schemes.round_robin import owner


def view(t=0, j=0, nonempty=None, eta=None, n=4):
    nonempty = np.ones((1, n), bool) if nonempty is None else nonempty
    eta = np.zeros((1, n)) if eta is None else eta
    med = RadioMedium(np.ones((1, n, n)), 1e-9, 1.0)
    return SlotView(t, j, nonempty, eta, eta * 0, med, 1.0)


def test_cica_formula():
    # p = Pmax / (1 + exp(-k (eta - eta0)))
    assert cica_power(56.0, 0.12, 56.0, 1.0) == pytest.approx(0.5)
    assert cica_power(0.0, 0.12, 56.0, 1.0) == pytest.approx(1 / (1 + math.exp(0.12 * 56)))
    assert cica_power(0.0, 0.12, 56.0, 1.0) == pytest.approx(0.00120508, rel=1e-5)  # Fig. 2
    assert cica_power(1e9, 0.12, 56.0, 1.0) == 1.0


@pytest.mark.parametrize("eta, want_mw", [
    (0.0, 0.00120508423378),      # Fig. 2: about -29.2 dBm at zero cost
    (20.0, 0.0131253183371),
    (40.0, 0.127861566319),
    (56.0, 0.5),              # the midpoint: Pmax / 2
    (70.0, 0.842904531115),
    (100.0, 0.994933370667),
])
def test_cica_curve_at_several_points(eta, want_mw):
    """Pmax / (1 + exp(-0.12 (eta - 56))) at Pmax = 1 mW, the values worked out by hand."""
    assert cica_power(np.array([eta]), 0.12, 56.0, 1.0)[0] == pytest.approx(want_mw, rel=1e-8)
    assert cica_power(np.array([eta]), 0.12, 56.0, 0.5)[0] == pytest.approx(want_mw / 2,
                                                                          rel=1e-8)


def test_cica_allocates_by_cost_only_to_busy_sensors():
    s = make_scheme("cica", "cica", {"k": 0.12, "eta0": 56.0, "cost_source": "plant"})
    a = s.allocate(view(eta=np.array([[0.0, 56.0, 100.0, 56.0]]),
                        nonempty=np.array([[True, True, True, False]])))
    assert a.power_mw[0, 1] == pytest.approx(0.5)
    assert a.active.tolist() == [[True, True, True, False]]


def test_round_robin_owner_sequence():
    # I = 5, N = 7: sub-slot j of TTI t belongs to (5 t + j) mod 7
    seq = [owner(t, j, 5, 7) for t in range(3) for j in range(5)]
    assert seq == [0, 1, 2, 3, 4, 5, 6, 0, 1, 2, 3, 4, 5, 6, 0]


def test_round_robin_idle_subslot_when_owner_is_empty():
    s = make_scheme("rr5", "round_robin", {"subslots": 5})
    a = s.allocate(view(t=0, j=2, nonempty=np.array([[True, True, False, True]])))
    assert not a.active.any()
    a = s.allocate(view(t=0, j=3))
    assert a.active.tolist() == [[False, False, False, True]] and a.power_mw[0, 3] == 1.0


def test_fixed_and_no_interference():
    a = make_scheme("fixed", "fixed", {"power_mw": 1.0}).allocate(view())
    assert np.all(a.power_mw == 1.0) and not a.isolated
    a = make_scheme("ni", "no_interference", {}).allocate(view())
    assert a.isolated and np.all(a.power_mw == 1.0)
