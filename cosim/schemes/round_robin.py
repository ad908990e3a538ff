"""Round robin: I sub-slots per TTI, each owned by one subnetwork, interference-free.

Sub-slot j of TTI t (length 1/I ms) belongs to subnetwork (t I + j) mod N alone, which
transmits at Pmax if its buffer holds data; otherwise the sub-slot stays idle
(paper Sec. IV-B).
"""

from __future__ import annotations

import numpy as np

from cosim.schemes.base import Allocation, Scheme, SlotView


def owner(t: int, subslot: int, subslots: int, n: int) -> int:
    """The subnetwork owning sub-slot ``subslot`` of TTI ``t``."""
    return (t * subslots + subslot) % n


class RoundRobin(Scheme):
    kind = "round_robin"
    PARAMS = {"subslots": (int, 5, lambda v: 1 <= v <= 100, "must be a whole number in 1..100")}

    def __init__(self, name, params) -> None:
        super().__init__(name, params)
        self.subslots = self.params["subslots"]

    def allocate(self, view: SlotView) -> Allocation:
        n = view.nonempty.shape[1]
        mine = np.zeros(n, dtype=bool)
        mine[owner(view.t, view.subslot, self.subslots, n)] = True
        active = view.nonempty & mine
        # one transmitter per sub-slot: nobody interferes, so the medium can skip the sum
        return Allocation(np.where(active, view.p_max_mw, 0.0), active, isolated=True)
