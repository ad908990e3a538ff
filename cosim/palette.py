"""Colours shared by recordings and plots: the sub-band of a link, and the silent grey.

Sub-band k has the k-th of eight distinguishable colours (cycled beyond eight); a link on
several sub-bands is white; a silent one grey. Used by the Rerun recording's factory floor
([`cosim.recording`][cosim.recording]) and by ``cosim plot --allocation``
([`viz.plots`][viz.plots]).
"""

from __future__ import annotations

import numpy as np

SILENT_RGBA = np.array([90, 90, 90, 255], dtype=np.uint8)
"""The colour of a silent subnetwork."""

SUBBAND_RGBA = np.array([[31, 119, 180, 255], [255, 127, 14, 255], [44, 160, 44, 255],
                         [214, 39, 40, 255], [148, 103, 189, 255], [140, 86, 75, 255],
                         [227, 119, 194, 255], [188, 189, 34, 255]], dtype=np.uint8)
"""The colour of sub-band k (cycled beyond 8); a link on several sub-bands is white."""


def subband_colours(masks: np.ndarray) -> np.ndarray:
    """RGBA colours of sub-band bit masks (the trace's ``subbands``): the sub-band's colour
    where one is used, white for several, the silent grey for none (mask 0)."""
    m = np.asarray(masks, dtype=np.int64)
    single = (m > 0) & ((m & (m - 1)) == 0)
    k = np.where(single, np.log2(np.where(single, m, 1)).astype(np.int64), 0)
    out = np.where(single[..., None], SUBBAND_RGBA[k % len(SUBBAND_RGBA)],
                   np.array([255, 255, 255, 255], dtype=np.uint8))
    return np.where((m == 0)[..., None], SILENT_RGBA, out).astype(np.uint8)


def held_mask(masks: np.ndarray) -> np.ndarray:
    """Each column's latest nonzero mask along axis 0 (0 before the first)."""
    steps = np.arange(masks.shape[0])[:, None]
    idx = np.maximum.accumulate(np.where(masks == 0, -1, steps), axis=0)
    held = np.take_along_axis(masks, np.maximum(idx, 0), axis=0)
    return np.where(idx >= 0, held, 0)
