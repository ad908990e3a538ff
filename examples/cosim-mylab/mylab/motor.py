"""A DC motor with friction as a cosim plant: the speed omega (rad/s) and the armature current
i (A) driven by the voltage V, with viscous and Coulomb friction,

    J omega' = K i - b omega - c sign(omega),    L i' = V - R i - K omega

(the DC motor of the University of Michigan's Control Tutorials for MATLAB and Simulink, "DC
Motor Speed: System Modeling", with its J = 0.01 kg m^2, b = 0.1 N m s, K = 0.01 N m/A = V s,
R = 1 Ohm, L = 0.5 H; the Coulomb term c added here), stepped by forward Euler over the 1 ms
plant step. The gain is the LQR gain of the linearisation without the Coulomb term. Two
versions of the same step: numpy (``DcMotor``) and numba-compiled (``DcMotorCompiled``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from cosim.plant_plugin import PlantDynamics

PARAMETERS = {"inertia": 0.01, "viscous": 0.1, "coulomb": 0.01, "motor_constant": 0.01,
              "resistance": 1.0, "inductance": 0.5, "step_s": 1e-3}


def _linearise(p: np.ndarray) -> tuple[list[list[float]], list[list[float]]]:
    j, b, _, k, r, ell, _ = p
    return [[-b / j, k / j], [-k / ell, -r / ell]], [[0.0], [1.0 / ell]]


def motor_step(x: np.ndarray, u: np.ndarray, p: np.ndarray) -> np.ndarray:
    """One Euler step of the whole batch: x [E, N, 2], u [E, N, 1]."""
    j, b, c, k, r, ell, ts = p
    omega, current, volts = x[..., 0], x[..., 1], u[..., 0]
    out = np.empty_like(x)
    out[..., 0] = omega + ts * (k * current - b * omega - c * np.sign(omega)) / j
    out[..., 1] = current + ts * (volts - r * current - k * omega) / ell
    return out


@njit(cache=True)
def motor_step_compiled(x, u, p):
    """motor_step, compiled, plant by plant."""
    j, b, c, k, r, ell, ts = p[0], p[1], p[2], p[3], p[4], p[5], p[6]
    out = np.empty(x.shape)
    for e in range(x.shape[0]):
        for n in range(x.shape[1]):
            omega, current = x[e, n, 0], x[e, n, 1]
            out[e, n, 0] = omega + ts * (k * current - b * omega - c * np.sign(omega)) / j
            out[e, n, 1] = current + ts * (u[e, n, 0] - r * current - k * omega) / ell
    return out


class DcMotor(PlantDynamics):
    """The DC motor, numpy step."""

    states = ("omega", "current")
    inputs = 1
    parameters = PARAMETERS
    step = staticmethod(motor_step)

    @classmethod
    def linearise(cls, params):
        return _linearise(params)


class DcMotorCompiled(DcMotor):
    """The DC motor, numba step."""

    compiled = True
    step = motor_step_compiled
