"""Plugins that read the gains, with and without the sparse medium declared
(tests/test_plugin_media.py)."""

import numpy as np

from cosim import Allocation, PowerPolicy, Scheme, SlotView


def weak_loud(own: np.ndarray, view: SlotView) -> Allocation:
    """Full power where the own link is below the batch's median, a tenth of it elsewhere."""
    weak = own < np.median(own, axis=1, keepdims=True)
    return Allocation(np.where(weak, view.p_max_mw, 0.1 * view.p_max_mw), view.nonempty)


class DiagReader(Scheme):
    """Reads g_nn as the diagonal of the dense [E, M, N] gain: declares no MEDIA."""

    def allocate(self, view: SlotView) -> Allocation:
        own = np.diagonal(view.medium.gain, axis1=1, axis2=2)  # [E, N], [E, K, N] with K
        return weak_loud(own if own.ndim == 2 else own.mean(axis=1), view)


class DirectReader(Scheme):
    """The same decision from ``medium.direct``, which both media give: declares both."""

    MEDIA = ("dense", "sparse")

    def allocate(self, view: SlotView) -> Allocation:
        own = view.medium.direct  # [E, N], [E, N, K] with K sub-bands
        return weak_loud(own if own.ndim == 2 else own.mean(axis=2), view)


class BadMedia(DirectReader):
    """A string where the tuple of media belongs."""

    MEDIA = "dense, sparse"  # type: ignore[assignment]


class HalfPower(PowerPolicy):
    """Half of Pmax: declares no MEDIA (dense only, though it reads no gains)."""

    def power(self, view: SlotView, masks: np.ndarray) -> np.ndarray:
        return np.full(masks.shape, 0.5 * view.p_max_mw)
