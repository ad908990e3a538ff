"""The controller's events: u = -K x~ (paper eq. (2)) from the newest delivered state, at once
(delay 0) or from the delay queue (delay d >= 1); the age metric of each new force.
"""

from __future__ import annotations

from numba import njit

from cosim.kernels.layout import AGE_SUM, GOT, GOT_TIME, GOT_X0, M_FORCE, M_K, UPDATES, XV0, U


@njit(cache=True)
def _act(pf, model, ef, ei, got, got_x, got_t, t):
    """Force from the decisions in ``got``/``got_x``/``got_t`` (x~ copied into pf[XV]), ages."""
    e_n, n_n = pf.shape[1], pf.shape[2]
    bound = model[M_FORCE]
    for e in range(e_n):
        age, upd = 0, 0
        for n in range(n_n):
            if got[e, n]:
                for i in range(4):
                    pf[XV0 + i, e, n] = got_x[i, e, n]
                u = 0.0  # u = -K x~ clipped (cosim.plant.control_force)
                for j in range(4):
                    u -= model[M_K + j] * got_x[j, e, n]
                u = -bound if u < -bound else (bound if u > bound else u)
                pf[U, e, n] = u
                age += t - got_t[e, n]
                upd += 1
        ef[e, AGE_SUM] += age
        ei[e, UPDATES] += upd


@njit(cache=True)
def actuate(pf, q_x, q_i, t, delay, model, ef, ei):
    """(d >= 1) At t the decision of TTI t - d (queue slot t mod d) sets the force."""
    k = t % delay
    _act(pf, model, ef, ei, q_i[k, 0], q_x[k], q_i[k, 1], t)


@njit(cache=True)
def decide(pf, pi, q_x, q_i, t, delay, model, ef, ei):
    """After TTI t: its inbox waits d ms in queue slot t mod d (d >= 1) or, with d = 0,
    sets the force at once; then the inbox is emptied."""
    if delay == 0:
        _act(pf, model, ef, ei, pi[GOT], pf[GOT_X0:GOT_X0 + 4], pi[GOT_TIME], t)
    else:
        k = t % delay
        q_x[k, :, :, :] = pf[GOT_X0:GOT_X0 + 4]
        q_i[k, 0] = pi[GOT]
        q_i[k, 1] = pi[GOT_TIME]
    pi[GOT, :, :] = 0
