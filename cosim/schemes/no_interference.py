"""No interference: every sensor at Pmax and every link sees noise only (the bound)."""

from __future__ import annotations

import numpy as np

from cosim.schemes.base import Allocation, Scheme, SlotView


class NoInterference(Scheme):
    kind = "no_interference"
    MEDIA = ("dense", "sparse")

    _power: np.ndarray | None = None
    _p = 0.0

    def allocate(self, view: SlotView) -> Allocation:
        p, shape = view.p_max_mw, view.nonempty.shape
        if self._power is None or self._power.shape != shape or self._power.flat[0] != p:
            self._power = np.full(shape, p)  # reused every TTI
        return Allocation(self._power, view.nonempty, isolated=True)
