"""Channel-independent control-aware (CICA) power: a logistic function of the LQR cost.

    p_n = Pmax / (1 + exp(-k (eta_n - eta0)))            (paper eq. (8), nu = Pmax)

It needs no channel knowledge: each access point applies it to its own plant's cost,
either the plant's current eta (default) or the one the controller computes from the
newest state it has received (``cost_source: controller``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numba import njit
from scipy.special import log_expit

from cosim.policy import CicaPolicy
from cosim.schemes.base import Allocation, Scheme, SlotView


def cica_power(eta: np.ndarray, k: float, eta0: float, p_max_mw: float,
               out: np.ndarray | None = None) -> np.ndarray:
    """The CICA curve (eq. (8)): the transmit power (mW) for LQR costs ``eta``,
    Pmax expit(k (eta - eta0)), expit(z) = 1 / (1 + exp(-z)). The one definition of the curve
    ([`cica_power_dbm`][cosim.schemes.cica.cica_power_dbm] is the same curve in dBm), one compiled
    pass over ``eta``; ``out`` (C-contiguous, shaped like ``eta``) receives it. The same bits as
    ``p_max_mw * scipy.special.expit(k * (eta - eta0))`` (tests/test_engine.py)."""
    e = np.ascontiguousarray(eta, dtype=float)
    res = np.empty(e.shape) if out is None else out
    _curve(e.reshape(-1), float(k), float(eta0), float(p_max_mw), res.reshape(-1))
    return res


@njit(cache=True)
def _curve(eta, k, eta0, p_max_mw, out):
    for i in range(eta.size):
        out[i] = p_max_mw * (1.0 / (1.0 + math.exp(-(k * (eta[i] - eta0)))))


def cica_power_dbm(eta: np.ndarray, k: float, eta0: float, p_max_dbm: float) -> np.ndarray:
    """[`cica_power`][cosim.schemes.cica.cica_power] in dBm, Pmax [dBm] + 10 log10(expit(k (eta -
    eta0))), computed with log_expit so that powers far below Pmax keep their precision (plots,
    tuning report)."""
    return p_max_dbm + 10.0 / np.log(10.0) * log_expit(k * (np.asarray(eta) - eta0))


class Cica(Scheme):
    """Every sensor transmits at the CICA power of its plant's cost (default: the paper's
    policy); ``cost_source: controller`` uses the cost of the controller's newest state."""

    kind = "cica"
    MEDIA = ("dense", "sparse")
    POLICY = CicaPolicy
    PARAMS = {
        **{p.name: (float, CicaPolicy.PAPER[p.name], p.valid, p.why) for p in CicaPolicy.PARAMS},
        "cost_source": (str, "plant", lambda v: v in ("plant", "controller"),
                        "must be plant or controller"),
    }

    _out: np.ndarray | None = None

    def __init__(self, name: str, params: Mapping[str, Any]) -> None:
        super().__init__(name, params)
        self.policy = CicaPolicy.of(self.params)
        self.use_plant_cost = self.params["cost_source"] == "plant"

    def allocate(self, view: SlotView) -> Allocation:
        eta = view.eta_plant if self.use_plant_cost else view.eta_controller
        if self._out is None or self._out.shape != eta.shape:
            self._out = np.empty(eta.shape)  # reused every TTI: the engine reads it at once
        p = cica_power(eta, self.policy.k, self.policy.eta0, view.p_max_mw, self._out)
        return Allocation(p, view.nonempty)
