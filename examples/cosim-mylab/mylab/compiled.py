"""The same CICA with its curve compiled by numba: a plugin may hand the engine any kernel."""

import math

import numpy as np
from numba import njit

from cosim import Allocation, Scheme, SlotView
from mylab.power import NumpyCicaPolicy


@njit(cache=True)
def _curve(eta, k, eta0, p_max, out):
    for e in range(eta.shape[0]):
        for n in range(eta.shape[1]):
            out[e, n] = p_max / (1.0 + math.exp(-k * (eta[e, n] - eta0)))


class NumbaCica(Scheme):
    MEDIA = ("dense", "sparse")  # reads the plants' costs, no gains
    PARAMS = {"k": (float, 0.12, lambda v: v > 0, "must be > 0"),
              "eta0": (float, 56.0, lambda v: v >= 0, "must be >= 0")}
    POLICY = NumpyCicaPolicy

    def allocate(self, view: SlotView) -> Allocation:
        if getattr(self, "_out", None) is None or self._out.shape != view.eta_plant.shape:
            self._out = np.empty(view.eta_plant.shape)
        _curve(view.eta_plant, self.params["k"], self.params["eta0"], view.p_max_mw, self._out)
        return Allocation(self._out, view.nonempty)
