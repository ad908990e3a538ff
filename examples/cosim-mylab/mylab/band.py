"""A sub-band allocator that reads the channel on either radio medium: every `every_ms` each
access point takes the sub-band of its best SINR at full load, every sensor at Pmax there,

    k_n = argmax_k  g_nn,k / (sum_{m != n} g_mn,k + sigma_k^2 / Pmax)     (paper eq. (5))

with the summed interferer gains of `cosim.sparse_medium.interferer_gain`: every interferer
on the dense medium, the kept ones plus the dropped ones' mean on the sparse medium."""

import numpy as np

from cosim import Allocator, SlotView
from cosim.sparse_medium import interferer_gain


class FullLoadBand(Allocator):
    MEDIA = ("dense", "sparse")  # reads the gains through direct and interferer_gain only
    PARAMS = {"every_ms": (int, 10, lambda v: v >= 1, "must be a whole number of ms >= 1")}

    def start_batch(self, medium) -> None:
        self.masks = None

    def assign(self, view: SlotView) -> np.ndarray:
        if self.masks is None or view.t % self.params["every_ms"] == 0:
            medium = view.medium  # direct: g_nn,k [E, N, K] on either medium
            worst = interferer_gain(medium) + medium.noise_mw / view.p_max_mw
            band = np.argmax(medium.direct / worst, axis=2)
            self.masks = np.left_shift(1, band).astype(np.int64)
        return self.masks
