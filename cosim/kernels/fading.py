"""The AR(1) fading step of a TTI, h(t) = rho h(t-1) + sqrt(1 - rho^2) w(t), and the gains
|h|^2 times the large-scale gain (cosim/fading.py).
"""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def ar1_gain(hr, hi, w, rho, innov, large, gain, first):
    """AR(1) fading of one TTI (:class:`cosim.fading.ChannelState`): h <- w (first TTI) or
    h <- rho h + sqrt(1 - rho^2) w, kept as real and imaginary parts ``hr``, ``hi``; then
    gain = large |h|^2. The arithmetic of the numpy expression ``rho * h + innov * w`` with a
    real rho: each part is rho x + innov y (numpy's complex products add only signed zeros)."""
    e_n, m_n, n_n = large.shape
    for e in range(e_n):
        for m in range(m_n):
            for n in range(n_n):
                wc = w[e, m, n]
                if first:
                    a, b = wc.real, wc.imag
                else:
                    a = rho * hr[e, m, n] + innov * wc.real
                    b = rho * hi[e, m, n] + innov * wc.imag
                hr[e, m, n] = a
                hi[e, m, n] = b
                gain[e, m, n] = large[e, m, n] * (a * a + b * b)
