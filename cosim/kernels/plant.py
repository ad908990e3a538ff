"""The plant's events: the state update x(t) = A x(t-1) + B u(t-1) + w(t-1) (paper eq. (1)),
clipped to the bounds (and the angle wrapped), and the cost eta = x'Qx + u'Ru with the
metrics of each 1 ms sample (mean-cost sum, threshold exceedances, histograms).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cosim.kernels.histogram import CELL_SHIFT
from cosim.kernels.layout import (
    COST,
    ETA,
    ETAV,
    EXCEED_THETA,
    EXCEED_X,
    M_A,
    M_B,
    M_BOUND,
    M_Q,
    M_R,
    M_THTHR,
    M_WRAP,
    M_XTHR,
    X0,
    XV0,
    U,
)


@njit(cache=True)
def _mod(a, b):
    """numpy's float remainder (npy_divmod): the sign of the divisor."""
    m = np.fmod(a, b)
    if m != 0.0:
        if (b < 0.0) != (m < 0.0):
            m += b
    else:
        m = math.copysign(0.0, b)
    return m


@njit(cache=True)
def advance(plant_f, model, w, row, has_w):
    """x <- A x + B u + w over the batch (w[row, e, :, n]: a step-major noise chunk),
    each component clipped to its bound (a fallen plant saturates instead of overflowing);
    the pole angle wrapped into [-pi, pi) if asked (numpy's float remainder, ``_mod``).
    The terms are added in a fixed order (A's nonzero entries by column, then B u, then w),
    so an episode's numbers do not depend on the batch. Loops run over the subnetworks of
    an episode innermost (independent sums: SIMD)."""
    e_n, n_n = plant_f.shape[1], plant_f.shape[2]
    wrap = model[M_WRAP] != 0.0
    nxt = np.empty((4, n_n))
    for e in range(e_n):
        for i in range(4):
            s = nxt[i]
            s[:] = 0.0
            for j in range(4):
                aij = model[M_A + 4 * i + j]
                if aij != 0.0:
                    xj = plant_f[X0 + j, e]
                    for n in range(n_n):
                        s[n] += aij * xj[n]
            bi = model[M_B + i]
            if bi != 0.0:
                u = plant_f[U, e]
                for n in range(n_n):
                    s[n] += bi * u[n]
            if has_w:
                wi = w[row, e, i]
                for n in range(n_n):
                    s[n] += wi[n]
            lo, hi = -model[M_BOUND + i], model[M_BOUND + i]
            for n in range(n_n):
                v = s[n]
                s[n] = lo if v < lo else (hi if v > hi else v)
        if wrap:
            for n in range(n_n):
                nxt[2, n] = _mod(nxt[2, n] + np.pi, 2.0 * np.pi) - np.pi
        for i in range(4):
            plant_f[X0 + i, e, :] = nxt[i]


@njit(cache=True)
def cost(plant_f, plant_bits, model, meter_i, hist, edges, table):
    """eta = x'Qx + u'Ru of every plant and of the controller's view, accumulated into the
    mean-cost sum; exceedance counts and the |x| / |theta| histograms of the sample
    (``plant_bits``: plant_f viewed as int64, for the bins: ``_bin``, written out here).

    x'Qx summed as [`cosim.plant.lqr_cost`][cosim.plant.lqr_cost] does: (Qx)_i over the nonzero Q
    entries, then sum_i x_i (Qx)_i in order (the cost of eta(-1) and of every step agree to the
    bit). The (Qx)_i loop is [`advance`][cosim.kernels.plant.advance]'s (Ax)_i loop written out
    again on purpose: as a shared ``inline="always"`` helper the whole run measured 3.5 % slower.
    Helpers taking arrays are written out by hand in the kernels (a numba call with array
    arguments costs reference counting per call)."""
    e_n, n_n = plant_f.shape[1], plant_f.shape[2]
    r = model[M_R]
    xthr, ththr = model[M_XTHR], model[M_THTHR]
    nb = edges.size
    acc = np.empty(n_n)
    s = np.empty(n_n)
    for e in range(e_n):
        u = plant_f[U, e]
        for which in range(2):  # the plant's state, then the controller's view of it
            row = X0 if which == 0 else XV0
            for i in range(4):
                s[:] = 0.0
                for j in range(4):
                    qij = model[M_Q + 4 * i + j]
                    if qij != 0.0:
                        xj = plant_f[row + j, e]
                        for n in range(n_n):
                            s[n] += qij * xj[n]
                xi = plant_f[row + i, e]
                if i == 0:
                    for n in range(n_n):
                        acc[n] = xi[n] * s[n]
                else:
                    for n in range(n_n):
                        acc[n] += xi[n] * s[n]
            if which == 0:
                for n in range(n_n):
                    eta = acc[n] + r * u[n] * u[n]
                    plant_f[ETA, e, n] = eta
                    plant_f[COST, e, n] += eta
            else:
                for n in range(n_n):
                    plant_f[ETAV, e, n] = acc[n] + r * u[n] * u[n]
        ex, et = 0, 0
        for n in range(n_n):
            cart = abs(plant_f[X0, e, n])
            theta = abs(plant_f[X0 + 2, e, n])
            if cart > xthr:
                ex += 1
            if theta > ththr:
                et += 1
            k = table[(plant_bits[X0, e, n] & 0x7FFFFFFFFFFFFFFF) >> CELL_SHIFT]
            while k < nb and edges[k] <= cart:
                k += 1
            hist[0, k] += 1
            k = table[(plant_bits[X0 + 2, e, n] & 0x7FFFFFFFFFFFFFFF) >> CELL_SHIFT]
            while k < nb and edges[k] <= theta:
                k += 1
            hist[1, k] += 1
        meter_i[e, EXCEED_X] += ex
        meter_i[e, EXCEED_THETA] += et
