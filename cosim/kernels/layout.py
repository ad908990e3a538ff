"""The packed state the kernels work on: row and column constants of the per-plant float
and int arrays, the per-episode meters, and the packed model and radio vectors.

State lives in a few packed arrays (fewer arguments: a numba call costs ~0.1 us per array
argument); [`cosim.engine.BatchState`][cosim.engine.BatchState] owns them and gives the rest of the
code named views.
"""

from __future__ import annotations

import numpy as np

# rows of the per-plant float array plant_f[row, e, n]: the state x (X0..X0+3: cart position,
# velocity, pole angle, angular velocity), the force U, the cost ETA and the controller's view
# of it ETAV, the controller's newest state XV0..XV0+3, the mean-cost sum COST, the inbox
# GOT_X0..GOT_X0+3 (newest delivered state), the head packet's bits left, the last SINR, and
# (finite-blocklength link only, cosim/kernels/link.py) what the partly sent head packet has
# had in earlier (sub-)slots: channel uses ACC_N, information sum n C ACC_I, dispersion sum
# n V ACC_W (read only while HEAD_BITS < the packet's bits)
X0, U, ETA, ETAV, XV0, COST, GOT_X0, HEAD_BITS, SINR = 0, 4, 5, 6, 7, 11, 12, 16, 17
ACC_N, ACC_I, ACC_W = 18, 19, 20
PLANT_F_ROWS = 21
# rows of the per-plant int array plant_i[row, e, n]: buffer head index and packet count,
# packets dropped / generated / delivered, inbox flag GOT and its sampling time, sensing
# phase, TX (transmitted in the last sub-slot), LOST (finite blocklength: a packet was not
# decoded since the engine last cleared it, once per TTI for a scheme that reads feedback)
HEAD, COUNT, DROPPED, GENERATED, DELIVERED, GOT, GOT_TIME, PHASE, TX, LOST = range(10)
PLANT_I_ROWS = 10
# columns of the per-episode meters meter_f[e, col] (float) and meter_i[e, col] (int)
SINR_DB_SUM, AGE_SUM = 0, 1
EXCEED_X, EXCEED_THETA, TX_COUNT, UPDATES = 0, 1, 2, 3
# the packed model vector
M_A, M_B, M_Q, M_R, M_K, M_BOUND, M_FORCE, M_WRAP, M_XTHR, M_THTHR = (
    0, 16, 20, 36, 37, 41, 45, 46, 47, 48)
MODEL_LEN = 49
# the packed radio vector
R_NOISE, R_BW, R_DUR, R_BITS = range(4)


def pack_model(model, x_threshold: float, theta_threshold: float) -> np.ndarray:
    """The plant model and the failure thresholds as one float vector (kernel argument)."""
    v = np.zeros(MODEL_LEN)
    v[M_A:M_A + 16] = np.asarray(model.A, float).ravel()
    v[M_B:M_B + 4] = model.B
    v[M_Q:M_Q + 16] = np.asarray(model.Q, float).ravel()
    v[M_R] = model.R
    v[M_K:M_K + 4] = model.K
    v[M_BOUND:M_BOUND + 4] = model.state_bound
    v[M_FORCE] = model.force_bound
    v[M_WRAP] = 1.0 if model.wrap_angle else 0.0
    v[M_XTHR] = x_threshold
    v[M_THTHR] = theta_threshold
    return v
