"""A fixed-power scheme that records the measured feedback of every view it is given."""

import numpy as np

from cosim import Allocation, Scheme, SlotView


class Recorder(Scheme):
    """Fixed power ``power_mw``; keeps ``seen[field]`` [t][E, N] of each feedback field."""

    FEEDBACK = True
    PARAMS = {"power_mw": (float, 1.0, lambda v: v > 0, "must be > 0 mW")}
    FIELDS = ("sinr_db", "transmitted", "delivered", "lost", "age_ms", "queue_packets",
              "queue_bits")
    last = None  # the instance of the last run, for the test to read

    def start_batch(self, medium) -> None:
        self.seen = {f: [] for f in self.FIELDS}
        Recorder.last = self

    def allocate(self, view: SlotView) -> Allocation:
        for f in self.FIELDS:
            self.seen[f].append(np.array(getattr(view, f)))
        return Allocation(np.full(view.nonempty.shape, self.params["power_mw"]), view.nonempty)
