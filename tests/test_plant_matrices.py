"""The plant's matrices and gains against python-control, the library they replicate.

cosim.plant makes python-control's scipy calls itself (its start-up costs every command
about 1.1 s, docs/model.md#plant-numbers); these tests hold the two to the same bits, on
every committed scenario and on random systems, and to the gains the docs print."""

import glob

import control
import numpy as np
import pytest

from cosim.plant import build_plant, dlqr, lqr, zoh
from cosim.scenario import load_scenario
from tests.conftest import N30, ROOT

TS = 1e-3  # the 1 ms plant step


def _random_system(rng: np.random.Generator):
    """A random 4-state, 1-input plant with Q = M M' + I/10 and R in [0.05, 2]."""
    ac = rng.uniform(-5.0, 5.0, (4, 4))
    bc = rng.uniform(-3.0, 3.0, (4, 1))
    m = rng.uniform(-2.0, 2.0, (4, 4))
    return ac, bc, m @ m.T + 0.1 * np.eye(4), np.array([[rng.uniform(0.05, 2.0)]])


@pytest.mark.parametrize("path", sorted(glob.glob(str(ROOT / "scenarios" / "*.yaml"))))
def test_zoh_and_gains_are_python_controls_bit_for_bit(path):
    cfg = load_scenario(path).plant
    ac, bc = np.array(cfg.A_c, dtype=float), np.array(cfg.B_c, dtype=float)
    q, r = np.array(cfg.Q, dtype=float), np.array(cfg.R, dtype=float)
    n, m = bc.shape
    sysd = control.c2d(control.ss(ac, bc, np.eye(n), np.zeros((n, m))), TS, method="zoh")
    a, b = zoh(ac, bc, TS)
    assert np.array_equal(a, sysd.A) and np.array_equal(b, sysd.B)
    assert np.array_equal(dlqr(a, b, q, r), control.dlqr(sysd.A, sysd.B, q, r)[0])
    euler_a, euler_b = np.eye(n) + ac * TS, bc * TS
    assert np.array_equal(dlqr(euler_a, euler_b, q, r),
                          control.dlqr(euler_a, euler_b, q, r)[0])
    assert np.array_equal(lqr(ac, bc, q, r), control.lqr(ac, bc, q, r)[0])


def test_random_systems_agree_with_python_control():
    rng = np.random.default_rng(20261215)
    solved = 0
    for _ in range(40):
        ac, bc, q, r = _random_system(rng)
        a, b = zoh(ac, bc, TS)
        sysd = control.c2d(control.ss(ac, bc, np.eye(4), np.zeros((4, 1))), TS)
        assert np.array_equal(a, sysd.A) and np.array_equal(b, sysd.B)
        try:
            theirs = control.dlqr(a, b, q, r)[0]
        except Exception:  # noqa: BLE001 - not stabilisable: ours must fail too
            with pytest.raises(Exception):  # noqa: B017
                dlqr(a, b, q, r)
            continue
        assert np.array_equal(dlqr(a, b, q, r), theirs)
        assert np.array_equal(lqr(ac, bc, q, r), control.lqr(ac, bc, q, r)[0])
        solved += 1
    assert solved >= 30  # almost every random (A, B) is controllable


def test_the_gains_solve_their_riccati_equations():
    """Independent of python-control: K from the Riccati solution, by the formulas."""
    plant = load_scenario(N30).plant
    ac, bc = np.array(plant.A_c, dtype=float), np.array(plant.B_c, dtype=float)
    q, r = np.array(plant.Q, dtype=float), np.array(plant.R, dtype=float)
    a, b = np.eye(4) + ac * TS, bc * TS
    k = dlqr(a, b, q, r)
    # policy evaluation: the closed loop's cost matrix X = Q + K'RK + (A - BK)' X (A - BK),
    # solved as a linear system in vec(X); K is optimal iff it is its own improvement
    acl = a - b @ k
    x = np.linalg.solve(np.eye(16) - np.kron(acl.T, acl.T),
                        (q + k.T @ r @ k).reshape(-1)).reshape(4, 4)
    assert np.allclose(np.linalg.solve(b.T @ x @ b + r, b.T @ x @ a), k, rtol=1e-7, atol=0)
    assert np.abs(np.linalg.eigvals(acl)).max() < 1
    # the printed gains of docs/model.md#lqr-gain
    assert np.allclose(k[0], [-2.377, -9.474, -74.36, -25.01], atol=6e-3)
    assert np.allclose(lqr(ac, bc, q, r)[0], [-3.162, -12.595, -96.78, -33.17], atol=6e-3)
    # and the engine's model uses them: K of dlqr on the Euler model
    model = build_plant(plant)
    assert np.array_equal(model.K, k) and np.array_equal(model.A, a)
