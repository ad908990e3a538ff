"""The plant: its discrete model, LQR gain and cost (the per-ms update itself is compiled:
[`cosim.kernels.plant`][cosim.kernels.plant]). Any linear plant of n states and m inputs; by default
the paper's cart-pole.

The paper prints A, B of eq. (13) without the sampling step (docs/model.md#plant-matrices);
they are the linearised cart-pole A_c, B_c, discretised with Ts = 1 ms either by forward
Euler (A = I + A_c Ts, B = B_c Ts; the default) or exactly by zero-order hold
([`zoh`][cosim.plant.zoh]). The gain K of u = -K x is the discrete LQR gain of that model
([`dlqr`][cosim.plant.dlqr]; default) or the continuous one of (A_c, B_c)
([`lqr`][cosim.plant.lqr]), docs/model.md#lqr-gain.

[`zoh`][cosim.plant.zoh], [`dlqr`][cosim.plant.dlqr] and [`lqr`][cosim.plant.lqr] make the scipy
calls that python-control 0.10's ``c2d``, ``dlqr`` and ``lqr`` make (without slycot), in the same
order, so their numbers are python-control's bit for bit (``tests/test_plant_matrices.py`` compares
them); importing python-control itself (with scipy.signal and matplotlib) costs every command about
1.1 s.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike

from cosim.timing import TTI_MS

Plant = Any  # cosim.scenario.Plant (not imported: the scenario validates with this module)


@dataclass(frozen=True)
class PlantModel:
    """Discrete model x(t+1) = A x(t) + B u(t) + w(t) of n states and m inputs, cost
    eta = x'Qx + u'Ru, gain u = -K x (clipped to ``force_bound``), states clipped to
    ``state_bound`` (+inf: unbounded), state ``wrap`` wrapped into [-pi, pi) (-1: none) and
    the failure tests |x_i| > threshold of ``failure`` (state index, threshold)."""

    A: np.ndarray  # [n, n]
    B: np.ndarray  # [n, m]
    Q: np.ndarray  # [n, n]
    R: np.ndarray  # [m, m]
    K: np.ndarray  # [m, n]
    state_bound: np.ndarray  # [n]
    force_bound: np.ndarray  # [m]
    wrap: int = -1
    states: tuple[str, ...] = ()
    failure: tuple[tuple[int, float], ...] = ()
    cartpole: tuple[float, ...] | None = None  # nonlinear: (m_c, m_p, l, g, tau)

    @property
    def n_states(self) -> int:
        return int(self.A.shape[0])

    @property
    def n_inputs(self) -> int:
        return int(self.B.shape[1])


def zoh(ac: ArrayLike, bc: ArrayLike, ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation of dx/dt = A_c x + B_c u over a step ``ts``:

        expm([[A_c, B_c], [0, 0]] ts) = [[A, B], [0, I]],

    the block exponential of scipy.signal's ``cont2discrete(method="zoh")``, which
    python-control's ``c2d`` calls (control/statesp.py, ``StateSpace.sample``)."""
    ac, bc = np.array(ac, ndmin=2, dtype=float), np.array(bc, ndmin=2, dtype=float)
    n, m = bc.shape
    em = np.vstack((np.hstack((ac, bc)), np.zeros((m, n + m))))
    ms = sla.expm(ts * em)[:n, :]
    return np.array(ms[:, :n]), np.array(ms[:, n:])  # contiguous, as python-control stores them


def dlqr(a: ArrayLike, b: ArrayLike, q: ArrayLike, r: ArrayLike) -> np.ndarray:
    """Discrete LQR gain K [m, n] of x(t+1) = A x + B u minimising sum x'Qx + u'Ru:

        K = (B'XB + R)^-1 B'XA,   X = A'XA - A'XB (B'XB + R)^-1 B'XA + Q,

    X the stabilising solution of the discrete Riccati equation. python-control's
    ``dlqr`` (control/statefbk.py) with scipy's ``solve_discrete_are`` and a zero cross
    weight (control/mateqn.py, ``dare``)."""
    a, b = np.array(a, ndmin=2, dtype=float), np.array(b, ndmin=2, dtype=float)
    q, r = np.array(q, ndmin=2, dtype=float), np.array(r, ndmin=2, dtype=float)
    s = np.zeros((q.shape[0], r.shape[1]))  # the cross weight N = 0, passed as dlqr does
    x = sla.solve_discrete_are(a, b, q, r, e=None, s=s)
    return sla.solve(b.T @ x @ b + r, b.T @ x @ a + s.T)


def lqr(ac: ArrayLike, bc: ArrayLike, q: ArrayLike, r: ArrayLike) -> np.ndarray:
    """Continuous LQR gain K = R^-1 B_c'X, X the stabilising solution of
    A_c'X + X A_c - X B_c R^-1 B_c'X + Q = 0: python-control's ``lqr`` with scipy's
    ``solve_continuous_are`` (control/mateqn.py, ``care``)."""
    ac, bc = np.array(ac, ndmin=2, dtype=float), np.array(bc, ndmin=2, dtype=float)
    q, r = np.array(q, ndmin=2, dtype=float), np.array(r, ndmin=2, dtype=float)
    x = sla.solve_continuous_are(ac, bc, q, r)
    return np.linalg.solve(r, bc.T @ x)


def discretise(cfg: Plant) -> tuple[np.ndarray, np.ndarray]:
    """(A [n, n], B [n, m]) of the 1 ms plant step (docs/model.md#plant-matrices): the
    scenario's discrete A, B, or A_c, B_c by forward Euler or zero-order hold."""
    if not cfg.continuous:
        return np.array(cfg.A, dtype=float), np.array(cfg.B, dtype=float)
    ac, bc = np.array(cfg.A_c, dtype=float), np.array(cfg.B_c, dtype=float)
    ts = TTI_MS * 1e-3  # the plant step is the 1 ms TTI
    if cfg.discretisation == "euler":
        return np.eye(ac.shape[0]) + ac * ts, bc * ts
    return zoh(ac, bc, ts)


def lqr_gain(cfg: Plant, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """K [m, n] of u = -K x: discrete LQR (dlqr on A, B), continuous (lqr on A_c, B_c) or the
    scenario's own (``gain: given``)."""
    if cfg.gain == "given":
        return np.array(cfg.K, dtype=float)
    q, r = np.array(cfg.Q), np.array(cfg.R)
    if cfg.gain == "dlqr":
        k = dlqr(a, b, q, r)
    else:
        k = lqr(cfg.A_c, cfg.B_c, q, r)
    return np.asarray(k)


MAX_ENTRY = 1e6
"""Largest magnitude of an entry of A_c, B_c, Q or R: the cart-pole's are below 200, and
entries near the float range (1e300) overflow the Riccati solver."""

_TOL = 1e-9


def _finite_matrix(m: tuple[tuple[float, ...], ...]) -> bool:
    a = np.array(m, dtype=float)
    return bool(np.all(np.isfinite(a)) and np.all(np.abs(a) <= MAX_ENTRY))


def _stabilisable(a: np.ndarray, b: np.ndarray, discrete: bool) -> bool:
    """PBH test: every eigenvalue of ``a`` that is not stable (|l| >= 1 discrete, Re l >= 0
    continuous) is controllable: rank [a - l I, b] = n."""
    n = a.shape[0]
    for lam in np.linalg.eigvals(a):
        unstable = abs(lam) >= 1 - 1e-12 if discrete else lam.real >= -1e-12
        if unstable and np.linalg.matrix_rank(np.hstack([a - lam * np.eye(n), b]),
                                              tol=1e-9 * max(1.0, np.abs(a).max())) < n:
            return False
    return True


@lru_cache(maxsize=64)
def lqr_problem(cfg: Plant) -> tuple[str, str] | None:
    """Why the plant ``cfg`` has no LQR controller, as (key, message), or ``None``.

    Checked in order, each naming what fails: finite entries of A_c, B_c, Q, R (at most
    [`MAX_ENTRY`][cosim.plant.MAX_ENTRY] in magnitude); Q symmetric positive semi-definite; R
    symmetric positive definite; (A, B) stabilisable (of the model the gain is computed on: the
    discrete one for ``dlqr``, (A_c, B_c) for ``lqr``); and a gain that the Riccati solver finds,
    finite and stabilising. Called by ``cosim.scenario.Plant.validate``, so such a scenario is
    refused when it is read, in one line."""
    a_key, b_key = ("A_c", "B_c") if cfg.continuous else ("A", "B")
    keys = (a_key, b_key, "Q", "R") + (("K",) if cfg.gain == "given" else ())
    for key in keys:
        if not _finite_matrix(getattr(cfg, key)):
            return key, f"entries must be finite numbers of magnitude at most {MAX_ENTRY:g}"
    q, r = np.array(cfg.Q, dtype=float), np.array(cfg.R, dtype=float)
    if not np.allclose(q, q.T, rtol=0, atol=_TOL * max(1.0, np.abs(q).max())):
        return "Q", "must be symmetric (the LQR state weight)"
    if np.linalg.eigvalsh(q).min() < -_TOL * max(1.0, np.abs(q).max()):
        return "Q", "must be positive semi-definite (an eigenvalue is negative)"
    if not np.allclose(r, r.T) or np.linalg.eigvalsh(r).min() <= 0:
        return "R", "must be symmetric positive definite"
    try:
        a, b = discretise(cfg)
    except Exception as exc:  # noqa: BLE001 - the solver's own words, in one line
        return a_key, f"cannot be discretised ({str(exc).splitlines()[0]})"
    discrete = cfg.gain != "lqr"
    am, bm = (a, b) if discrete else (np.array(cfg.A_c), np.array(cfg.B_c))
    if cfg.gain != "given" and not _stabilisable(am, bm, discrete):
        return b_key, (f"(A, B) is not stabilisable: an unstable mode of {a_key} cannot be "
                       "moved by the inputs (the LQR has no solution)")
    try:
        k = lqr_gain(cfg, a, b)
    except Exception as exc:  # noqa: BLE001
        return "Q", f"the LQR Riccati equation has no solution ({str(exc).splitlines()[0]})"
    if not np.all(np.isfinite(k)):
        return "Q", "the LQR gain is not finite"
    if discrete:
        closed = np.abs(np.linalg.eigvals(a - b @ k)).max() < 1
    else:
        closed = np.linalg.eigvals(am - bm @ k).real.max() < 0
    if not closed:
        if cfg.gain == "given":
            return "K", "the given gain does not stabilise the plant (|eig(A - B K)| >= 1)"
        return "Q", ("the LQR gain does not stabilise the plant ((Q, A) not detectable: "
                     "weight the unstable states in Q)")
    return None


@lru_cache(maxsize=16)
def build_plant(cfg: Plant, metrics: Any = None) -> PlantModel:
    """The discrete model and gain of ``cfg`` and, given the scenario's ``metrics``, its
    failure tests (made once per configuration: every batch of a run shares it, read-only)."""
    a, b = discretise(cfg)
    names = cfg.state_names
    return PlantModel(A=a, B=b, Q=np.array(cfg.Q, dtype=float),
                      R=np.array(cfg.R, dtype=float), K=lqr_gain(cfg, a, b),
                      state_bound=np.array(cfg.per_state("state_bound")),
                      force_bound=np.array(cfg.per_input("force_bound")),
                      wrap=names.index("theta") if cfg.wrap_angle else -1, states=names,
                      failure=() if metrics is None else failure_tests(cfg, metrics),
                      cartpole=None if cfg.dynamics != "nonlinear_cartpole" else (
                          cfg.cartpole.masscart_kg, cfg.cartpole.masspole_kg,
                          cfg.cartpole.half_length_m, cfg.cartpole.gravity_mps2,
                          TTI_MS * 1e-3))


def failure_tests(cfg: Plant, metrics: Any) -> tuple[tuple[int, float], ...]:
    """(state index, threshold) of each failure test of the plant (Sec. IV-C)."""
    names = cfg.state_names
    return tuple((names.index(s), v) for s, v in cfg.failure_thresholds(metrics))


def linear_map(m: np.ndarray, x: np.ndarray) -> np.ndarray:
    """y[i] = sum_j m[i, j] x[j] for component-major states x of shape [n, ...].

    Written as elementwise multiply-adds (zero entries skipped) rather than a BLAS
    product so that every episode's arithmetic is identical whatever the batch size.
    """
    out = np.zeros((m.shape[0], *x.shape[1:]))
    for i in range(m.shape[0]):  # over the state components, not over plants
        for j in range(m.shape[1]):
            if m[i, j] != 0.0:
                out[i] += m[i, j] * x[j]
    return out


def lqr_cost(model: PlantModel, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Instantaneous LQR cost eta = x'Qx + u'Ru (paper Sec. III-A); x is [n, ...], u [m, ...].

    u'Ru is summed over R's nonzero entries as the compiled cost does (for m = 1: r u u)."""
    ru = np.zeros(x.shape[1:])
    for i in range(model.R.shape[0]):
        for j in range(model.R.shape[1]):
            if model.R[i, j] != 0.0:
                ru = ru + model.R[i, j] * u[i] * u[j]
    return np.sum(x * linear_map(model.Q, x), axis=0) + ru
