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
    [`cosim.engine.check_runnable`][cosim.engine.check_runnable]).

    **What a plugin sees** (``view.medium`` of a class whose ``MEDIA`` holds ``sparse``;
    E episodes, N subnetworks, S = ``slots`` = 1 + the kept interferers per receiver, at most
    ``radio.interference.neighbours`` + 1, K sub-bands; read-only, replaced when the channel
    moves):

    - ``gain`` float64 [E, N, S] ([E, N, S, K]), linear power gain: ``gain[e, n, j]`` from
      transmitter ``index[e, n, j]`` to receiver n, with fading; slot 0 is n's own link
      (g_nn, also [`direct`][cosim.sparse_medium.SparseMedium.direct]); an empty slot is 0;
    - ``index`` int64 [E, N, S]: the transmitter of each slot (``index[e, n, 0] == n``; -1
      an empty slot), strongest large-scale gain first at the start of an episode;
    - ``dropped`` float64 [E, N], linear: D_n, the large-scale gains (no fading) of the
      interferers not kept, summed; the medium adds pbar D_n to n's interference, pbar the
      slot's mean transmit power over all N sensors (per sub-band with K > 1;
      docs/model.md#sparse-interference);
    - ``noise_mw`` (mW, per (sub-)band) and ``bandwidth_hz`` (Hz, per (sub-)band), as on the
      dense medium.

    [`interferers`][cosim.sparse_medium.SparseMedium.interferers] gives the kept ones,
    [`heard`][cosim.sparse_medium.SparseMedium.heard] the interference plus noise of given
    powers as the engine counts it, and [`interferer_gain`][cosim.sparse_medium.interferer_gain]
    the summed interferer gains on either medium.
    """

    def __init__(self, gain: np.ndarray, index: np.ndarray, dropped: np.ndarray,
                 noise_mw: float, bandwidth_hz: float) -> None:
        super().__init__(gain, noise_mw, bandwidth_hz)
        self.index, self.dropped = index, dropped

    @property
    def direct(self) -> np.ndarray:
        """g_nn, each subnetwork's own link: [E, N], or [E, N, K] with sub-bands."""
        return np.ascontiguousarray(self.gain[:, :, 0])

    @property
    def slots(self) -> int:
        """S: the slots of each receiver's list, its own link and the kept interferers."""
        return int(self.index.shape[2])

    @property
    def interferers(self) -> tuple[np.ndarray, np.ndarray]:
        """The kept interferers of every receiver: their transmitters, int64 [E, N, S - 1] (-1:
        an empty slot), and their gains to it, float64 [E, N, S - 1] ([E, N, S - 1, K]; 0 in
        an empty slot); views of ``index`` and ``gain``, not to be written."""
        return self.index[:, :, 1:], self.gain[:, :, 1:]

    def heard(self, power_mw: np.ndarray) -> np.ndarray:
        """What each access point hears with the sensors at ``power_mw``, as the engine
        counts it: sum_{kept m} p_m g_mn + pbar D_n + sigma^2 (docs/model.md#sparse-interference;
        pbar the mean of ``power_mw`` over the N sensors; n's own sensor not counted).

        Parameters
        ----------
        power_mw : numpy.ndarray
            float [E, N] mW on one band, or [E, N, K] each sensor's power on each sub-band
            (0: silent there).

        Returns
        -------
        numpy.ndarray
            float [E, N] (or [E, N, K]) mW: interference plus noise at each access point.
        """
        from cosim.kernels.subband_sparse import heard_sparse

        p = np.asarray(power_mw, dtype=np.float64)
        one = p.ndim == 2
        p_k = np.ascontiguousarray(p[..., None] if one else p)
        gain = np.ascontiguousarray(self.gain[..., None] if one else self.gain)
        out = np.empty(p_k.shape)
        heard_sparse(gain, np.ascontiguousarray(self.index), np.ascontiguousarray(self.dropped),
                     p_k, float(self.noise_mw), out)
        return out[..., 0] if one else out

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


def interferer_gain(medium: RadioMedium) -> np.ndarray:
    """float64 [E, N] ([E, N, K] with sub-bands), linear: the summed gains of the interferers
    of each receiver n, sum_{m != n} g_mn, on either medium: every transmitter on the dense
    medium (column n of ``gain`` without g_nn); on the sparse medium the kept ones plus D_n,
    the dropped ones at their mean fading E|h|^2 = 1 (docs/model.md#sparse-interference), so
    the two agree exactly when nothing is dropped up to the order of the sum. What a plugin
    that declares ``MEDIA = ("dense", "sparse")`` may read instead of the gain matrix.

    Examples
    --------
    >>> import numpy as np
    >>> from cosim.medium import RadioMedium
    >>> g = np.array([[[1.0, 0.2], [0.3, 2.0]]])  # g[e, m, n]
    >>> interferer_gain(RadioMedium(g, 1e-9, 1e6))  # n = 0 hears m = 1 at 0.3, n = 1 m = 0
    array([[0.3, 0.2]])
    >>> s = SparseMedium(np.array([[[1.0, 0.3], [2.0, 0.2]]]), np.array([[[0, 1], [1, 0]]]),
    ...                  np.zeros((1, 2)), 1e-9, 1e6)  # the same links as neighbour lists
    >>> interferer_gain(s)
    array([[0.3, 0.2]])
    """
    if isinstance(medium, SparseMedium):
        kept = medium.gain[:, :, 1:].sum(axis=2)  # empty slots hold 0
        return kept + (medium.dropped[..., None] if kept.ndim == 3 else medium.dropped)
    return medium.gain.sum(axis=1) - medium.direct
