"""The compiled work of each engine event, over the whole [episode, subnetwork] batch.

Every function here is one event's work (numba ``@njit(cache=True)``, no fastmath, so the
arithmetic is the IEEE sequence the numpy engine v1 did, operation for operation):

* :func:`advance`   plant:      x(t) = A x(t-1) + B u(t-1) + w(t-1), clipped (and wrapped)
* :func:`cost`      plant:      eta = x'Qx + u'Ru and the controller's view of it, with the
                    metrics of the sample (mean-cost sum, threshold exceedances, |x| and
                    |theta| histograms)
* :func:`enqueue`   sensors:    the due plants' noisy states into their FIFO buffers
* :func:`subslot`   radio:      SINR of the transmitting links (eq. (4)), Shannon rate,
                    buffer drain, the newest delivered packet into the controller's inbox,
                    the SINR metric; with ``owner >= 0`` (round robin) only that column works
* :func:`actuate`   controller: u = -K x~ from the queued decision (delay d >= 1)
* :func:`decide`    controller: the TTI's inbox into the delay queue (d >= 1) or straight
                    into the force (d = 0); the inbox is emptied

* :func:`ar1_gain`  channel:    the AR(1) fading step and the gains of a TTI (fading.py)

Differences from v1 that do not change a number: interference is summed transmitter by
transmitter in index order (v1: a BLAS product, whose order is its own); a buffer that does
not transmit is not touched (v1 re-derived its head bits, rounding included, every slot);
the histogram bin of |v| is a table lookup plus edge comparisons instead of a log10
(:func:`histogram_edges`: the same bins). tests/test_engine_v2.py checks every scheme against
v1.

State lives in a few packed arrays (fewer arguments: a numba call costs ~0.1 us per array
argument), indexed by the row constants below; :class:`cosim.engine.BatchState` owns them
and gives the rest of the code named views. Helpers that take arrays are written out inside
the kernels: a compiled call with array arguments pays reference counting on every call,
which per link or per plant cost more than the arithmetic.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# rows of the per-plant float array pf[row, e, n]
X0, U, ETA, ETAV, XV0, COST, GOT_X0, HEAD_BITS, SINR = 0, 4, 5, 6, 7, 11, 12, 16, 17
PF_ROWS = 18
# rows of the per-plant int array pi[row, e, n]
HEAD, COUNT, DROPPED, GENERATED, DELIVERED, GOT, GOT_TIME, PHASE, TX = range(9)
PI_ROWS = 9
# columns of the per-episode meters ef[e, col] (float) and ei[e, col] (int)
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


def histogram_edges(lo: float, hi: float, bins: int) -> np.ndarray:
    """Edges c_0 < ... < c_bins of the log10 histogram, so that the bin of |v| is the number
    of edges <= |v| (0: underflow, bins + 1: overflow), the same bin as
    clip(floor((log10|v| - lo) * bins / (hi - lo)), -1, bins) + 1 (:class:`cosim.metrics.
    LogHistogram`). c_k is the smallest double whose bin by that formula is >= k + 1: found
    from 10^(lo + k (hi - lo) / bins) by stepping ulps, so the two agree exactly (the formula
    is monotone in |v|)."""
    scale = bins / (hi - lo)

    def formula_bin(v: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            idx = np.floor((np.log10(np.abs(v)) - lo) * scale)
        return np.clip(idx, -1, bins).astype(np.int64) + 1

    k = np.arange(bins + 1)
    c = 10.0 ** (lo + k / scale)
    for _ in range(64):  # a few ulps at most; bounded for safety
        low = formula_bin(c) >= k + 1
        c = np.where(low, np.nextafter(c, 0.0), c)
        if not low.any():
            break
    for _ in range(64):
        high = formula_bin(c) < k + 1
        c = np.where(high, np.nextafter(c, np.inf), c)
        if not high.any():
            break
    return c


CELL_SHIFT = 46  # a cell: the sign-less bit pattern >> 46 (11 exponent + 6 mantissa bits)


def histogram_table(edges: np.ndarray) -> np.ndarray:
    """For each cell of doubles sharing their top 17 magnitude bits (1/64 of an octave),
    the bin of its smallest value: with :func:`_bin` the bin of |v| is one table lookup and
    a comparison or two against the edges, no log10 (the issue: "no log10 per element")."""
    lows = (np.arange(1 << (63 - CELL_SHIFT), dtype=np.int64) << CELL_SHIFT).view(np.float64)
    return np.searchsorted(edges, lows, side="right").astype(np.int32)


@njit(cache=True, inline="always")
def _bin(edges, table, a, bits):
    """Number of edges <= a = |v| (``bits``: the int64 pattern of v): the table's bin of a's
    cell, moved up past the edges inside the cell."""
    k = table[(bits & 0x7FFFFFFFFFFFFFFF) >> CELL_SHIFT]
    while k < edges.size and edges[k] <= a:
        k += 1
    return k


@njit(cache=True)
def hist_bins(edges, table, v):
    """Bins of the values ``v`` (1-D float64) by :func:`_bin` (for tests)."""
    out = np.empty(v.size, dtype=np.int64)
    vb = v.view(np.int64)
    for i in range(v.size):
        out[i] = _bin(edges, table, abs(v[i]), vb[i])
    return out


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
def advance(pf, model, w, row, has_w):
    """x <- A x + B u + w over the batch (w[row, e, :, n]: a step-major noise chunk),
    each component clipped to its bound; the pole angle wrapped into [-pi, pi) if asked
    (:func:`cosim.plant.step`: the same terms added in the same order, zero entries skipped).
    Loops run over the subnetworks of an episode innermost (independent sums: SIMD)."""
    e_n, n_n = pf.shape[1], pf.shape[2]
    wrap = model[M_WRAP] != 0.0
    nxt = np.empty((4, n_n))
    for e in range(e_n):
        for i in range(4):
            s = nxt[i]
            s[:] = 0.0
            for j in range(4):
                aij = model[M_A + 4 * i + j]
                if aij != 0.0:
                    xj = pf[X0 + j, e]
                    for n in range(n_n):
                        s[n] += aij * xj[n]
            bi = model[M_B + i]
            if bi != 0.0:
                u = pf[U, e]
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
            pf[X0 + i, e, :] = nxt[i]


@njit(cache=True)
def cost(pf, pfb, model, ei, hist, edges, table):
    """eta = x'Qx + u'Ru of every plant and of the controller's view, accumulated into the
    mean-cost sum; exceedance counts and the |x| / |theta| histograms of the sample
    (``pfb``: pf viewed as int64, for the bins: :func:`_bin`, written out here).

    x'Qx as :func:`cosim.plant.lqr_cost` sums it: (Qx)_i over the nonzero Q entries, then
    sum_i x_i (Qx)_i in order. Helpers taking arrays are written out by hand in the kernels
    (a numba call with array arguments costs reference counting per call)."""
    e_n, n_n = pf.shape[1], pf.shape[2]
    r = model[M_R]
    xthr, ththr = model[M_XTHR], model[M_THTHR]
    nb = edges.size
    acc = np.empty(n_n)
    s = np.empty(n_n)
    for e in range(e_n):
        u = pf[U, e]
        for which in range(2):  # the plant's state, then the controller's view of it
            row = X0 if which == 0 else XV0
            for i in range(4):
                s[:] = 0.0
                for j in range(4):
                    qij = model[M_Q + 4 * i + j]
                    if qij != 0.0:
                        xj = pf[row + j, e]
                        for n in range(n_n):
                            s[n] += qij * xj[n]
                xi = pf[row + i, e]
                if i == 0:
                    for n in range(n_n):
                        acc[n] = xi[n] * s[n]
                else:
                    for n in range(n_n):
                        acc[n] += xi[n] * s[n]
            if which == 0:
                for n in range(n_n):
                    eta = acc[n] + r * u[n] * u[n]
                    pf[ETA, e, n] = eta
                    pf[COST, e, n] += eta
            else:
                for n in range(n_n):
                    pf[ETAV, e, n] = acc[n] + r * u[n] * u[n]
        ex, et = 0, 0
        for n in range(n_n):
            cart = abs(pf[X0, e, n])
            theta = abs(pf[X0 + 2, e, n])
            if cart > xthr:
                ex += 1
            if theta > ththr:
                et += 1
            k = table[(pfb[X0, e, n] & 0x7FFFFFFFFFFFFFFF) >> CELL_SHIFT]
            while k < nb and edges[k] <= cart:
                k += 1
            hist[0, k] += 1
            k = table[(pfb[X0 + 2, e, n] & 0x7FFFFFFFFFFFFFFF) >> CELL_SHIFT]
            while k < nb and edges[k] <= theta:
                k += 1
            hist[1, k] += 1
        ei[e, EXCEED_X] += ex
        ei[e, EXCEED_THETA] += et


@njit(cache=True)
def enqueue(pf, pi, nonempty, ring, ring_t, t, period, noise, row, has_noise, lower, width,
            packet_bits):
    """Sensors whose phase is t mod period add x(t) (+ measurement noise lower + width u,
    u = noise[row, e, i, n] the generator's raw U[0, 1) draw) to their buffer;
    a full buffer first drops its oldest packet (:meth:`cosim.buffers.PacketBuffers.enqueue`)."""
    e_n, n_n = pf.shape[1], pf.shape[2]
    cap = ring.shape[2]
    off = t % period
    for e in range(e_n):
        for n in range(n_n):
            if pi[PHASE, e, n] != off:
                continue
            count = pi[COUNT, e, n]
            if count == cap:
                pi[DROPPED, e, n] += 1
                head = pi[HEAD, e, n] + 1
                pi[HEAD, e, n] = 0 if head == cap else head
                count -= 1
                pf[HEAD_BITS, e, n] = packet_bits
            elif count == 0:
                pf[HEAD_BITS, e, n] = packet_bits
            tail = pi[HEAD, e, n] + count
            if tail >= cap:
                tail -= cap
            for i in range(4):
                v = pf[X0 + i, e, n]
                if has_noise:
                    v = v + (lower + width * noise[row, e, i, n])
                ring[e, n, tail, i] = v
            ring_t[e, n, tail] = t
            pi[COUNT, e, n] = count + 1
            pi[GENERATED, e, n] += 1
            nonempty[e, n] = True


@njit(cache=True)
def subslot(pf, pi, nonempty, ring, ring_t, gain, power, active, isolated, owner, radio,
            ef, ei):
    """One (sub-)slot of the shared band: who transmits (``active`` with data; only column
    ``owner`` if >= 0: round robin, one transmitter, so nobody interferes), their SINR
    p g_nn / (sum_{m != n} p_m g_mn + sigma^2) (eq. (4); noise only if ``isolated``), the
    Shannon rate over the slot duration, the buffer drain (oldest packet first; the newest
    completed packet's state into the controller's inbox:
    :meth:`cosim.buffers.PacketBuffers.transmit` for the transmitting buffers), and the SINR
    (dB) metric. pi[TX] / pf[SINR] say who transmitted and at what SINR (observers)."""
    e_n, n_n = pf.shape[1], pf.shape[2]
    noise_mw, bw, dur, pbits = radio[R_NOISE], radio[R_BW], radio[R_DUR], radio[R_BITS]
    cap = ring.shape[2]
    n_lo, n_hi = (owner, owner + 1) if owner >= 0 else (0, n_n)
    interfere = not isolated and owner < 0
    rec = np.empty(n_n)
    idx = np.empty(n_n, dtype=np.int64)
    bits_a = np.empty(n_n)
    pi[TX, :, :] = 0
    for e in range(e_n):
        for n in range(n_lo, n_hi):
            if active[e, n] and nonempty[e, n]:
                pi[TX, e, n] = 1
        if interfere:
            rec[:] = 0.0
            for m in range(n_n):  # received[n] = sum_m p_m g_mn, transmitters in order
                if pi[TX, e, m]:
                    p = power[e, m]
                    for n in range(n_n):
                        rec[n] += p * gain[e, m, n]
        sdb, cnt = 0.0, 0
        for n in range(n_lo, n_hi):
            if not pi[TX, e, n]:
                continue
            signal = power[e, n] * gain[e, n, n]
            if interfere:
                sinr = signal / (max(rec[n] - signal, 0.0) + noise_mw)
            else:
                sinr = signal / noise_mw
            pf[SINR, e, n] = sinr
            idx[cnt] = n
            cnt += 1
        for k in range(cnt):  # the transcendental calls in one tight loop
            sinr = pf[SINR, e, idx[k]]
            sdb += 10.0 * math.log10(sinr)
            bits_a[k] = bw * math.log2(1.0 + sinr) * dur
        for k in range(cnt):  # drain rate x duration bits, oldest packet first
            n = idx[k]
            bits = bits_a[k]
            count = pi[COUNT, e, n]
            backlog = pf[HEAD_BITS, e, n] + (count - 1) * pbits
            left = backlog - min(bits, backlog)
            remaining = 0
            if left > 1e-9 * pbits:  # packets still (partly) queued, with a rounding margin
                remaining = int(math.ceil(left / pbits - 1e-9))
            done = count - remaining
            if done != 0:
                head = pi[HEAD, e, n]
                newest = head + done - 1  # < 2 cap: a wrap is one subtraction
                if newest >= cap:
                    newest -= cap
                pi[GOT, e, n] = 1
                for i in range(4):
                    pf[GOT_X0 + i, e, n] = ring[e, n, newest, i]
                pi[GOT_TIME, e, n] = ring_t[e, n, newest]
                head += done
                pi[HEAD, e, n] = head - cap if head >= cap else head
                pi[DELIVERED, e, n] += done
            pi[COUNT, e, n] = remaining
            pf[HEAD_BITS, e, n] = left - (remaining - 1) * pbits if remaining > 0 else pbits
            nonempty[e, n] = remaining > 0
        ef[e, SINR_DB_SUM] += sdb
        ei[e, TX_COUNT] += cnt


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
