"""Link-budget formulas of the shared uplink band (paper eq. (5))."""

from __future__ import annotations

import numpy as np

BOLTZMANN = 1.380649e-23  # J/K (CODATA 2018, exact)


def noise_power_mw(bandwidth_hz: float, noise_figure_db: float, temperature_k: float) -> float:
    """Thermal noise sigma^2 = k T B 10^(NF/10) (paper Sec. II), in mW."""
    return BOLTZMANN * temperature_k * bandwidth_hz * 10.0 ** (noise_figure_db / 10.0) * 1e3


def dbm_to_mw(dbm: float | np.ndarray) -> float | np.ndarray:
    return 10.0 ** (np.asarray(dbm) / 10.0)


def mw_to_dbm(mw: float | np.ndarray) -> float | np.ndarray:
    with np.errstate(divide="ignore"):
        return 10.0 * np.log10(mw)


def shannon_rate(sinr: np.ndarray, bandwidth_hz: float) -> np.ndarray:
    """Achievable rate B log2(1 + SINR) in bit/s (paper eq. (5))."""
    return bandwidth_hz * np.log2(1.0 + sinr)


def fbl_error_probability(sinr: float | np.ndarray, n: float | np.ndarray,
                          b: float | np.ndarray) -> np.ndarray:
    """The block error probability of b bits over n channel uses at SINR ``sinr`` (linear),
    by the normal approximation of Polyanskiy, Poor and Verdu ("Channel coding rate in the
    finite blocklength regime", IEEE Trans. Inf. Theory 56(5), 2010, AWGN, complex baseband):

        epsilon = Q((n C - b + log2(n) / 2) / sqrt(n V)),
        C = log2(1 + SINR),  V = (1 - (1 + SINR)^-2) log2(e)^2.

    The finite-blocklength link (``radio.link_model: finite_blocklength``) uses it per packet
    (cosim/kernels/link.py, docs/short-packets.md); this numpy form is for tests and docs.
    SINR 0 gives 1 (nothing can be coded)."""
    from scipy.special import erfc

    s = np.asarray(sinr, dtype=float)
    n_, b_ = np.asarray(n, dtype=float), np.asarray(b, dtype=float)
    c = np.log2(1.0 + s)  # PPV 2010: capacity, bit per channel use
    v = (1.0 - (1.0 + s) ** -2) * np.log2(np.e) ** 2  # PPV 2010: dispersion
    with np.errstate(divide="ignore", invalid="ignore"):
        x = (n_ * c - b_ + 0.5 * np.log2(n_)) / np.sqrt(n_ * v)
    return np.where(v > 0, 0.5 * erfc(x / np.sqrt(2.0)), 1.0)
