"""A power policy on the age of information at the controller: full power once the newest
delivered sample is `full_at_ms` old, proportionally less before."""

import numpy as np

from cosim import PowerPolicy, SlotView


class AgePower(PowerPolicy):
    MEDIA = ("dense", "sparse")  # reads the age of information, no gains
    PARAMS = {"full_at_ms": (float, 5.0, lambda v: v > 0, "must be > 0 ms")}

    def power(self, view: SlotView, masks: np.ndarray) -> np.ndarray:
        share = np.minimum(1.0, (view.age_ms + 1.0) / self.params["full_at_ms"])
        return view.p_max_mw * share
