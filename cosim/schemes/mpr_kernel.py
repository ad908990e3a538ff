"""The MPR projected-Newton solver compiled per problem (numba), on the active set only.

Same problem, method and stopping rules as
[`cosim.schemes.mpr_solver.solve`][cosim.schemes.mpr_solver.solve] (read its module docstring for
the maths); the numpy version there stays the reference. Working per problem lets the solver shrink
every matrix to the k sensors of the active set A (k^3 work instead of N^3) and lets each problem
stop on its own, which is what makes re-solving every TTI affordable when the fading moves
(``channel.fading_model: ar1``).

The Hessian is assembled as (with V = diag(v), W = diag(w), D = I - pi)

    H = D' V D + pi' W pi - diag(pi' w)
      = V - V pi - pi' V + pi' (V + W) pi - diag(pi' w),

one k x k x k product instead of two.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _objective(q, c, d, noise, price, p, inr, s):
    """F(q) = sum_i log ln(1 + SINR_i) on the compacted problem (``noise[i]``: receiver i's
    noise, plus what it hears from outside the problem on the sparse medium), minus
    sum_i price[i] p_i (the interference it causes outside, priced; 0 on the dense medium);
    fills p, inr, s."""
    k = q.size
    for i in range(k):
        p[i] = math.exp(q[i])
    f = 0.0
    for i in range(k):
        acc = noise[i]
        for j in range(k):
            acc += c[i, j] * p[j]
        inr[i] = acc
        s[i] = p[i] * d[i] / acc
        f += math.log(math.log1p(s[i]))
    for i in range(k):
        f -= price[i] * p[i]
    return f


@njit(cache=True)
def _solve_linear(m, b, x):
    """Gaussian elimination with partial pivoting of m x = b (m, b overwritten); False if
    the system is singular or not finite."""
    k = b.size
    for col in range(k):
        piv = col
        best = abs(m[col, col])
        for r in range(col + 1, k):
            if abs(m[r, col]) > best:
                best, piv = abs(m[r, col]), r
        if not best > 0.0 or not math.isfinite(best):
            return False
        if piv != col:
            for j in range(k):
                m[col, j], m[piv, j] = m[piv, j], m[col, j]
            b[col], b[piv] = b[piv], b[col]
        inv = 1.0 / m[col, col]
        for r in range(col + 1, k):
            fac = m[r, col] * inv
            if fac != 0.0:
                for j in range(col, k):
                    m[r, j] -= fac * m[col, j]
                b[r] -= fac * b[col]
    for r in range(k - 1, -1, -1):
        acc = b[r]
        for j in range(r + 1, k):
            acc -= m[r, j] * x[j]
        x[r] = acc / m[r, r]
    return True


@njit(cache=True)
def _solve_one(c, d, noise, price, q, rules, best_q):
    """Projected Newton on one compacted problem from q (overwritten). Returns (F, iterations,
    converged); the best feasible point met is left in best_q. ``rules`` = (lo, hi, grad_tol,
    max_iter, armijo, max_backtracks, damping): the log-power bounds and the stopping rules of
    [`SolverSettings`][cosim.schemes.mpr_solver.SolverSettings]."""
    lo, hi, grad_tol, max_iter, armijo, max_backtracks, damping = rules
    k = q.size
    p, inr, s = np.empty(k), np.empty(k), np.empty(k)
    pi = np.empty((k, k))
    w, v, piw, grad = np.empty(k), np.empty(k), np.empty(k), np.empty(k)
    h = np.empty((k, k))
    m = np.empty((k, k))
    rhs, step, cand = np.empty(k), np.empty(k), np.empty(k)
    cp, cinr, cs = np.empty(k), np.empty(k), np.empty(k)
    free = np.empty(k, dtype=np.bool_)
    eps = 1e-9 * max(1.0, hi - lo)
    best_f = -np.inf
    iters = 0
    converged = False
    for i in range(k):
        q[i] = min(max(q[i], lo), hi)
    while True:
        f = _objective(q, c, d, noise, price, p, inr, s)
        ok = math.isfinite(f)
        for i in range(k):
            for j in range(k):
                pi[i, j] = c[i, j] * p[j] / inr[i]
            ln1p = math.log1p(s[i])
            sig = s[i] / (1.0 + s[i])
            w[i] = sig / ln1p  # h'(y)
            v[i] = sig * (1.0 - sig) / ln1p - w[i] * w[i]  # h''(y)
        pg = 0.0
        for j in range(k):
            acc = 0.0
            for i in range(k):
                acc += w[i] * pi[i, j]
            piw[j] = acc
            grad[j] = w[j] - acc - price[j] * p[j]
            if not math.isfinite(grad[j]):
                ok = False
            pg = max(pg, abs(min(max(q[j] + grad[j], lo), hi) - q[j]))
        if ok and f > best_f:
            best_f = f
            for i in range(k):  # element by element (no array-to-slice copy: cold compile)
                best_q[i] = q[i]
        if not ok:
            break
        if pg <= grad_tol:
            converged = True
            break
        if iters >= max_iter:
            break
        iters += 1
        # Hessian H = V - V pi - pi'V + pi'(V + W) pi - diag(pi'w)   (module docstring)
        for a in range(k):
            for b in range(a, k):
                acc = 0.0
                for i in range(k):
                    acc += pi[i, a] * (v[i] + w[i]) * pi[i, b]
                acc -= v[a] * pi[a, b] + pi[b, a] * v[b]
                if a == b:
                    acc += v[a] - piw[a] - price[a] * p[a]
                h[a, b] = acc
                h[b, a] = acc
        # free variables: not held at a bound by an outward-pointing gradient
        for i in range(k):
            held = (q[i] >= hi - eps and grad[i] > 0) or (q[i] <= lo + eps and grad[i] < 0)
            free[i] = not held
        dmax = 0.0
        for i in range(k):
            if free[i]:
                dmax = max(dmax, abs(h[i, i]))
        mu = damping * (1.0 + dmax)
        for i in range(k):
            for j in range(k):
                m[i, j] = -h[i, j] if (free[i] and free[j]) else 0.0
            m[i, i] += mu if free[i] else 1.0
            rhs[i] = grad[i] if free[i] else 0.0
            cand[i] = rhs[i]  # solve overwrites its right-hand side
        solved = _solve_linear(m, cand, step)
        descent = 0.0
        if solved:
            for i in range(k):
                if not math.isfinite(step[i]):
                    solved = False
                descent += step[i] * rhs[i]
        if not solved or not descent > 0.0:
            for i in range(k):  # fall back to the gradient direction
                step[i] = rhs[i]
        # Armijo backtracking along the projection arc q(t) = clip(q + t d)
        t = 1.0
        accepted = False
        for _ in range(max_backtracks):
            lin = 0.0
            for i in range(k):
                cand[i] = min(max(q[i] + t * step[i], lo), hi)
                lin += grad[i] * (cand[i] - q[i])
            fc = _objective(cand, c, d, noise, price, cp, cinr, cs)
            if math.isfinite(fc) and fc >= f + armijo * max(lin, 0.0) and fc >= f:
                accepted = True
                break
            t *= 0.5
        if not accepted:
            break  # a stalled line search cannot improve further
        for i in range(k):
            q[i] = cand[i]
    return best_f, iters, converged


@njit(cache=True)
def solve_batch(cross_t, direct, active, noise, q0, rules):
    """Solve every problem e of the batch on its active set; returns (q, F, iterations,
    converged) shaped like [`SolveResult`][cosim.schemes.mpr_solver.SolveResult]'s fields.
    ``rules`` as in ``_solve_one``."""
    n_prob, n = active.shape
    q_out = q0.copy()
    f_out = np.zeros(n_prob)
    it_out = np.zeros(n_prob, dtype=np.int64)
    conv = np.ones(n_prob, dtype=np.bool_)
    idx = np.empty(n, dtype=np.int64)
    for e in range(n_prob):
        k = 0
        for j in range(n):
            if active[e, j]:
                idx[k] = j
                k += 1
        if k == 0:
            continue  # nothing to choose: F = 0, converged
        c = np.empty((k, k))
        d = np.empty(k)
        q = np.empty(k)
        for a in range(k):
            d[a] = direct[e, idx[a]]
            q[a] = q0[e, idx[a]]
            for b in range(k):
                c[a, b] = cross_t[e, idx[a], idx[b]]
        best_q = q.copy()
        f, iters, ok = _solve_one(c, d, np.full(k, noise), np.zeros(k), q, rules, best_q)
        for a in range(k):
            q_out[e, idx[a]] = best_q[a]
        f_out[e], it_out[e], conv[e] = f, iters, ok
    return q_out, f_out, it_out, conv


@njit(inline="always")
def _grow(gain, index, e, seed, size, placed, queue, key):
    """The neighbourhood of ``seed`` in episode e: breadth first through the kept links, each
    receiver's interferers strongest first, the subnetworks not yet ``placed``, until ``size``
    are in ``queue``; returns how many are (placed as they join)."""
    s_n = index.shape[2]
    placed[seed] = True
    queue[0], head, tail = seed, 0, 1
    while head < tail and tail < size:
        u = queue[head]
        head += 1
        for j in range(1, s_n):
            key[j - 1] = -gain[e, u, j] if index[e, u, j] >= 0 else np.inf
        for t in np.argsort(key[:s_n - 1], kind="mergesort"):
            v = index[e, u, t + 1]
            if v >= 0 and not placed[v] and tail < size:
                placed[v] = True
                queue[tail] = v
                tail += 1
    return tail


@njit(cache=True)
def neighbourhoods(gain, index, size):
    """The interference neighbourhoods of each episode on the sparse medium: from the lowest
    subnetwork not yet placed, breadth first through the kept links (each receiver's
    interferers strongest first, ``gain[e, n, j]``), until ``size`` are placed; then the next
    (``_grow``). ``members[e, bounds[e, c]:bounds[e, c + 1]]``
    (increasing) are neighbourhood c of ``count[e]``. With size >= N and every link kept: one
    neighbourhood of all N."""
    e_n, n_n, s_n = index.shape
    members = np.empty((e_n, n_n), dtype=np.int64)
    bounds = np.zeros((e_n, n_n + 1), dtype=np.int64)
    count = np.zeros(e_n, dtype=np.int64)
    placed = np.empty(n_n, dtype=np.bool_)
    queue = np.empty(n_n, dtype=np.int64)
    key = np.empty(max(s_n - 1, 1))
    for e in range(e_n):
        placed[:] = False
        c = 0
        for seed in range(n_n):
            if not placed[seed]:
                start = bounds[e, c]
                tail = _grow(gain, index, e, seed, size, placed, queue, key)
                members[e, start:start + tail] = np.sort(queue[:tail])
                c += 1
                bounds[e, c] = start + tail
        count[e] = c
    return members, bounds, count


@njit(cache=True)
def solve_neighbourhoods(gain, index, dropped, active, q0, hood, outs, noise_mw, rules):
    """MPR within each interference neighbourhood on the sparse medium (docs/mpr.md#sparse):
    for each neighbourhood of ``hood`` = (members, bounds, count) of
    [`neighbourhoods`][cosim.schemes.mpr_kernel.neighbourhoods], the problem of its active
    sensors, with the kept links between them as its interference (``gain[e, n, j]`` from
    ``index[e, n, j]``) and, added to each receiver's noise, what it hears from outside at the
    warm start's powers p_m = e^(q0[e, m]): its kept links from active sensors of other
    neighbourhoods plus pbar D_n (pbar the mean over the N sensors of those powers, the
    background of the sparse medium). The interference a member causes outside is priced as
    in Huang, Berry and Honig (IEEE JSAC 24(5), 2006, eq. (6)): receiver r announces
    pi_r = -dU_r / dI_r = h'(y_r) / I_r at the warm start (U_r = log ln(1 + SINR_r), h' as in
    the solver), and member a's objective loses p_a t_a, t_a = sum_{r outside, keeping a}
    pi_r g_ar + (1 / N) sum_r pi_r D_r (its share of every background), through the kept
    links of ``outs`` = (start, rx, slot) of
    [`cosim.kernels.subband_sparse.out_lists`][cosim.kernels.subband_sparse.out_lists]. The
    neighbourhoods are solved independently (Jacobi: the outside at ``q0``). One
    neighbourhood of every subnetwork with nothing dropped: no outside, no price, the dense
    problem. Returns (q, iterations, converged, solves) per episode."""
    members, bounds, count = hood
    start, rx, slot = outs
    e_n, n_n, s_n = index.shape
    q_out = q0.copy()
    it_out = np.zeros(e_n, dtype=np.int64)
    conv = np.ones(e_n, dtype=np.bool_)
    solves = np.zeros(e_n, dtype=np.int64)
    where = np.full(n_n, -1, dtype=np.int64)
    group = np.empty(n_n, dtype=np.int64)
    idx = np.empty(n_n, dtype=np.int64)
    pi = np.zeros(n_n)
    for e in range(e_n):
        pbar = 0.0
        for m in range(n_n):
            if active[e, m]:
                pbar += math.exp(q0[e, m])
        pbar /= n_n
        for c in range(count[e]):
            for t in range(bounds[e, c], bounds[e, c + 1]):
                group[members[e, t]] = c
        shared = 0.0  # (1 / N) sum_r pi_r D_r: every sensor's price for the backgrounds
        for r in range(n_n):  # the prices at the warm start (the sparse medium's SINR)
            pi[r] = 0.0
            if not active[e, r]:
                continue
            inr = noise_mw + pbar * dropped[e, r]
            for j in range(1, s_n):
                m = index[e, r, j]
                if m >= 0 and active[e, m]:
                    inr += math.exp(q0[e, m]) * gain[e, r, j]
            sinr = math.exp(q0[e, r]) * gain[e, r, 0] / inr
            ln1p = math.log1p(sinr)
            pi[r] = sinr / (1.0 + sinr) / ln1p / inr  # h'(y_r) / I_r
            shared += pi[r] * dropped[e, r]
        shared /= n_n
        for c in range(count[e]):
            k = 0
            for t in range(bounds[e, c], bounds[e, c + 1]):
                m = members[e, t]
                if active[e, m]:
                    idx[k] = m
                    where[m] = k
                    k += 1
            if k == 0:
                continue
            cm = np.zeros((k, k))
            d = np.empty(k)
            q = np.empty(k)
            nz = np.empty(k)
            price = np.empty(k)
            for a in range(k):
                n = idx[a]
                d[a] = gain[e, n, 0]
                q[a] = q0[e, n]
                outside = pbar * dropped[e, n]
                for j in range(1, s_n):
                    m = index[e, n, j]
                    if m >= 0 and active[e, m]:
                        if where[m] >= 0:
                            cm[a, where[m]] = gain[e, n, j]
                        else:
                            outside += math.exp(q0[e, m]) * gain[e, n, j]
                nz[a] = noise_mw + outside
                cost = shared
                for t in range(start[e, n], start[e, n + 1]):
                    r = rx[e, t]
                    if group[r] != c:
                        cost += pi[r] * gain[e, r, slot[e, t]]
                price[a] = cost
            best_q = q.copy()
            _, iters, ok = _solve_one(cm, d, nz, price, q, rules, best_q)
            for a in range(k):
                q_out[e, idx[a]] = best_q[a]
                where[idx[a]] = -1
            it_out[e] += iters
            conv[e] = conv[e] and ok
            solves[e] += 1
    return q_out, it_out, conv, solves
