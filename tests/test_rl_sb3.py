"""The Stable-Baselines3 adapter (only with the ``rl`` extra): same-step resets with the last
observation and truncation flag where SB3 looks for them, episode returns for its logs, and
PPO running on it."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO  # noqa: E402

from cosim.rl import SubnetworkVecEnv  # noqa: E402
from cosim.rl.sb3 import SB3VecEnv  # noqa: E402
from tests.conftest import small  # noqa: E402


def test_adapter_hands_sb3_the_last_observation_and_the_return():
    env = SubnetworkVecEnv(small("horizon_steps=10"), episodes=2, terminate_on_fall=False)
    venv = SB3VecEnv(env)
    venv.seed(4)
    first = venv.reset()
    total = np.zeros(12)
    for t in range(10):
        venv.step_async(np.ones((12, 1)))
        obs, rew, dones, infos = venv.step_wait()
        total += rew
        assert dones.all() == (t == 9)
    assert all(i["TimeLimit.truncated"] for i in infos)
    np.testing.assert_allclose([i["episode"]["r"] for i in infos], total, rtol=1e-6)
    assert infos[0]["episode"]["l"] == 10
    again, _ = SubnetworkVecEnv(small("horizon_steps=10"), episodes=2).reset(
        seed=4, options={"first_episode": 2})
    np.testing.assert_array_equal(obs, again)  # the next episodes, 2 and 3
    assert infos[5]["terminal_observation"].shape == (5,)
    assert np.abs(first - obs).max() > 0


def test_ppo_learns_on_it_without_error():
    env = SubnetworkVecEnv(small("horizon_steps=16"), episodes=2, terminate_on_fall=False,
                           power_levels=4, reward="log_cost", team_reward=True)
    venv = SB3VecEnv(env, obs_transform=lambda o: np.log1p(np.abs(o)))
    model = PPO("MlpPolicy", venv, n_steps=8, batch_size=48, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=3 * 8 * 12)
    assert model.num_timesteps == 3 * 8 * 12
    act, _ = model.predict(venv.reset(), deterministic=True)
    assert act.shape == (12,) and 0 <= act.min() and act.max() <= 3
