"""The RL environments: the same model as ``simulate`` (fixed and CICA to 1e-9, K > 1
sub-band masks against a sub-band scheme), seeding independent of the batch, restarts in
place, the observations against the engine's trace, the API checkers of Gymnasium and
PettingZoo, and bad actions in one clear line."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from gymnasium.vector import AutoresetMode  # noqa: E402
from pettingzoo.test import parallel_api_test  # noqa: E402

from cosim.allocators import masks, random_assignment  # noqa: E402
from cosim.engine import simulate  # noqa: E402
from cosim.episodes import draw_setup  # noqa: E402
from cosim.radio import noise_power_mw  # noqa: E402
from cosim.rl import SubnetworkEnv, SubnetworkParallelEnv, SubnetworkVecEnv  # noqa: E402
from cosim.rng import Stream, generator  # noqa: E402
from cosim.scenario import load_scenario  # noqa: E402
from cosim.schemes.cica import cica_power  # noqa: E402
from tests.conftest import N30, ROOT, small  # noqa: E402

SUB30 = ROOT / "scenarios" / "subbands-n30.yaml"


def drive(env: SubnetworkVecEnv, seed: int, policy, steps: int) -> tuple[np.ndarray, list]:
    """Step ``env`` ``steps`` times from reset(seed) with ``policy(obs)``; the rewards
    [steps, num_envs] and the infos of every step."""
    obs, _ = env.reset(seed=seed)
    rewards, infos = [], []
    for _ in range(steps):
        obs, r, _, _, info = env.step(policy(obs))
        rewards.append(r)
        infos.append(info)
    return np.array(rewards), infos


def test_fixed_power_is_simulate_fixed_to_1e9():
    """All agents at the fixed scheme's power of n30.yaml (1 mW) over the horizon: minus the
    mean reward of every sub-environment is simulate(sc, "fixed").mean_lqr (episode-major)."""
    sc = load_scenario(N30)
    p = sc.scheme("fixed").params["power_mw"]
    assert p == 1.0
    env = SubnetworkVecEnv(sc, episodes=3, terminate_on_fall=False)
    rewards, infos = drive(env, 11, lambda o: np.full((env.num_envs, 1), p), sc.horizon_steps)
    want = simulate(sc, "fixed", episodes=3, seed=11).mean_lqr
    np.testing.assert_allclose(-rewards.mean(axis=0), want.ravel(), rtol=1e-9, atol=1e-9)
    last = infos[-1]  # every episode ends at the horizon: same-step autoreset
    assert last["_final_obs"].all()
    np.testing.assert_allclose(last["final_info"]["mean_lqr"], want.ravel(), rtol=1e-12)
    np.testing.assert_array_equal(last["final_info"]["episode"], np.repeat([0, 1, 2], 30))
    assert env.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    assert all(not i for i in infos[:-1])
    np.testing.assert_array_equal(env.episode_index, np.repeat([3, 4, 5], 30))


def test_cica_curve_on_the_observed_cost_is_simulate_cica_to_1e9():
    sc = load_scenario(N30)
    par = sc.scheme("cica").params
    env = SubnetworkVecEnv(sc, episodes=2, terminate_on_fall=False)
    assert env.features[0] == "cost"
    rewards, _ = drive(env, 5, lambda o: cica_power(o[:, :1], par["k"], par["eta0"], 1.0),
                       sc.horizon_steps)
    want = simulate(sc, "cica", episodes=2, seed=5).mean_lqr
    np.testing.assert_allclose(-rewards.mean(axis=0), want.ravel(), rtol=1e-9, atol=1e-9)
    fixed = simulate(sc, "fixed", episodes=2, seed=5).mean_lqr
    assert np.abs(fixed - want).max() > 1.0  # the two schemes differ: the test can fail


def test_subbands_every_band_and_masks_as_actions():
    """K = 3: 1 mW on every sub-band is simulate's fixed; the masks of the fixed_random
    allocator (drawn from its ALLOCATION stream) as actions are simulate's fixed_random."""
    sc = load_scenario(SUB30, ["horizon_steps=400"])
    e, n, seed = 2, 30, 3
    env = SubnetworkVecEnv(sc, episodes=e, terminate_on_fall=False, subband_actions=False)
    rewards, _ = drive(env, seed, lambda o: np.ones((e * n, 1)), 400)
    np.testing.assert_allclose(-rewards.mean(axis=0),
                               simulate(sc, "fixed", episodes=e, seed=seed).mean_lqr.ravel(),
                               rtol=1e-9, atol=1e-9)
    env = SubnetworkVecEnv(sc, episodes=e, terminate_on_fall=False)  # mask actions
    assert env.single_action_space["subbands"].n == 7
    mask = np.concatenate([masks(random_assignment(generator(seed, ep, Stream.ALLOCATION), n, 3))
                           for ep in range(e)])
    act = {"power": np.ones((e * n, 1)), "subbands": mask}
    rewards, _ = drive(env, seed, lambda o: act, 400)
    want = simulate(sc, "fixed_random", episodes=e, seed=seed).mean_lqr.ravel()
    np.testing.assert_allclose(-rewards.mean(axis=0), want, rtol=1e-9, atol=1e-9)
    every = simulate(sc, "fixed", episodes=e, seed=seed).mean_lqr.ravel()
    assert np.abs(every - want).max() > 1e-3
    # the discrete form: index = level (2^K - 1) + mask - 1, top level = Pmax = 1 mW
    env = SubnetworkVecEnv(sc, episodes=e, terminate_on_fall=False, power_levels=5)
    rewards, _ = drive(env, seed, lambda o: 4 * 7 + mask - 1, 400)
    np.testing.assert_allclose(-rewards.mean(axis=0), want, rtol=1e-9, atol=1e-9)


def test_an_episode_does_not_depend_on_the_batch_beside_it():
    """Episode 2 of seed 9 alone (first_episode=2) and in a batch of 4: the same rewards and
    observations at every step (CICA actions: each agent's own observation only)."""
    sc = small("horizon_steps=200")
    pol = lambda o: cica_power(o[:, :1], 0.12, 56.0, 1.0)  # noqa: E731
    big = SubnetworkVecEnv(sc, episodes=4, terminate_on_fall=False)
    one = SubnetworkVecEnv(sc, episodes=1, terminate_on_fall=False)
    ob, _ = big.reset(seed=9)
    oo, _ = one.reset(seed=9, options={"first_episode": 2})
    for _ in range(200):
        np.testing.assert_array_equal(ob[12:18], oo)
        ob, rb, *_ = big.step(pol(ob))
        oo, ro, *_ = one.step(pol(oo))
        np.testing.assert_array_equal(rb[12:18], ro)
    assert one.episode_index[0] == 3 and big.episode_index[0] == 4  # the next episodes
    a, _ = one.reset(seed=9)
    b, _ = one.reset(seed=10)
    assert np.abs(a - b).max() > 0  # another seed, another episode


def test_restart_in_place_replays_the_episode_from_its_start():
    """terminate_on_fall with 3 slots: slot 0 silent until a plant falls. Every episode that
    ended afterwards at 1 mW ended when simulate's trace at 1 mW first exceeds fallen_cost
    (or at the horizon), with the trace's mean cost: restarted in place mid-batch they run
    as from t = 0."""
    sc = small("horizon_steps=300", "deployment.subnetworks=30")
    env = SubnetworkVecEnv(sc, episodes=3, terminate_on_fall=True)
    env.reset(seed=7)
    p = np.ones((90, 1))
    p[:30] = 0.0
    ended, desync = {}, 0
    for _ in range(900):
        _, _, term, trunc, info = env.step(p)
        if info:
            done = info["_final_obs"].reshape(3, 30)[:, 0]
            desync += int(not done.all())
            fi = info["final_info"]
            for s in np.flatnonzero(done):
                ended[int(fi["episode"][30 * s])] = (int(fi["length"][30 * s]),
                                                     fi["mean_lqr"][30 * s:30 * s + 30],
                                                     term[30 * s:30 * s + 30])
            p[:] = 1.0
    assert desync >= 3 and len(ended) >= 8
    tr = simulate(sc, "fixed", episodes=max(ended) + 1, seed=7, trace=True).trace.eta
    for ep, (length, mean, term) in ended.items():
        if ep == 0:
            continue
        fell = np.flatnonzero((tr[ep] > sc.metrics.fallen_cost).any(axis=1))
        want = fell[0] + 1 if len(fell) else 300
        assert length == want, ep
        np.testing.assert_allclose(mean, tr[ep, :length].mean(axis=0), rtol=1e-9)
        np.testing.assert_array_equal(term, tr[ep, length - 1] > sc.metrics.fallen_cost)


def test_observations_are_the_engines_state():
    """Cost, SINR and the heard interference plus noise after each ms against simulate's trace
    and the gains by hand; queue in [0, L]; age >= 0 and 0 at reset."""
    sc = small("horizon_steps=60")
    env = SubnetworkVecEnv(sc, episodes=2, terminate_on_fall=False)
    obs, _ = env.reset(seed=4)
    noise_dbm = 10 * np.log10(noise_power_mw(sc.radio.subband_hz, sc.radio.noise_figure_db,
                                             sc.radio.temperature_k))
    np.testing.assert_allclose(obs[:, 4], noise_dbm)
    assert (obs[:, 1] == 0).all() and (obs[:, 3] == -100).all()
    tr = simulate(sc, "fixed", episodes=2, seed=4, trace=True).trace
    gain = draw_setup(sc, 4, [0, 1]).gain
    for t in range(59):
        obs, *_ = env.step(np.ones((12, 1)))
        o = obs.reshape(2, 6, -1)
        np.testing.assert_array_equal(o[..., 0], tr.eta[:, t])
        tx = ~np.isnan(tr.sinr_db[:, t])
        np.testing.assert_allclose(o[..., 3][tx], tr.sinr_db[:, t][tx], rtol=1e-12)
        p = tr.power_mw[:, t]
        heard = np.einsum("em,emn->en", p, gain) - p * np.diagonal(gain, axis1=1, axis2=2)
        np.testing.assert_allclose(o[..., 4], 10 * np.log10(heard + 10 ** (noise_dbm / 10)),
                                   rtol=1e-12)
        assert o[..., 2].min() >= 0 and o[..., 2].max() <= sc.traffic.buffer_packets
        assert (o[..., 1] >= 0).all()
    assert tx.sum() > 0 and env.state().shape == (2, 6 * 5)


def test_reward_options():
    sc = small("horizon_steps=20")
    plain = SubnetworkVecEnv(sc, episodes=2, terminate_on_fall=False)
    shaped = SubnetworkVecEnv(sc, episodes=2, terminate_on_fall=False, reward="log_cost",
                              power_penalty=0.5, team_reward=True)
    plain.reset(seed=1)
    shaped.reset(seed=1)
    p = np.linspace(0.1, 1.0, 12)[:, None]
    for _ in range(5):
        _, r0, *_ = plain.step(p)
        _, r1, *_ = shaped.step(p)
    per = -np.log1p(-r0) - 0.5 * p[:, 0]
    np.testing.assert_allclose(r1, np.repeat(per.reshape(2, 6).mean(axis=1), 6), rtol=1e-12)
    with pytest.raises(ValueError, match="reward must be one of"):
        SubnetworkVecEnv(sc, reward="profit")
    with pytest.raises(ValueError, match="power_penalty"):
        SubnetworkVecEnv(sc, power_penalty=-1)
    with pytest.raises(ValueError, match=r"a weight in \[0, 1\], got 1.5"):
        SubnetworkVecEnv(sc, team_reward=1.5)
    half = SubnetworkVecEnv(sc, episodes=2, terminate_on_fall=False, team_reward=0.25)
    half.reset(seed=1)
    for _ in range(5):
        _, r2, *_ = half.step(p)
    team = np.repeat(r0.reshape(2, 6).mean(axis=1), 6)
    np.testing.assert_allclose(r2, 0.75 * r0 + 0.25 * team, rtol=1e-12)


def test_unknown_keywords_are_type_errors_naming_them():
    sc = small("horizon_steps=20")
    for env in (SubnetworkVecEnv, SubnetworkParallelEnv, SubnetworkEnv):
        with pytest.raises(TypeError, match="'terminate_on_falls'.*terminate_on_fall"):
            env(sc, terminate_on_falls=True)
    with pytest.raises(TypeError, match="'team_reward'"):
        SubnetworkEnv(sc, team_reward=0.5)
    options = SubnetworkParallelEnv(sc, terminate_on_fall=True, reward="log_cost").parts
    assert options.stepper.terminate_on_fall and options.reward.kind == "log_cost"


@pytest.mark.parametrize("kw", [{}, {"power_levels": 6}, {"clip_actions": True}])
def test_bad_actions_name_the_agent_and_the_value(kw):
    sc = small("horizon_steps=20")
    env = SubnetworkVecEnv(sc, episodes=2, **kw)
    env.reset(seed=0)
    if "power_levels" in kw:
        a = np.zeros(12, dtype=np.int64)
        a[7] = 6
        with pytest.raises(ValueError, match=r"sub-environment 7 \(episode slot 1, "
                                             r"subnetwork 1\): action index 6 is outside"):
            env.step(a)
        with pytest.raises(ValueError, match=r"integer dtype\), got dtype float64"):
            env.step(np.zeros(12))
        return
    a = np.full((12, 1), 0.5)
    a[9] = np.nan
    with pytest.raises(ValueError, match=r"sub-environment 9 .*power nan mW is not a number"):
        env.step(a)
    for bad in (-0.25, 1.5):
        a[9] = bad
        if kw:  # clipped on request
            env.step(a)
            continue
        with pytest.raises(ValueError, match=rf"subnetwork 3\): power {bad} mW is outside"):
            env.step(a)
    with pytest.raises(ValueError, match=r"shape \(12, 1\) or \(12,\), got shape \(11, 1\)"):
        env.step(np.ones((11, 1)))
    with pytest.raises(ValueError, match="real numbers"):
        env.step(np.full((12, 1), "1"))


def test_clip_actions_clip_to_pmax():
    sc = small("horizon_steps=20")
    clip, exact = (SubnetworkVecEnv(sc, episodes=1, clip_actions=c) for c in (True, False))
    clip.reset(seed=2)
    exact.reset(seed=2)
    for _ in range(10):
        o1, r1, *_ = clip.step(np.full((6, 1), 7.0))
        o2, r2, *_ = exact.step(np.full((6, 1), 1.0))
        np.testing.assert_array_equal(r1, r2)


def test_sub_band_actions_need_sub_bands_and_bad_masks_are_refused():
    with pytest.raises(ValueError, match="subband_actions=True needs radio.subbands >= 2"):
        SubnetworkVecEnv(small(), subband_actions=True)
    env = SubnetworkVecEnv(SUB30, overrides=["horizon_steps=10"])
    env.reset(seed=0)
    m = np.full(30, 7)
    m[4] = 8
    with pytest.raises(ValueError, match=r"subnetwork 4\): sub-band mask 8 is outside \[1, 7\]"):
        env.step({"power": np.ones((30, 1)), "subbands": m})
    with pytest.raises(ValueError, match="a dict with keys 'power' and 'subbands'"):
        env.step(np.ones((30, 1)))


def test_restart_in_place_refuses_a_moving_channel():
    with pytest.raises(ValueError, match="channel.fading_model: static"):
        SubnetworkVecEnv(small("channel.fading_model=block", "channel.fading_coherence_ms=5"),
                         episodes=2, terminate_on_fall=True)
    env = SubnetworkVecEnv(small("channel.fading_model=block", "channel.fading_coherence_ms=5"),
                           episodes=2, terminate_on_fall=False)
    assert env.num_envs == 12
    for moving in (MOVING, ["radio.link_model=finite_blocklength"]):
        with pytest.raises(ValueError, match="mobility.model: static"):
            SubnetworkVecEnv(small(*moving), episodes=2, terminate_on_fall=True)


MOVING = ["deployment.mobility.model=random_direction", "deployment.mobility.speed_mps=3"]


@pytest.mark.parametrize("extra", [MOVING, ["radio.link_model=finite_blocklength"]],
                         ids=["moving", "fbl"])
def test_moving_and_short_packet_runs_are_simulate_fixed_to_1e9(extra):
    """The environment inherits the engine's moving factory and its finite-blocklength link:
    all agents at 1 mW give simulate(sc, "fixed")'s per-plant costs."""
    sc = small("horizon_steps=300", *extra)
    env = SubnetworkVecEnv(sc, episodes=2, terminate_on_fall=False)
    rewards, _ = drive(env, 4, lambda o: np.full((env.num_envs, 1), 1.0), sc.horizon_steps)
    want = simulate(sc, "fixed", episodes=2, seed=4).mean_lqr
    np.testing.assert_allclose(-rewards.mean(axis=0), want.ravel(), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("path,kw", [(N30, {}), (N30, {"power_levels": 4}), (SUB30, {}),
                                     (SUB30, {"power_levels": 3}),
                                     (SUB30, {"subband_actions": False})])
def test_gymnasium_and_pettingzoo_checkers(path, kw):
    env = SubnetworkEnv(path, overrides=["horizon_steps=40"], **kw)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*maximum value is infinity")
        check_env(env, skip_render_check=True)
    parallel_api_test(SubnetworkParallelEnv(path, overrides=["horizon_steps=40"], **kw),
                      num_cycles=100)


def test_the_three_views_are_one_episode():
    """Episode 0 of seed 3 at 1 mW: the vector, parallel and joint environments give the same
    rewards (the joint one their mean) and end together at the horizon."""
    sc = small("horizon_steps=50")
    vec = SubnetworkVecEnv(sc, episodes=1)
    par = SubnetworkParallelEnv(sc)
    one = SubnetworkEnv(sc)
    vec.reset(seed=3)
    par.reset(seed=3)
    one.reset(seed=3)
    for _ in range(50):
        _, rv, *_ = vec.step(np.ones((6, 1)))
        _, rp, _, trp, infp = par.step({a: np.ones(1) for a in par.agents})
        _, r1, term, trunc, inf1 = one.step(np.ones(6))
        np.testing.assert_array_equal(rv, [rp[f"subnetwork_{n}"] for n in range(6)])
        assert r1 == pytest.approx(rv.mean(), rel=1e-12)
    assert trunc and not term and par.agents == [] and all(trp.values())
    np.testing.assert_array_equal(inf1["mean_lqr"], [infp[a]["mean_lqr"] for a in infp])
    with pytest.raises(RuntimeError, match="call reset"):
        one.step(np.ones(6))
    with pytest.raises(ValueError, match="missing"):
        par.reset(seed=3)
        par.step({"subnetwork_0": np.ones(1)})


def test_evaluate_gives_simulates_table2_row():
    """The CICA curve evaluated through the environment (batches of 3) has simulate's summary,
    key by key (the engine's own accumulators, merged by the same code)."""
    from cosim.rl.evaluate import evaluate

    sc = small("horizon_steps=200", "deployment.subnetworks=30")
    got = evaluate(sc, lambda o: cica_power(o[:, :1], 0.12, 56.0, 1.0), "cica", episodes=7,
                   batch=3).summary()
    want = simulate(sc, "cica", episodes=7).summary()
    timing = {"kind", "elapsed_s", "plant_steps_per_s"}
    assert {k: v for k, v in got.items() if k not in timing} == \
        {k: v for k, v in want.items() if k not in timing}
    assert got["episodes"] == 7 and got["kind"] == "rl"


def test_bench_rl_prints_both_rates_and_their_ratio(capsys):
    from cosim.cli import main

    assert main(["bench-rl", str(N30), "--set", "horizon_steps=30", "--steps", "5",
                 "--episodes", "2,3"]) == 0
    out = capsys.readouterr().out.splitlines()
    rows = [line.split() for line in out if line.split()[:2] in (["env", "agent-steps"],
                                                              ["simulate", "fixed"])]
    assert [(r[-6], r[-5]) for r in rows] == [("2", "60"), ("2", "60"), ("3", "90"),
                                              ("3", "90")]
    assert sum("ratio env / simulate" in line for line in out) == 2
    assert main(["bench-rl", str(N30), "--reference", "nope"]) == 2


def test_parallel_bad_actions_and_seeds_are_refused_in_one_line():
    par = SubnetworkParallelEnv(small("horizon_steps=10"))
    par.reset(seed=0)
    acts = {a: np.ones(1) for a in par.agents}
    acts["subnetwork_2"] = np.ones(3)
    with pytest.raises(ValueError, match=r"agent 'subnetwork_2': an action is a power of shape "
                                         r"\(1,\) in mW, got array"):
        par.step(acts)
    acts["subnetwork_2"] = np.array([-1.0])
    with pytest.raises(ValueError, match=r"agent 'subnetwork_2': power -1.0 mW is outside"):
        par.step(acts)
    with pytest.raises(ValueError, match=r"agent 'subnetwork_9'"):
        par.observation_space("subnetwork_9")
    env = SubnetworkVecEnv(small("horizon_steps=10"), episodes=2)
    with pytest.raises(ValueError, match=r"one whole number >= 0 for the whole batch.*\[1, 2\]"):
        env.reset(seed=[1, 2])
    a, _ = env.reset(seed=np.int64(5))
    b, _ = env.reset(seed=5)
    np.testing.assert_array_equal(a, b)


def test_gymnasium_make_and_make_vec_find_the_environments():
    """Registered with Gymnasium: ``make`` gives the single environment, ``make_vec`` the
    vector one with num_envs = E N; a num_envs that N does not divide is refused."""
    import gymnasium

    kw = {"scenario": N30, "overrides": ["deployment.subnetworks=3", "horizon_steps=20"]}
    env = gymnasium.make("cosim.rl:cosim/Subnetworks-v0", terminate_on_fall=False, **kw)
    assert isinstance(env.unwrapped, SubnetworkEnv) and env.unwrapped.subnetworks == 3
    obs, _ = env.reset(seed=1)
    assert obs.shape == env.observation_space.shape
    env.step(np.ones((3, 1)))
    vec = gymnasium.make_vec("cosim/Subnetworks-v0", num_envs=6, **kw)
    assert isinstance(vec, SubnetworkVecEnv) and vec.episodes == 2 and vec.num_envs == 6
    with pytest.raises(ValueError, match="multiple of 3"):
        gymnasium.make_vec("cosim/Subnetworks-v0", num_envs=7, **kw)



def test_the_default_episode_runs_to_the_horizon_and_a_fall_keeps_costing():
    """By default an episode is truncated at the horizon, never ended by a fall: a fallen
    plant keeps its (large) cost as reward, so falling early never pays (it did when a fall
    ended the episode and with it the negative rewards)."""
    sc = small("horizon_steps=200", "deployment.subnetworks=30")
    env = SubnetworkVecEnv(sc, episodes=1)
    env.reset(seed=7)
    silent = np.zeros((30, 1))  # nobody transmits: plants fall
    total, ends, last = np.zeros(30), [], None
    for _ in range(200):
        _, last, term, trunc, _ = env.step(silent)
        total += last
        ends.append(term.any() or trunc.any())
    assert not any(ends[:-1]) and ends[-1]  # truncated at the horizon only
    assert (last < -sc.metrics.fallen_cost).sum() >= 3  # fallen, still costing
    fixed = simulate(sc, "fixed", episodes=1, seed=7).mean_lqr.ravel()
    assert np.median(-total / 200) > 10 * np.median(fixed)  # silence never pays


def test_classes_are_observed_and_the_episode_is_simulates():
    """With subnetwork classes every agent observes its class index (the last feature), the
    class the engine drew for that subnetwork; all agents at 1 mW give simulate(sc,
    "fixed")'s per-plant costs, so each class's plants run their own plant and period."""
    path = ROOT / "scenarios" / "two-classes-n30.yaml"
    sc = load_scenario(path, ["horizon_steps=120", "deployment.subnetworks=10"])
    env = SubnetworkVecEnv(sc, episodes=2, terminate_on_fall=False)
    assert env.features[-1] == "class" and len(env.features) == 6
    obs, _ = env.reset(seed=7)
    assert env.observation_space.contains(obs)
    want = simulate(sc, "fixed", episodes=2, seed=7)
    np.testing.assert_array_equal(obs[:, -1], want.classes.ravel())
    assert set(np.unique(obs[:, -1])) == {0.0, 1.0}
    rewards, _ = drive(env, 7, lambda o: np.full((env.num_envs, 1), 1.0), sc.horizon_steps)
    np.testing.assert_allclose(-rewards.mean(axis=0), want.mean_lqr.ravel(), rtol=1e-9,
                               atol=1e-9)
    single = SubnetworkEnv(path, overrides=["horizon_steps=40"])
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*maximum value is infinity")
        check_env(single, skip_render_check=True)
