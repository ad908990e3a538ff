"""Fixed power: every sensor with data transmits at the same power (paper: 1 mW)."""

from __future__ import annotations

import numpy as np

from cosim.schemes.base import Allocation, Scheme, SlotView


class FixedPower(Scheme):
    kind = "fixed"
    MEDIA = ("dense", "sparse")
    PARAMS = {"power_mw": (float, 1.0, lambda v: v > 0, "must be > 0 mW")}

    _power: np.ndarray | None = None
    _p = 0.0

    def allocate(self, view: SlotView) -> Allocation:
        p = min(self.params["power_mw"], view.p_max_mw)
        if self._power is None or self._power.shape != view.nonempty.shape or self._p != p:
            self._power, self._p = np.full(view.nonempty.shape, p), p  # reused every TTI
        return Allocation(self._power, view.nonempty)
