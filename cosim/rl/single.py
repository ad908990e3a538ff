"""``SubnetworkEnv``: one episode as a single Gymnasium ``Env`` whose action is the vector of
all N powers (and masks) and whose reward is the team reward (the mean over the N agents of
[`cosim.rl.rewards`][cosim.rl.rewards]' per-agent reward): a centralised controller's view, and the
form ``gymnasium.utils.env_checker.check_env`` checks. The observation is every agent's features,
[N, F] ([`cosim.rl.observe`][cosim.rl.observe]). The episode is truncated at ``horizon_steps`` (and,
with ``terminate_on_fall=True``, terminates when a plant falls).
"""

from __future__ import annotations

from os import PathLike
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from cosim.rl.common import AgentOptions, EnvParts
from cosim.scenario import Scenario

if TYPE_CHECKING:
    from typing_extensions import Unpack


class SubnetworkEnv(gym.Env):
    """One episode of ``scenario`` with a joint action (module docstring; the arguments as
    [`cosim.rl.SubnetworkVecEnv`][cosim.rl.vector.SubnetworkVecEnv]'s).

    Parameters
    ----------
    scenario : Scenario, str or os.PathLike
        A loaded scenario or the path of one; the keyword arguments are
        [`SubnetworkVecEnv`][cosim.rl.vector.SubnetworkVecEnv]'s, and the reward is always the
        team's (the mean over the N agents).

    Examples
    --------
    >>> import gymnasium
    >>> import cosim.rl  # registers cosim/Subnetworks-v0
    >>> env = gymnasium.make("cosim/Subnetworks-v0", scenario="scenarios/n30.yaml",
    ...                      overrides=["horizon_steps=2"])
    >>> obs, _ = env.reset(seed=0)
    >>> obs.shape, env.action_space.shape  # [N, F], N powers
    ((30, 5), (30,))
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    >>> truncated, info["length"], info["mean_lqr"].shape
    (True, 2, (30,))
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario: Scenario | str | PathLike,
                 **options: Unpack[AgentOptions]) -> None:
        if "team_reward" in options:  # one agent: its reward is the team's by construction
            raise TypeError("unexpected keyword argument 'team_reward' (the single agent's "
                            "reward is the mean over its subnetworks)")
        self.parts = EnvParts(scenario, 1, False, {**options, "team_reward": True})
        self.scenario = self.parts.sc
        self.subnetworks = self.parts.subnetworks
        self.observation_space = self.parts.obs_space((self.subnetworks, len(self.parts.features)))
        self.action_space = self.parts.codec.joint_space(self.subnetworks)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        obs, _ = self.parts.reset(seed, options)
        return obs[0], {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        p = self.parts
        power, mask = p.codec.decode(action, self.subnetworks, lambda i: f"subnetwork {i}")
        out = p.stepper.step(power.reshape(1, -1), None if mask is None else mask.reshape(1, -1))
        reward = float(p.reward(out.cost, power.reshape(1, -1))[0, 0])
        terminated = bool(out.fallen.any())
        truncated = bool(out.ended[0]) and not terminated
        info: dict[str, Any] = {}
        if out.ended[0] and out.mean_lqr is not None:  # the mean is made when a slot ends
            info = {"episode": int(out.episode[0]), "length": int(out.length[0]),
                    "mean_lqr": out.mean_lqr[0].copy()}
        return out.obs[0], reward, terminated, truncated, info
