"""The sparse radio medium: interference summed over each receiver's neighbour list.

The twin of [`RadioMedium`][cosim.medium.RadioMedium] for ``radio.interference.medium: sparse``
(cosim/neighbours.py builds the lists): ``gain[e, n, j]`` is the gain of slot j of receiver n
(slot 0 its own link, the others from transmitter ``index[e, n, j]``; [e, n, j, k] with K > 1
sub-bands) and ``dropped[e, n]`` the large-scale gains of the dropped interferers, summed. The
SINR is that of [`cosim.kernels.sparse_medium`][cosim.kernels.sparse_medium]:

    SINR_n = p_n g_nn / (sum_{kept m, active} p_m g_mn + pbar D_n + sigma^2),
    pbar = the mean transmit power of the slot over all N sensors.

Memory and work O(E N k); docs/model.md#sparse-interference states the error bound.
"""

from __future__ import annotations

import numpy as np

from cosim.medium import RadioMedium
from cosim.radio import shannon_rate


class SparseMedium(RadioMedium):
    """Interference resolution over neighbour lists (module docstring): the engine runs the
    sparse kernels on it. A [`RadioMedium`][cosim.medium.RadioMedium] to the schemes, whose
    ``gain`` is the kept links' only, [E, N, slot(, K)] with ``index`` and ``dropped``: the
    built-in sub-band allocators and MPR read it so
    ([`cosim.kernels.subband_sparse`][cosim.kernels.subband_sparse],
    [`cosim.schemes.mpr_kernel.solve_neighbourhoods`][cosim.schemes.mpr_kernel.solve_neighbourhoods];
    what cannot run on it is refused by
    [`cosim.engine.check_runnable`][cosim.engine.check_runnable])."""

    def __init__(self, gain: np.ndarray, index: np.ndarray, dropped: np.ndarray,
                 noise_mw: float, bandwidth_hz: float) -> None:
        super().__init__(gain, noise_mw, bandwidth_hz)
        self.index, self.dropped = index, dropped

    @property
    def direct(self) -> np.ndarray:
        """g_nn, each subnetwork's own link: [E, N], or [E, N, K] with sub-bands."""
        return np.ascontiguousarray(self.gain[:, :, 0])

    def sinr(self, power_mw: np.ndarray, active: np.ndarray, isolated: bool = False) -> np.ndarray:
        """SINR (linear) of every link on one band; 0 where the sensor does not transmit
        (``isolated=True``: no interference)."""
        tx = np.where(active, power_mw, 0.0)
        signal = tx * self.gain[:, :, 0]
        if isolated:
            return signal / self.noise_mw
        e = np.arange(tx.shape[0])[:, None, None]
        heard = np.where(self.index[:, :, 1:] >= 0,
                         tx[e, np.maximum(self.index[:, :, 1:], 0)] * self.gain[:, :, 1:], 0.0)
        background = tx.mean(axis=1, keepdims=True) * self.dropped
        return signal / (heard.sum(axis=2) + background + self.noise_mw)

    def rate(self, sinr: np.ndarray) -> np.ndarray:
        """Shannon rate in bit/s of every link."""
        return shannon_rate(sinr, self.bandwidth_hz)
