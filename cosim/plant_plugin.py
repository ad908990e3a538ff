"""A plant from a plugin: its step over the batch, x_next = f(x, u, params), and its
linearisation for the LQR gain (``plant.dynamics: <name>``).

A plugin subclasses [`PlantDynamics`][cosim.plant_plugin.PlantDynamics] and is found as the
schemes are ([`cosim.registry`][cosim.registry]): an entry point of the group ``cosim.plants``
or an import path ``package.module:Class``. Its ``step`` is a numpy function or, with
``compiled = True``, a numba-compiled one; it takes the states x [episodes, subnetworks,
states] and the inputs u [episodes, subnetworks, inputs] of the whole batch (views of the
engine's arrays: read them, do not write them) and the parameters as a float vector, and
returns the next states, of x's shape. cosim then adds the process noise, clips to the
state bounds and wraps the angle, as for the linear plant
([`cosim.kernels.plant.settle`][cosim.kernels.plant.settle]). The gain is the LQR gain of the
linearisation (``A_c``, ``B_c``, or ``linearise(params)``), discretised as
``plant.discretisation`` says. Anything wrong with the plugin (not found, no ``step``, a step
that is not compiled when it says so, a linearisation of the wrong shape, a trial step that
returns the wrong shape) is a one-line [`PluginError`][cosim.registry.PluginError]; the scenario
loader names the key (``plant.dynamics``), exit code 2.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

from cosim.registry import PluginError, register, register_base, resolve

BUILTIN_DYNAMICS = ("linear", "nonlinear_cartpole")
"""The dynamics cosim steps itself; any other ``plant.dynamics`` names a plugin."""


class PlantDynamics:
    """The base of a plant from a plugin.

    Attributes
    ----------
    states : tuple of str
        The states' names (n of them): the plant's ``states`` unless the scenario names them.
    inputs : int
        The number of inputs m.
    parameters : dict of str to float
        The parameters and their defaults, in the order ``step`` reads them;
        ``plant.parameters`` in the scenario overrides them by name.
    compiled : bool
        Whether ``step`` is a numba-compiled function (checked).
    A_c, B_c : tuple of tuples of float, optional
        The linearisation (n x n, n x m), or override ``linearise``.
    """

    states: ClassVar[tuple[str, ...]] = ()
    inputs: ClassVar[int] = 1
    parameters: ClassVar[dict[str, float]] = {}
    compiled: ClassVar[bool] = False
    A_c: ClassVar[Any] = None
    B_c: ClassVar[Any] = None
    step: ClassVar[Callable[..., Any]]

    @classmethod
    def linearise(cls, params: np.ndarray) -> tuple[Any, Any]:
        """(A_c [n, n], B_c [n, m]) about the rest the controller regulates to."""
        return cls.A_c, cls.B_c


register_base("plant", PlantDynamics)
for _name in BUILTIN_DYNAMICS:
    register("plant", _name, _name)


def is_plugin(dynamics: str) -> bool:
    """Whether ``plant.dynamics`` names a plugin (not a dynamics cosim steps itself)."""
    return dynamics not in BUILTIN_DYNAMICS


def parameter_vector(cls: type[PlantDynamics], given: tuple[tuple[str, float], ...]
                     ) -> np.ndarray:
    """The plugin's parameters in its order: its defaults, overridden by ``given``."""
    values = dict(cls.parameters)
    for name, value in given:
        if name not in values:
            known = ", ".join(values) or "none"
            raise PluginError(f"the plant has no parameter {name!r} (its parameters: {known})")
        values[name] = float(value)
    return np.array(list(values.values()), dtype=float)


def _matrix(m: Any, rows: int, cols: int, what: str) -> tuple[tuple[float, ...], ...]:
    try:
        a = np.array(m, dtype=float)
    except (TypeError, ValueError):
        raise PluginError(f"its {what} is not a matrix of numbers") from None
    if a.shape != (rows, cols):
        raise PluginError(f"its {what} must be {rows} x {cols}, not {a.shape}")
    return tuple(tuple(float(v) for v in row) for row in a)


def load(dynamics: str, given: tuple[tuple[str, float], ...] = ()
         ) -> tuple[type[PlantDynamics], np.ndarray, tuple[Any, Any]]:
    """(the plugin class, its parameter vector, its linearisation (A_c, B_c)) of
    ``plant.dynamics``, checked: a callable ``step`` (numba-compiled if ``compiled``), the
    linearisation's shapes, and one trial step on a zero batch of 1 x 2 plants returning the
    states' shape."""
    found = resolve("plant", dynamics)
    cls = found.target
    n, m = len(cls.states), int(cls.inputs)
    if n < 1 or m < 1:
        raise PluginError(f"{dynamics!r} must name its states and have inputs >= 1")
    step = getattr(cls, "step", None)
    if not callable(step):
        raise PluginError(f"{dynamics!r} has no step function step(x, u, params)")
    if cls.compiled and not hasattr(step, "py_func"):
        raise PluginError(f"{dynamics!r} says compiled = True but its step is not a numba "
                          "function (@numba.njit)")
    params = parameter_vector(cls, given)
    try:
        a_c, b_c = cls.linearise(params)
    except Exception as exc:  # noqa: BLE001 - the plugin's own words, in one line
        raise PluginError(f"{dynamics!r}: linearise failed: {type(exc).__name__}: {exc}"
                          ) from None
    lin = (_matrix(a_c, n, n, "A_c"), _matrix(b_c, n, m, "B_c"))
    check_step(dynamics, step, np.zeros((1, 2, n)), np.zeros((1, 2, m)), params)
    return cls, params, lin


def check_step(dynamics: str, step: Callable[..., Any], x: np.ndarray, u: np.ndarray,
               params: np.ndarray) -> np.ndarray:
    """``step(x, u, params)`` as a float array of x's shape, or a
    [`PluginError`][cosim.registry.PluginError] saying what it returned."""
    try:
        out = step(x, u, params)
    except Exception as exc:  # noqa: BLE001
        raise PluginError(f"{dynamics!r}: step failed: {type(exc).__name__}: "
                          f"{(str(exc).splitlines() or [''])[0]}") from None
    if not isinstance(out, np.ndarray) or out.shape != x.shape:
        what = getattr(out, "shape", type(out).__name__)
        raise PluginError(f"{dynamics!r}: step must return the next states of shape "
                          f"[episodes, subnetworks, states] = {x.shape}, not {what}")
    return out if out.dtype == np.float64 else out.astype(float)
