"""No interference: every sensor at Pmax and every link sees noise only (the bound)."""

from __future__ import annotations

import numpy as np

from cosim.schemes.base import Allocation, Scheme, SlotView


class NoInterference(Scheme):
    kind = "no_interference"

    def allocate(self, view: SlotView) -> Allocation:
        return Allocation(np.full(view.nonempty.shape, view.p_max_mw), view.nonempty, isolated=True)
