"""The plant, controller and sensor events of a batch whose subnetworks belong to classes
(``deployment.classes``): each plant (e, n) has its own packed model vector ``models[e, n, :]``
(its class's, [`cosim.kernels.layout.pack_model`][cosim.kernels.layout.pack_model], with the
class index appended after the failure tests; every class has the same sizes n, m and failure
tests; the meters count each class's exceedances after the overall ones, column
``EXCEED0 + F (1 + c) + f``), its own sensor period ``periods[e, n]`` and packet size
``packet_bits[e, n]``.

The arithmetic of each plant is that of the single-model kernels, term for term and in the
same order ([`cosim.kernels.plant`][cosim.kernels.plant],
[`cosim.kernels.controller`][cosim.kernels.controller],
[`cosim.kernels.buffers.enqueue`][cosim.kernels.buffers.enqueue]), so a scenario of one class
gives the numbers of the same scenario without classes bit for bit. The loops run per plant
(its model's entries read from its own vector); a scenario without classes never runs them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cosim.kernels import layout
from cosim.kernels.buffers import enqueue_plant
from cosim.kernels.controller import actuate, decide
from cosim.kernels.histogram import CELL_SHIFT
from cosim.kernels.plant import _clip_wrap, _mod, cartpole_step


@njit(cache=True)
def advance_each(plant_f, models, w, row, has_w):
    """One plant step over the batch, each plant with its own model: the linear step of
    [`cosim.kernels.plant.advance`][cosim.kernels.plant.advance] (A's nonzero entries by
    column, then B's by input, then w; clipped; the wrapped state wrapped) or the nonlinear
    cart-pole's ([`cartpole_step`][cosim.kernels.plant.cartpole_step])."""
    e_n, n_n = plant_f.shape[1], plant_f.shape[2]
    nx, nu = int(models[0, 0, layout.M_NX]), int(models[0, 0, layout.M_NU])
    ob, _, _, _, obound, _, _ = layout.model_offsets(nx, nu)
    u0 = layout.X0 + 3 * nx
    nxt = np.empty(nx)
    for e in range(e_n):
        for n in range(n_n):
            wrap = int(models[e, n, layout.M_WRAP])
            if int(models[e, n, layout.M_DYN]) == layout.DYN_CARTPOLE:
                v0, v1, v2, v3 = cartpole_step(
                    plant_f[layout.X0, e, n], plant_f[layout.X0 + 1, e, n],
                    plant_f[layout.X0 + 2, e, n], plant_f[layout.X0 + 3, e, n],
                    plant_f[u0, e, n], models[e, n, layout.M_MC],
                    models[e, n, layout.M_MP], models[e, n, layout.M_LEN], models[e, n, layout.M_G],
                    models[e, n, layout.M_TAU])
                if has_w:
                    v0, v1 = v0 + w[row, e, 0, n], v1 + w[row, e, 1, n]
                    v2, v3 = v2 + w[row, e, 2, n], v3 + w[row, e, 3, n]
                plant_f[layout.X0, e, n] = _clip_wrap(v0, models[e, n, obound], wrap == 0)
                plant_f[layout.X0 + 1, e, n] = _clip_wrap(v1, models[e, n, obound + 1], wrap == 1)
                plant_f[layout.X0 + 2, e, n] = _clip_wrap(v2, models[e, n, obound + 2], wrap == 2)
                plant_f[layout.X0 + 3, e, n] = _clip_wrap(v3, models[e, n, obound + 3], wrap == 3)
                continue
            for i in range(nx):
                s = 0.0
                for j in range(nx):
                    aij = models[e, n, layout.M_A + nx * i + j]
                    if aij != 0.0:
                        s += aij * plant_f[layout.X0 + j, e, n]
                for j in range(nu):
                    bij = models[e, n, ob + nu * i + j]
                    if bij != 0.0:
                        s += bij * plant_f[u0 + j, e, n]
                if has_w:
                    s += w[row, e, i, n]
                lo, hi = -models[e, n, obound + i], models[e, n, obound + i]
                nxt[i] = lo if s < lo else (hi if s > hi else s)
            if wrap >= 0:
                nxt[wrap] = _mod(nxt[wrap] + np.pi, 2.0 * np.pi) - np.pi
            for i in range(nx):
                plant_f[layout.X0 + i, e, n] = nxt[i]


@njit(inline="always")
def _eta_each(plant_f, models, e, n, nx, nu):
    """Plant (e, n)'s eta = x'Qx + u'Ru and its controller's view's, with its own Q and R
    (the sums of [`cosim.kernels.plant.cost`][cosim.kernels.plant.cost], term for term).
    Inlined; called with the literal sizes of the cart-pole (4, 1), its loops unroll."""
    _, oq, orr, _, _, _, _ = layout.model_offsets(nx, nu)
    u0 = layout.X0 + 3 * nx
    ru = 0.0
    for i in range(nu):
        for j in range(nu):
            rij = models[e, n, orr + nu * i + j]
            if rij != 0.0:
                ru += rij * plant_f[u0 + i, e, n] * plant_f[u0 + j, e, n]
    for which in range(2):
        r0 = layout.X0 if which == 0 else layout.X0 + nx
        acc = 0.0
        for i in range(nx):
            s = 0.0
            for j in range(nx):
                qij = models[e, n, oq + nx * i + j]
                if qij != 0.0:
                    s += qij * plant_f[r0 + j, e, n]
            if i == 0:
                acc = plant_f[r0 + i, e, n] * s
            else:
                acc += plant_f[r0 + i, e, n] * s
        if which == 0:
            eta = acc + ru
            plant_f[layout.ETA, e, n] = eta
            plant_f[layout.COST, e, n] += eta
        else:
            plant_f[layout.ETAV, e, n] = acc + ru


@njit(cache=True)
def cost_each(plant_f, plant_bits, models, meter_i, hist, edges, table):
    """eta = x'Qx + u'Ru of every plant and of its controller's view with its own Q, R, and
    the failure tests with its own thresholds, summed as
    [`cosim.kernels.plant.cost`][cosim.kernels.plant.cost] does. The (Qx)_i loop is
    [`advance_each`][cosim.kernels.classes.advance_each]'s (Ax)_i loop written out again, as in
    cosim/kernels/plant.py and for its reason (a shared helper taking arrays measured slower).
    Both read the model in place (``models[e, n, i]``): a view per plant measured about 30 %
    slower. The cart-pole's sizes (4 states, 1 input) get the same body with its loops
    unrolled."""
    e_n, n_n = plant_f.shape[1], plant_f.shape[2]
    nx, nu = int(models[0, 0, layout.M_NX]), int(models[0, 0, layout.M_NU])
    _, _, _, _, _, _, ofail = layout.model_offsets(nx, nu)
    cartpole_sized = nx == 4 and nu == 1
    n_fail = int(models[0, 0, layout.M_NFAIL])
    nb = edges.size
    for e in range(e_n):
        for n in range(n_n):
            if cartpole_sized:
                _eta_each(plant_f, models, e, n, 4, 1)
            else:
                _eta_each(plant_f, models, e, n, nx, nu)
            # its class's exceedance counters
            own = layout.EXCEED0 + n_fail * (1 + int(models[e, n, ofail + 2 * n_fail]))
            for f in range(n_fail):
                state = layout.X0 + int(models[e, n, ofail + 2 * f])
                v = abs(plant_f[state, e, n])
                if v > models[e, n, ofail + 2 * f + 1]:
                    meter_i[e, layout.EXCEED0 + f] += 1
                    meter_i[e, own + f] += 1
                k = table[(plant_bits[state, e, n] & 0x7FFFFFFFFFFFFFFF) >> CELL_SHIFT]
                while k < nb and edges[k] <= v:
                    k += 1
                hist[f, k] += 1


@njit(cache=True)
def actuate_each(plant_f, delay_x, delay_i, t, delay, models, meter_f, meter_i, act_t):
    """(d >= 1) [`cosim.kernels.controller.actuate`][cosim.kernels.controller.actuate] with
    per-plant models (the same kernel: its model lookup is compiled per plant here)."""
    actuate(plant_f, delay_x, delay_i, t, delay, models, meter_f, meter_i, act_t)


@njit(cache=True)
def decide_each(plant_f, plant_i, delay_x, delay_i, t, delay, models, meter_f, meter_i):
    """[`cosim.kernels.controller.decide`][cosim.kernels.controller.decide] with per-plant
    models (the same kernel: its model lookup is compiled per plant here)."""
    decide(plant_f, plant_i, delay_x, delay_i, t, delay, models, meter_f, meter_i)


@njit(cache=True)
def enqueue_each(buffers, t, periods, noise, row, has_noise, lower, width, packet_bits):
    """[`cosim.kernels.buffers.enqueue`][cosim.kernels.buffers.enqueue] with per-plant sensor
    periods (plant (e, n) senses when t mod ``periods[e, n]`` is its phase) and packet sizes
    ``packet_bits[e, n]``."""
    plant_f, plant_i = buffers[0], buffers[1]
    e_n, n_n = plant_f.shape[1], plant_f.shape[2]
    for e in range(e_n):
        for n in range(n_n):
            if plant_i[layout.PHASE, e, n] == t % periods[e, n]:
                enqueue_plant(buffers, e, n, t, noise, row, has_noise, lower, width,
                              packet_bits[e, n])


@njit(cache=True)
def class_sinr(plant_f, plant_i, classes, db_sum, count):
    """After a sub-slot: each transmission's SINR in dB (``plant_f[SINR]``, the figure the
    medium kernels sum into the episode's ``SINR_DB_SUM``) added to its plant's class,
    ``db_sum[e, c]``, and counted in ``count[e, c]``."""
    e_n, n_n = plant_f.shape[1], plant_f.shape[2]
    for e in range(e_n):
        for n in range(n_n):
            if plant_i[layout.TX, e, n]:
                c = classes[e, n]
                db_sum[e, c] += 10.0 * math.log10(plant_f[layout.SINR, e, n])
                count[e, c] += 1
