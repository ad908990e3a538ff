"""The radio channel of one episode: path loss, shadowing and fading of every link.

``gain[m, n]`` is the power gain |gamma_{m,n}|^2 from the sensor of subnetwork m to
the access point of subnetwork n (the desired links are the diagonal). The channel is
static for the episode (paper Sec. IV-A1):

    gamma = h * sqrt(10^(-(PL + S)/10)),  h ~ CN(0, 1)

with PL the 3GPP TR 38.901 InF path loss (Table 7.4.1-1), S the spatially correlated
shadowing of Adeogun et al. (docs/model.md#shadowing) and h Rayleigh fading.
"""

from __future__ import annotations

import numpy as np

from cosim.deployment import Layout
from cosim.scenario import Channel


def los_probability(d: np.ndarray, clutter_density: float, clutter_size_m: float) -> np.ndarray:
    """InF-DL LOS probability, TR 38.901 Table 7.4.2-1: exp(-d / k_subsce),
    k_subsce = -d_clutter / ln(1 - r)."""
    return np.exp(np.asarray(d) * np.log1p(-clutter_density) / clutter_size_m)


def path_loss_los_db(d: np.ndarray, fc_ghz: float) -> np.ndarray:
    """InF LOS path loss, TR 38.901 Table 7.4.1-1: 31.84 + 21.5 log10 d + 19 log10 fc."""
    return 31.84 + 21.5 * np.log10(d) + 19.0 * np.log10(fc_ghz)


def path_loss_nlos_db(d: np.ndarray, fc_ghz: float) -> np.ndarray:
    """InF-DL NLOS path loss, TR 38.901 Table 7.4.1-1:
    max(PL_LOS, PL_InF-SL = 33 + 25.5 log10 d + 20 log10 fc,
    PL_InF-DL = 18.6 + 35.7 log10 d + 20 log10 fc)."""
    sl = 33.0 + 25.5 * np.log10(d) + 20.0 * np.log10(fc_ghz)
    dl = 18.6 + 35.7 * np.log10(d) + 20.0 * np.log10(fc_ghz)
    return np.maximum(path_loss_los_db(d, fc_ghz), np.maximum(sl, dl))


def _pairwise(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sqrt(np.sum((a[:, None, :] - b[None, :, :]) ** 2, axis=-1))


def correlated_field(points: np.ndarray, corr_m: float, rng: np.random.Generator) -> np.ndarray:
    """A unit-variance Gaussian field sampled at ``points`` with correlation exp(-d/corr_m).

    The authors draw the field on a 0.1 m grid by FFT; drawing it exactly at the points
    that are used (Cholesky of their covariance) is the same Gaussian model without
    the grid approximation and costs a 2N x 2N factorisation.
    """
    cov = np.exp(-_pairwise(points, points) / corr_m)
    chol = np.linalg.cholesky(cov + 1e-9 * np.eye(len(points)))
    return chol @ rng.standard_normal(len(points))


def link_shadowing_db(field_tx: np.ndarray, field_rx: np.ndarray, d: np.ndarray,
                      std_db: np.ndarray, corr_m: float) -> np.ndarray:
    """Shadowing of link a-b (Adeogun et al., docs/model.md#shadowing):
    S = sigma (1 - e^(-d/dc)) / (sqrt 2 sqrt(1 + e^(-d/dc))) (Z(a) + Z(b)),
    whose standard deviation is sigma (1 - e^(-d/dc))."""
    rho = np.exp(-d / corr_m)
    scale = (1.0 - rho) / (np.sqrt(2.0) * np.sqrt(1.0 + rho))
    return std_db * scale * (field_tx[:, None] + field_rx[None, :])


def rayleigh_power(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """|h|^2 for h ~ CN(0, 1) (paper Sec. IV-A1): exponentially distributed with mean 1."""
    h = (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) / np.sqrt(2.0)
    return np.abs(h) ** 2


def gain_matrix(layout: Layout, cfg: Channel, rng: np.random.Generator) -> np.ndarray:
    """Power gains |gamma_{m,n}|^2, shape [N, N], from sensor m to access point n, with
    the episode-static Rayleigh fading (``fading: rayleigh``) or none."""
    return with_static_fading(large_scale_gain(layout, cfg, rng), cfg, rng)


def with_static_fading(large: np.ndarray, cfg: Channel, rng: np.random.Generator,
                       subbands: int = 1) -> np.ndarray:
    """Large-scale gains times one episode-static Rayleigh draw (or none, ``fading: none``).
    With K = ``subbands`` > 1 the result is [N, N, K]: path loss, LOS and shadowing are
    common to the sub-bands of a link, the fading is drawn independently per sub-band (the
    draws of sub-band 0 first in each link's K, so K = 1 draws what it always drew)."""
    if subbands == 1:
        return rayleigh_power(rng, large.shape) * large if cfg.fading == "rayleigh" else large
    per_band = np.repeat(large[..., None], subbands, axis=-1)
    if cfg.fading == "rayleigh":
        return rayleigh_power(rng, per_band.shape) * per_band
    return per_band


def large_scale_gain(layout: Layout, cfg: Channel, rng: np.random.Generator) -> np.ndarray:
    """10^(-(PL + S)/10) of every sensor-to-AP link: path loss and shadowing, no fading."""
    n = len(layout.ap)
    d = np.maximum(_pairwise(layout.sensor, layout.ap), cfg.min_distance_m)
    p_los = los_probability(d, cfg.clutter_density, cfg.clutter_size_m)
    if cfg.los_mode == "random":  # 3GPP: a Bernoulli draw per link
        los = rng.random((n, n)) < p_los
    else:  # the authors' code: NLOS where P_LOS <= 0.5
        los = p_los > 0.5
    pl = np.where(los, path_loss_los_db(d, cfg.carrier_ghz), path_loss_nlos_db(d, cfg.carrier_ghz))
    z = correlated_field(np.concatenate([layout.sensor, layout.ap]), cfg.shadowing_correlation_m,
                         rng)
    std = np.where(los, cfg.shadowing_std_db_los, cfg.shadowing_std_db_nlos)
    s = link_shadowing_db(z[:n], z[n:], d, std, cfg.shadowing_correlation_m)
    return 10.0 ** (-(pl + s) / 10.0)
