"""A sub-band allocator that reads measured feedback: an access point whose last SINR fell
below a threshold moves to the next sub-band; the others stay."""

import numpy as np

from cosim import Allocator, SlotView


class SinrSwitch(Allocator):
    PARAMS = {"threshold_db": (float, 10.0, None, "")}

    def start_batch(self, medium) -> None:
        self.band = None

    def assign(self, view: SlotView) -> np.ndarray:
        k_n = view.medium.gain.shape[3]
        if self.band is None:  # start spread out: subnetwork n on sub-band n mod K
            self.band = np.broadcast_to(np.arange(view.nonempty.shape[1]) % k_n,
                                        view.nonempty.shape).copy()
        bad = view.sinr_db < self.params["threshold_db"]  # NaN (never sent): stays
        self.band = np.where(bad, (self.band + 1) % k_n, self.band)
        return np.left_shift(1, self.band).astype(np.int64)
