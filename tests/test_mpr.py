"""The max-product-rate scheme: its optimiser against an independent reference, the
N = 1 and degenerate cases, the fallback path, caching and reproducibility."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from cosim import simulate
from cosim.episodes import draw_setup
from cosim.medium import RadioMedium
from cosim.radio import noise_power_mw
from cosim.schemes import SlotView, make_scheme
from cosim.schemes.mpr_solver import (
    SolverSettings,
    cross_gain_t,
    log_rate_sum,
    solve,
    solve_compiled,
)
from tests.conftest import small

SOLVERS = pytest.mark.parametrize("solver", [solve, solve_compiled], ids=["numpy", "compiled"])
BANDWIDTH = 3e6  # Table I
NOISE = noise_power_mw(BANDWIDTH, 10.0, 290.0)  # Table I: NF 10 dB, 290 K


def reference_objective(p: np.ndarray, g: np.ndarray) -> np.ndarray:
    """sum_n log(B log2(1 + SINR_n)) written out plainly for powers ``p[k, n]`` (eq. (5))."""
    rx = p @ g  # rx[k, n] = sum_m p_m g_mn
    signal = p * np.diag(g)
    rate = BANDWIDTH * np.log2(1.0 + signal / (rx - signal + NOISE))
    return np.sum(np.log(rate), axis=1)


def reference_optimum(g: np.ndarray, lo: float, hi: float, starts: int,
                      rng: np.random.Generator) -> float:
    """Best objective of SLSQP in the *linear* power domain from ``starts`` random starts
    (log-uniform in the box, plus all-at-Pmax), with a finite-difference gradient."""
    n = g.shape[0]
    h = 1e-7 * hi

    def neg(x: np.ndarray) -> float:
        return -float(reference_objective(x[None], g)[0])

    def jac(x: np.ndarray) -> np.ndarray:
        up = np.minimum(x + h, hi)
        dn = np.maximum(x - h, lo)
        pts = np.concatenate([np.where(np.eye(n, dtype=bool), up, x),
                              np.where(np.eye(n, dtype=bool), dn, x)])
        f = reference_objective(pts, g)
        return -(f[:n] - f[n:]) / (up - dn)

    best = -np.inf
    for s in range(starts):
        x0 = np.full(n, hi) if s == 0 else np.exp(rng.uniform(np.log(lo), np.log(hi), n))
        r = minimize(neg, x0, jac=jac, method="SLSQP", bounds=[(lo, hi)] * n,
                     options={"ftol": 1e-12, "maxiter": 500})
        best = max(best, -r.fun)
    return best


def deployments() -> list[tuple[str, np.ndarray, float]]:
    """64 problems, 16 each for N = 2, 3, 5, 10: cosim deployments at the paper's density
    (30 per 400 m^2), all at p_lo = -40 dBm, and random strong-interference gain matrices
    with a high lower bound p_lo = -6 dBm so that both bounds bind."""
    out = []
    rng = np.random.default_rng(20240)
    for n in (2, 3, 5, 10):
        side = max(9.0, float(np.sqrt(n * 400 / 30)))
        sc = small(f"deployment.subnetworks={n}", f"deployment.area_m=[{side}, {side}]")
        for e, g in enumerate(draw_setup(sc, 7, range(10)).gain):
            out.append((f"N={n} deployment {e}", g, 1e-4))
        for e in range(6):
            g = 10 ** rng.uniform(-9.0, -6.0, (n, n))
            np.fill_diagonal(g, 10 ** rng.uniform(-7.5, -6.0, n))
            out.append((f"N={n} random {e}", g, 10 ** -0.6))
    return out


@SOLVERS
def test_optimum_matches_multistart_reference(solver):
    problems = deployments()
    assert len(problems) >= 50
    # all problems of one N in one batched call, as inside the simulator
    rng = np.random.default_rng(1)
    gaps, at_lo, at_hi = [], 0, 0
    for n in (2, 3, 5, 10):
        group = [p for p in problems if p[1].shape[0] == n]
        gain = np.stack([g for _, g, _ in group])
        for lo in {lo for _, _, lo in group}:
            sel = [i for i, p in enumerate(group) if p[2] == lo]
            gs = gain[sel]
            act = np.ones((len(sel), n), dtype=bool)
            res = solver(cross_gain_t(gs), np.diagonal(gs, axis1=1, axis2=2).copy(), act,
                        NOISE, np.zeros((len(sel), n)), SolverSettings(lo, 1.0))
            assert res.converged.all()
            p = np.exp(res.q)
            assert np.all(p >= lo * (1 - 1e-12)) and np.all(p <= 1.0 + 1e-12)
            at_lo += int(np.sum(p <= lo * (1 + 1e-9)))
            at_hi += int(np.sum(p >= 1.0 - 1e-9))
            mine = log_rate_sum(p, gs, act, NOISE, BANDWIDTH)
            for i, g in enumerate(gs):
                best = reference_optimum(g, lo, 1.0, 4 if n < 10 else 3, rng)
                gap = (best - mine[i]) / abs(best)
                gaps.append(gap)
                assert gap <= 1e-3, (group[sel[i]][0], mine[i], best)
    assert len(gaps) >= 50
    # the box is exercised on both sides; the optimum is in fact far tighter than 1e-3
    assert at_lo > 0 and at_hi > 0
    assert max(gaps) < 1e-9
    print(f"MPR vs reference on {len(gaps)} problems: worst relative gap {max(gaps):.2e}, "
          f"best {min(gaps):.2e}")


@SOLVERS
def test_exhaustive_grid_for_two_links(solver):
    """N = 2: no point of a fine log-power grid beats the solver."""
    sc = small("deployment.subnetworks=2", "deployment.area_m=[9, 9]")
    gains = draw_setup(sc, 3, range(5)).gain
    lo = 1e-4
    axis = np.exp(np.linspace(np.log(lo), 0.0, 400))
    grid = np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1).reshape(-1, 2)
    act = np.ones((5, 2), dtype=bool)
    res = solver(cross_gain_t(gains), np.diagonal(gains, axis1=1, axis2=2).copy(), act, NOISE,
                np.zeros((5, 2)), SolverSettings(lo, 1.0))
    mine = log_rate_sum(np.exp(res.q), gains, act, NOISE, BANDWIDTH)
    for i, g in enumerate(gains):
        assert reference_objective(grid, g).max() <= mine[i] * (1 + 1e-12)


def test_compiled_solver_equals_the_numpy_reference_on_partial_active_sets():
    sc = small("deployment.subnetworks=12", "deployment.area_m=[13, 13]")
    g = draw_setup(sc, 4, range(8)).gain
    act = np.random.default_rng(3).random((8, 12)) < 0.6
    act[0] = False  # nobody active
    ct, dr = cross_gain_t(g), np.diagonal(g, axis1=1, axis2=2).copy()
    start = np.random.default_rng(4).uniform(np.log(1e-4), 0.0, (8, 12))
    a = solve(ct, dr, act, NOISE, start, SolverSettings(1e-4, 1.0))
    b = solve_compiled(ct, dr, act, NOISE, start, SolverSettings(1e-4, 1.0))
    assert a.converged.all() and b.converged.all()
    np.testing.assert_allclose(b.objective, a.objective, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b.q[act], a.q[act], atol=1e-6)
    np.testing.assert_array_equal(b.q[~act], start[~act])  # inactive entries untouched


def scheme(**params):
    spec = small().scheme("mpr")
    return make_scheme("mpr", "mpr", {**spec.params, **params})


def view_of(gain: np.ndarray, nonempty: np.ndarray, t: int = 0) -> SlotView:
    med = RadioMedium(gain, NOISE, BANDWIDTH)
    z = np.zeros(nonempty.shape)
    return SlotView(t, 0, nonempty, z, z, med, 1.0)


def test_single_link_picks_pmax():
    rng = np.random.default_rng(0)
    g = 10 ** rng.uniform(-9, -6, (3, 1, 1))
    s = scheme()
    v = view_of(g, np.ones((3, 1), dtype=bool))
    s.start_batch(v.medium)
    a = s.allocate(v)
    np.testing.assert_allclose(a.power_mw, 1.0)
    # one active link among five: alone, it too transmits at Pmax
    g = 10 ** rng.uniform(-9, -6, (2, 5, 5))
    act = np.zeros((2, 5), dtype=bool)
    act[0, 3] = act[1, 0] = True
    v = view_of(g, act)
    s.start_batch(v.medium)
    a = s.allocate(v)
    assert a.power_mw[0, 3] == pytest.approx(1.0) and a.power_mw[1, 0] == pytest.approx(1.0)
    assert np.all(a.power_mw[~act] == 0.0)


def test_nobody_active_and_cache_reuse():
    sc = small()
    g = draw_setup(sc, 1, range(3)).gain
    s = scheme()
    v = view_of(g, np.zeros((3, 6), dtype=bool))
    s.start_batch(v.medium)
    assert not s.allocate(v).active.any()
    act = np.ones((3, 6), dtype=bool)
    act[1, 2] = False
    first = s.allocate(view_of(g, act)).power_mw
    s.allocate(view_of(g, ~act | (np.arange(6) < 2)))
    again = s.allocate(view_of(g, act)).power_mw
    np.testing.assert_array_equal(first, again)
    st = s.stats()
    assert st["solves"] == 6 and st["cache_hits"] == 3 and st["fallbacks"] == 0


@SOLVERS
def test_fallback_returns_best_feasible_and_is_counted(solver):
    sc = small("deployment.subnetworks=10", "deployment.area_m=[12, 12]")
    g = draw_setup(sc, 2, range(4)).gain
    act = np.ones((4, 10), dtype=bool)
    ct, dr = cross_gain_t(g), np.diagonal(g, axis1=1, axis2=2).copy()
    start = np.full((4, 10), np.log(1e-3))
    res = solver(ct, dr, act, NOISE, start, SolverSettings(1e-4, 1.0, max_iter=1))
    assert not res.converged.any()
    f0 = log_rate_sum(np.exp(start), g, act, NOISE, BANDWIDTH)
    f1 = log_rate_sum(np.exp(res.q), g, act, NOISE, BANDWIDTH)
    assert np.all(f1 > f0) and np.all(np.exp(res.q) <= 1.0 + 1e-12)
    # garbage input: no crash, a feasible (start) point, flagged
    bad = g.copy()
    bad[0] = np.nan
    res = solver(cross_gain_t(bad), np.diagonal(bad, axis1=1, axis2=2).copy(), act, NOISE,
                np.zeros((4, 10)), SolverSettings(1e-4, 1.0))
    assert not res.converged[0] and res.converged[1:].all()
    assert np.all(np.isfinite(res.q)) and np.all(res.q <= 0.0)
    # through the simulator: the run finishes and the summary reports the count
    sc = small("horizon_steps=40", "episodes=2", "schemes.mpr.max_iter=1")
    summary = simulate(sc, "mpr").summary()
    assert summary["stat_fallbacks"] > 0
    ok = simulate(small("horizon_steps=40", "episodes=2"), "mpr").summary()
    assert ok["stat_fallbacks"] == 0 and ok["stat_cache_hits"] > 0


def test_batch_size_does_not_change_episodes():
    sc = small("horizon_steps=150")
    whole = simulate(sc, "mpr", episodes=4, seed=11, batch_size=4)
    mixed = simulate(sc, "mpr", episodes=4, seed=11, batch_size=3)
    np.testing.assert_array_equal(whole.mean_lqr, mixed.mean_lqr)
    np.testing.assert_array_equal(whole.dropped, mixed.dropped)
    assert whole.summary()["stat_solves"] == mixed.summary()["stat_solves"]


def test_mpr_is_a_default_scheme_and_params_are_checked():
    from cosim.scenario import ScenarioError

    assert small().scheme("mpr").kind == "mpr"
    with pytest.raises(ScenarioError):
        small("schemes.mpr.grad_tol=-1")
    with pytest.raises(ScenarioError):
        small("schemes.mpr.bogus=1")


def test_block_fading_reoptimises_for_the_current_channel():
    """With fading redrawn every 5 TTIs the cached optima are dropped: the powers MPR uses
    at TTI 12 (all sensors active) are the optimum of that block's channel."""
    from cosim.fading import ChannelState

    sc = small("horizon_steps=14", "deployment.subnetworks=4", "channel.fading_model=block",
               "channel.fading_coherence_ms=5",
               "traffic.phase=zero", "traffic.packet_bytes=4")
    res = simulate(sc, "mpr", episodes=1, seed=9, trace=True)
    p = res.trace.power_mw[0, 12]
    assert (p > 0).all()
    setup = draw_setup(sc, 9, [0])
    ch = ChannelState(sc.channel, setup.large_scale, setup.gain, 9, [0], 1e-3)
    g = [ch.gain_at(t) for t in range(13)][10][0]  # the block of TTIs 10-14
    lo = float(10 ** (sc.scheme("mpr").params["p_min_dbm"] / 10))
    best = reference_optimum(g, lo, 1.0, 4, np.random.default_rng(0))
    assert reference_objective(p[None], g)[0] == pytest.approx(best, rel=1e-6)


def test_cache_limits_per_episode_and_off():
    """cache_per_episode caps the sets an episode keeps (a set beyond it is solved again each
    time it recurs); cache=false solves every TTI; the powers are the same either way."""
    g = draw_setup(small(), 1, range(2)).gain
    a = np.ones((2, 6), dtype=bool)
    b = a.copy()
    b[:, 0] = False
    runs = {}
    for params in ({"cache_per_episode": 1}, {"cache": False}, {}):
        s = scheme(**params)
        s.start_batch(view_of(g, a).medium)
        powers = [s.allocate(view_of(g, act)).power_mw for act in (a, b, a, b, b)]
        runs[tuple(params)] = (s.stats(), powers)
    one, off, full = runs[("cache_per_episode",)], runs[("cache",)], runs[()]
    assert (one[0]["solves"], one[0]["cache_hits"]) == (2 * 4, 2 * 1)  # b solved each time
    assert (off[0]["solves"], off[0]["cache_hits"]) == (2 * 5, 0)
    assert (full[0]["solves"], full[0]["cache_hits"]) == (2 * 2, 2 * 3)
    for p_one, p_off, p_full in zip(one[1], off[1], full[1], strict=True):
        np.testing.assert_allclose(p_one, p_full, rtol=1e-3)  # warm starts differ
        np.testing.assert_allclose(p_off, p_full, rtol=1e-3)


def test_no_cache_when_the_key_does_not_fit_62_bits():
    """The cache key packs the active set (N bits) and the episode index; at N = 62 with two
    episodes (1 bit) it no longer fits in 62 bits, so MPR solves every TTI; at N = 61 it
    caches."""
    rng = np.random.default_rng(0)
    for n, cached in ((61, True), (62, False)):
        g = rng.uniform(1e-12, 1e-11, (2, n, n)) + np.eye(n) * 1e-7
        s = scheme()
        act = np.ones((2, n), dtype=bool)
        s.start_batch(view_of(g, act).medium)
        s.allocate(view_of(g, act))
        s.allocate(view_of(g, act))
        assert (s.stats()["cache_hits"] == 2) is cached
        assert s.stats()["solves"] == (2 if cached else 4)
