"""``SubnetworkParallelEnv``: one episode as a PettingZoo ``ParallelEnv``, one agent per
subnetwork (``subnetwork_0`` .. ``subnetwork_{N-1}``), the form multi-agent libraries
(MAPPO, QMIX) train on. The same stepper, actions, observations and rewards as
[`cosim.rl.SubnetworkVecEnv`][cosim.rl.vector.SubnetworkVecEnv] with one episode; ``state`` is the
global state for centralised critics. When the episode ends (horizon, or a plant falls with
``terminate_on_fall``) every agent leaves it at once: the fallen ones terminated, the others
truncated; ``reset`` starts the next episode (or, with a seed, episode 0 of that seed).
The dict API builds its dicts agent by agent: for speed use the vector environment.
"""

from __future__ import annotations

from os import PathLike
from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from cosim.rl.common import EnvOptions, EnvParts
from cosim.scenario import Scenario

if TYPE_CHECKING:
    from typing_extensions import Unpack


class SubnetworkParallelEnv(ParallelEnv):
    """One episode of ``scenario``, one agent per subnetwork (module docstring; the
    arguments as [`cosim.rl.SubnetworkVecEnv`][cosim.rl.vector.SubnetworkVecEnv]'s).

    Parameters
    ----------
    scenario : Scenario, str or os.PathLike
        A loaded scenario or the path of one; the keyword arguments are
        [`SubnetworkVecEnv`][cosim.rl.vector.SubnetworkVecEnv]'s.

    Examples
    --------
    >>> from cosim.rl import SubnetworkParallelEnv
    >>> env = SubnetworkParallelEnv("scenarios/n30.yaml", overrides=["horizon_steps=2"])
    >>> obs, infos = env.reset(seed=0)
    >>> len(env.agents), env.agents[0], obs["subnetwork_0"].shape
    (30, 'subnetwork_0', (5,))
    >>> actions = {agent: env.action_space(agent).sample() for agent in env.agents}
    >>> obs, rewards, terminations, truncations, infos = env.step(actions)
    >>> len(rewards), any(truncations.values())
    (30, False)
    """

    metadata = {"name": "cosim_subnetworks_v0", "render_modes": []}

    def __init__(self, scenario: Scenario | str | PathLike,
                 **options: Unpack[EnvOptions]) -> None:
        self.parts = EnvParts(scenario, 1, False, options)
        self.scenario = self.parts.sc
        self.subnetworks = self.parts.subnetworks
        self.possible_agents = [f"subnetwork_{n}" for n in range(self.subnetworks)]
        self.agents: list[str] = []
        self._index = {a: n for n, a in enumerate(self.possible_agents)}
        self._obs_space = self.parts.obs_space((len(self.parts.features),))
        self._act_space = self.parts.codec.space()
        self.state_space = self.parts.obs_space((self.subnetworks * len(self.parts.features),))

    def observation_space(self, agent: str) -> spaces.Space:
        """The observation space of ``agent`` (the same object for every agent)."""
        self._known(agent)
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Space:
        """The action space of ``agent`` (the same object for every agent)."""
        self._known(agent)
        return self._act_space

    def _known(self, agent: str) -> None:
        if agent not in self._index:
            raise ValueError(f"no agent {agent!r} (agents: subnetwork_0 .. "
                             f"subnetwork_{self.subnetworks - 1})")

    def _dicts(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        return {a: obs[0, n] for n, a in enumerate(self.possible_agents)}

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        obs, _ = self.parts.reset(seed, options)
        self.agents = list(self.possible_agents)
        return self._dicts(obs), {a: {} for a in self.agents}

    def step(self, actions: dict[str, Any]) -> tuple[dict[str, Any], dict[str, float],
                                                     dict[str, bool], dict[str, bool],
                                                     dict[str, dict[str, Any]]]:
        if not self.agents:
            raise RuntimeError("the episode is over: call reset() before step()")
        missing = [a for a in self.agents if a not in actions]
        extra = [a for a in actions if a not in self.agents]
        if missing or extra:
            raise ValueError(f"actions must name every live agent once: missing "
                             f"{missing[:3]}{'...' if len(missing) > 3 else ''}, unknown "
                             f"{extra[:3]}")
        joint = self._joint([actions[a] for a in self.possible_agents])
        p = self.parts
        power, mask = p.codec.decode(joint, self.subnetworks, self._name)
        out = p.stepper.step(power.reshape(1, -1), None if mask is None else mask.reshape(1, -1))
        r = p.reward(out.cost, power.reshape(1, -1))[0]
        names = self.possible_agents
        obs = self._dicts(out.obs)
        rewards = {a: float(r[n]) for n, a in enumerate(names)}
        term = {a: bool(out.fallen[0, n]) for n, a in enumerate(names)}
        trunc = {a: bool(out.truncated[0, n]) for n, a in enumerate(names)}
        infos: dict[str, dict] = {a: {} for a in names}
        if out.ended[0] and out.mean_lqr is not None:  # the mean is made when a slot ends
            for n, a in enumerate(names):
                infos[a] = {"episode": int(out.episode[0]), "length": int(out.length[0]),
                            "mean_lqr": float(out.mean_lqr[0, n])}
            self.agents = []
        return obs, rewards, term, trunc, infos

    def _joint(self, acts: list[Any]) -> Any:
        """The agents' actions as one batch for the codec; an action of the wrong form
        raises a ValueError naming its agent."""
        space = self._act_space
        for n, a in enumerate(acts):
            if isinstance(space, spaces.Dict):
                ok = isinstance(a, dict) and set(a) == {"power", "subbands"} and \
                    np.size(a["power"]) == 1 and np.ndim(a["subbands"]) == 0
                form = "a dict {'power': (1,) mW, 'subbands': mask}"
            elif isinstance(space, spaces.Discrete):
                ok, form = np.ndim(a) == 0, "one whole number"
            else:
                ok, form = np.shape(a) in ((), (1,)), "a power of shape (1,) in mW"
            if not ok:
                raise ValueError(f"{self._name(n)}: an action is {form}, got {a!r}")
        if isinstance(space, spaces.Dict):
            return {"power": np.array([np.reshape(a["power"], -1)[0] for a in acts]),
                    "subbands": np.array([a["subbands"] for a in acts])}
        return np.array([np.reshape(a, -1)[0] for a in acts])

    def _name(self, i: int) -> str:
        return f"agent {self.possible_agents[i]!r}"

    def state(self) -> np.ndarray:
        """Every agent's features, [N F] (centralised critics)."""
        return self.parts.stepper.global_state()[0]
