"""Round robin: I sub-slots per TTI, each owned by one subnetwork, interference-free.

Sub-slot j of TTI t (length 1/I ms) belongs to subnetwork (t I + j) mod N alone, which
transmits at Pmax if its buffer holds data; otherwise the sub-slot stays idle
(paper Sec. IV-B).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from cosim.schemes.base import Allocation, Scheme, SlotView


def owner(t: int, subslot: int, subslots: int, n: int) -> int:
    """The subnetwork owning sub-slot ``subslot`` of TTI ``t``."""
    return (t * subslots + subslot) % n


class RoundRobin(Scheme):
    kind = "round_robin"
    MEDIA = ("dense", "sparse")
    PARAMS = {"subslots": (int, 5, lambda v: 1 <= v <= 100, "must be a whole number in 1..100")}

    def __init__(self, name: str, params: Mapping[str, Any]) -> None:
        super().__init__(name, params)
        self.subslots = self.params["subslots"]
        self._shape: tuple[int, ...] | None = None
        self._p_max: float | None = None

    def allocate(self, view: SlotView) -> Allocation:
        shape = view.nonempty.shape
        if self._shape != shape or self._p_max != view.p_max_mw:
            self._shape, self._p_max = shape, view.p_max_mw
            self._mine = np.eye(shape[1], dtype=bool)  # row o: only subnetwork o
            self._power = np.full(shape, view.p_max_mw)
        o = owner(view.t, view.subslot, self.subslots, shape[1])
        # one transmitter per sub-slot: nobody interferes, so the medium can skip the sum
        return Allocation(self._power, view.nonempty & self._mine[o], isolated=True, only=o)
