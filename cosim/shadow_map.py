"""The shadowing map of a moving factory: one Gaussian field over the whole hall per episode,
so that the shadowing of a link stays consistent as its ends move.

The field z(p) has unit variance and correlation exp(-|p - q| / d_c) (Table I: d_c = 10 m),
the model of Adeogun et al. that the authors' CADIC code and CENTRIC's in-factory code both
draw on a 0.1 m grid by FFT (docs/mobility.md#shadowing). A link a -> b then gets

    S_ab = sigma (1 - e^(-d/d_c)) / (sqrt(2) sqrt(1 + e^(-d/d_c))) (z(a) + z(b))

([`cosim.channel.link_shadowing_db`][cosim.channel.link_shadowing_db], the same formula as the
static channel): symmetric in its ends (reciprocal) and with standard deviation sigma (1 -
e^(-d/d_c)).

How the field is drawn: exactly on a grid of spacing ``grid_m`` by circulant embedding
(Dietrich and Newsam 1997; Wood and Chan 1994): the covariance on a torus of at least
nx + 4 d_c / grid_m nodes per side (so the wrap-around is 4 correlation lengths away) is
diagonalised by the 2-D FFT, the few negative eigenvalues (< 0.1 % of the mass) are set to 0
and the field rescaled to unit variance. Between grid nodes [`field_at`][cosim.shadow_map.field_at]
interpolates bilinearly and divides by the standard deviation of the interpolation (known in closed
form from the grid correlations), so the marginal stays N(0, 1) everywhere.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy import fft


def grid_shape(area_m: tuple[float, float], grid_m: float) -> tuple[int, int]:
    """Nodes per side of the grid that covers [0, W] x [0, H] with spacing ``grid_m``."""
    width, height = (int(np.ceil(side / grid_m - 1e-9)) + 1 for side in area_m)
    return width, height


def _torus_eigenvalues(shape: tuple[int, int], grid_m: float, corr_m: float) -> np.ndarray:
    """Eigenvalues of the circulant embedding of exp(-d / d_c) on the torus (2-D FFT of its
    first row), of size >= each side + 4 d_c / grid_m nodes."""
    pad = int(np.ceil(4 * corr_m / grid_m))
    sizes = [fft.next_fast_len(n + pad) for n in shape]
    axes = [np.minimum(np.arange(m), m - np.arange(m)) * grid_m for m in sizes]
    cov = np.exp(-np.hypot(axes[0][:, None], axes[1][None, :]) / corr_m)
    return fft.fft2(cov).real


def shadowing_map(area_m: tuple[float, float], grid_m: float, corr_m: float,
                  rng: np.random.Generator) -> np.ndarray:
    """One unit-variance Gaussian field with correlation exp(-d / corr_m) on the grid,
    [nx, ny] (node (i, j) at (i grid_m, j grid_m)); one complex normal draw per torus node."""
    shape = grid_shape(area_m, grid_m)
    amplitude, norm = _amplitudes(shape, grid_m, corr_m)
    xi = rng.standard_normal((2, *amplitude.shape))
    spectrum = np.empty(amplitude.shape, dtype=complex)  # amplitude (xi_0 + i xi_1)
    np.multiply(amplitude, xi[0], out=spectrum.real)
    np.multiply(amplitude, xi[1], out=spectrum.imag)
    # the 2-D FFT as its two passes (fft2's own order, the same bits), the second one only
    # over the rows the hall keeps (201 of 605 at 0.1 m)
    z = fft.fft(fft.fft(spectrum, axis=0, overwrite_x=True)[:shape[0]], axis=1).real
    return z[:, :shape[1]] / norm  # unit variance after the clipped eigenvalues


@lru_cache(maxsize=4)
def _amplitudes(shape: tuple[int, int], grid_m: float, corr_m: float
                ) -> tuple[np.ndarray, float]:
    """(sqrt(lambda+ / M), sqrt(sum lambda+ / M)) on the torus of M nodes: the spectral
    amplitudes and the field's standard deviation (the same for every episode of a hall,
    made once)."""
    lam = np.maximum(_torus_eigenvalues(shape, grid_m, corr_m), 0.0)
    size = lam.size
    out = np.sqrt(lam / size)
    out.setflags(write=False)
    return out, float(np.sqrt(lam.sum() / size))


def field_at(field: np.ndarray, points: np.ndarray, grid_m: float, corr_m: float) -> np.ndarray:
    """z at ``points`` [..., 2] (numpy twin of the compiled lookup in
    [`cosim.kernels.mobility`][cosim.kernels.mobility]): bilinear interpolation between the four
    nodes, divided by the interpolation's standard deviation sqrt(w' C w), C the nodes' correlations
    (exp(-g / d_c) along a side, exp(-g sqrt 2 / d_c) across), so z stays N(0, 1)."""
    nx, ny = field.shape
    u = np.clip(points[..., 0] / grid_m, 0.0, nx - 1.0)
    v = np.clip(points[..., 1] / grid_m, 0.0, ny - 1.0)
    i = np.minimum(np.floor(u).astype(np.int64), nx - 2)
    j = np.minimum(np.floor(v).astype(np.int64), ny - 2)
    fx, fy = u - i, v - j
    w00, w10, w01, w11 = (1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy
    r1, r2 = np.exp(-grid_m / corr_m), np.exp(-grid_m * np.sqrt(2.0) / corr_m)
    var = (w00 ** 2 + w10 ** 2 + w01 ** 2 + w11 ** 2
           + 2 * r1 * (w00 * w10 + w01 * w11 + w00 * w01 + w10 * w11)
           + 2 * r2 * (w00 * w11 + w10 * w01))
    z = (w00 * field[i, j] + w10 * field[i + 1, j] + w01 * field[i, j + 1]
         + w11 * field[i + 1, j + 1])
    return z / np.sqrt(var)
