"""The shared radio medium: one object that resolves interference for a TTI or sub-slot.

Given who transmits with what power, it returns every link's SINR (paper eq. (5)):

    SINR_n = p_n g_nn / (sum_{m in active, m != n} p_m g_mn + sigma^2)

for whole [episode, subnetwork] arrays at once.
"""

from __future__ import annotations

import numpy as np

from cosim.radio import shannon_rate


class RadioMedium:
    """Interference resolution over a batch of static channels.

    ``gain[e, m, n]`` is the power gain from sensor m to access point n in episode e
    (``gain[e, m, n, k]`` on sub-band k with K > 1 sub-bands; then
    [`sinr`][cosim.medium.RadioMedium.sinr] is not used: the engine's sub-band kernel resolves each
    co-channel set).
    """

    def __init__(self, gain: np.ndarray, noise_mw: float, bandwidth_hz: float) -> None:
        self.set_gain(gain)
        self.noise_mw = noise_mw
        self.bandwidth_hz = bandwidth_hz

    def set_gain(self, gain: np.ndarray) -> None:
        """Replace the channel (fading or motion moved it; with AR(1) every TTI)."""
        self.gain = gain
        self._direct: np.ndarray | None = None  # made again when next asked for

    @property
    def direct(self) -> np.ndarray:
        """g_nn, each subnetwork's own link: [E, N], or [E, N, K] with sub-bands. Made from
        the gains when first asked for after a change (the compiled radio kernels read the
        gain matrix itself, so a TTI whose scheme does not ask costs no copy)."""
        direct = self._direct
        if direct is None:
            d = np.diagonal(self.gain, axis1=1, axis2=2)  # [E, N], or [E, K, N] with sub-bands
            direct = self._direct = np.ascontiguousarray(d if self.gain.ndim == 3 else
                                                         np.moveaxis(d, 1, 2))  # [E, N, K]
        return direct

    def sinr(self, power_mw: np.ndarray, active: np.ndarray, isolated: bool = False) -> np.ndarray:
        """SINR (linear) of every link; 0 where the sensor does not transmit.

        ``isolated=True`` drops interference altogether (the no-interference bound).
        """
        tx = np.where(active, power_mw, 0.0)
        signal = tx * self.direct
        if isolated:
            return signal / self.noise_mw
        # received[e, n] = sum_m tx[e, m] g[e, m, n]: all transmitters heard at AP n
        received = np.matmul(tx[:, None, :], self.gain)[:, 0, :]
        interference = np.maximum(received - signal, 0.0)
        return signal / (interference + self.noise_mw)

    def rate(self, sinr: np.ndarray) -> np.ndarray:
        """Shannon rate in bit/s of every link."""
        return shannon_rate(sinr, self.bandwidth_hz)
