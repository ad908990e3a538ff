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
