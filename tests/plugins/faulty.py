"""Plugins that go wrong in each way a plugin can (tests/test_plugins.py)."""

import numpy as np

from cosim import Allocation, Scheme, SlotView

raise_at_import = False


class Raises(Scheme):
    """Raises inside allocate at t = 3 ms."""

    def allocate(self, view: SlotView) -> Allocation:
        if view.t == 3:
            return self.divide(view)
        return Allocation(np.ones(view.nonempty.shape), view.nonempty)

    def divide(self, view):
        return 1 / 0


class Returns(Scheme):
    """Returns what ``PARAMS['what']`` says: a wrong shape, NaN, a negative or too large power,
    an unknown sub-band, no Allocation."""

    PARAMS = {"what": (str, "shape", None, "")}

    def allocate(self, view: SlotView) -> Allocation:
        shape, what = view.nonempty.shape, self.params["what"]
        p = np.ones(shape)
        if what == "shape":
            return Allocation(p[:, :-1], view.nonempty)
        if what == "nan":
            p[0, 0] = np.nan
        if what == "negative":
            p[0, 0] = -1.0
        if what == "above_pmax":
            p[0, 0] = 10 * view.p_max_mw
        if what == "subband":
            return Allocation(p, view.nonempty, subbands=np.full(shape, 64, dtype=np.int64))
        if what == "none":
            return None
        return Allocation(p, view.nonempty)


class NotAScheme:
    """A class that is not a cosim Scheme."""
