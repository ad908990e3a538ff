"""``SubnetworkVecEnv``: the parameter-sharing view, a Gymnasium ``VectorEnv`` whose every
sub-environment is one subnetwork's agent.

``num_envs = episodes x N``, episode-major: sub-environment i is subnetwork i % N of the
episode in slot i // N. All of them step together: one ``step`` is one ms of every
episode ([`cosim.rl.stepper`][cosim.rl.stepper]), the whole batch in compiled kernels and numpy (no
Python loop over agents or episodes on a step that ends no episode).

Autoreset: the N agents of an episode share one world, so they end and reset together.
The mode is same-step (``metadata["autoreset_mode"] = AutoresetMode.SAME_STEP``, the
convention of Stable-Baselines3): on the step an episode ends its N sub-environments return
the first observation of their next episode, and ``infos["final_obs"]`` (an object array,
with the mask ``infos["_final_obs"]``) holds their last one; ``infos["final_info"]`` holds
``episode`` (its index), ``length`` (ms) and ``mean_lqr`` (each plant's mean LQR cost over
the episode, [`cosim.engine.simulate`][cosim.engine.simulate]'s number at the horizon). An episode
ends at ``horizon_steps`` (truncated) or, with ``terminate_on_fall=True``, when one of its
plants falls (its LQR cost exceeds ``metrics.fallen_cost``): the fallen plants are then
terminated and the episode's other plants truncated.
"""

from __future__ import annotations

from os import PathLike
from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from cosim.rl.common import EnvOptions, EnvParts
from cosim.scenario import Scenario

if TYPE_CHECKING:
    from typing_extensions import Unpack


class SubnetworkVecEnv(VectorEnv):
    """Every subnetwork of ``episodes`` parallel episodes of ``scenario`` (a loaded
    [`Scenario`][cosim.scenario.Scenario] or a path, with ``overrides`` like ``cosim run``'s
    ``--set``) as one sub-environment (module docstring).

    - ``terminate_on_fall``: end an episode when a plant falls (default False: a fallen plant
      keeps running and costing, as in [`cosim.engine.simulate`][cosim.engine.simulate], so falling
      never pays);
    - actions ([`cosim.rl.actions`][cosim.rl.actions]): power in mW in [0, Pmax] (``Box``), or
      ``power_levels`` levels in dBm from ``p_min_dbm`` to Pmax (``Discrete``); with K > 1
      sub-bands ``subband_actions`` adds the sub-band mask, or ``subbands_from`` names a
      ``kind: subband`` scheme of the scenario whose allocator (a built-in or a plugin:
      docs/extending.md) chooses the sub-bands while the agents choose the powers;
      ``clip_actions`` clips powers instead of refusing them;
    - observations ([`cosim.rl.observe`][cosim.rl.observe]): the agent's LQR cost, age of its
      controller's state, queue, last SINR and the interference heard per sub-band;
      [`state`][cosim.rl.vector.SubnetworkVecEnv.state] is the global state of every episode
      (centralised critics);
    - reward ([`cosim.rl.rewards`][cosim.rl.rewards]): ``"cost"`` (minus the LQR cost) or
      ``"log_cost"``, minus ``power_penalty`` per mW, mixed with the episode's mean by
      ``team_reward`` (a weight in [0, 1]; True: every agent gets the mean).

    Parameters
    ----------
    scenario : Scenario, str or os.PathLike
        A loaded scenario or the path of one.
    episodes : int, default 1
        Episodes stepped together; ``num_envs = episodes x N``.
    **options
        The keyword options below ([`EnvOptions`][cosim.rl.common.EnvOptions]; an unknown one
        is a TypeError).

    Other Parameters
    ----------------
    terminate_on_fall : bool, default False
        End an episode when one of its plants falls.
    power_levels : int, optional
        ``Discrete(power_levels)`` actions, evenly spaced in dBm from ``p_min_dbm`` to Pmax
        (default: a ``Box`` power in mW).
    p_min_dbm : float, default -40.0
        The lowest of the discrete power levels.
    subband_actions : bool, optional
        With K > 1 sub-bands, the action also holds the sub-band mask (default: with K > 1,
        unless ``subbands_from``).
    clip_actions : bool, default False
        Clip powers into [0, Pmax] instead of refusing them.
    reward : {"cost", "log_cost"}, default "cost"
        Minus the LQR cost of the ms, or minus ln(1 + cost).
    power_penalty : float, default 0.0
        Subtracted per mW of the agent's power.
    team_reward : bool or float, default False
        The weight of the episode's mean reward in each agent's.
    overrides : Sequence[str], optional
        ``section.key=value`` overrides of a scenario path (the CLI's ``--set``).
    subbands_from : str, optional
        A ``kind: subband`` scheme of the scenario whose allocator picks the sub-bands.

    Raises
    ------
    ValueError
        An argument is out of its range, ``overrides`` come with a loaded scenario, or
        ``subbands_from`` names no sub-band scheme.
    ScenarioError
        The scenario file or an override is invalid.

    Examples
    --------
    >>> import numpy as np
    >>> from cosim.rl import SubnetworkVecEnv
    >>> env = SubnetworkVecEnv("scenarios/n30.yaml", episodes=2, overrides=["horizon_steps=3"])
    >>> obs, _ = env.reset(seed=1)
    >>> env.num_envs, obs.shape, env.features[:2]
    (60, (60, 5), ('cost', 'age_ms'))
    >>> for _ in range(3):  # every sensor at 1 mW until the horizon
    ...     obs, reward, terminated, truncated, infos = env.step(np.ones((60, 1)))
    >>> bool(truncated.all()), infos["final_info"]["length"][:2]
    (True, array([3, 3]))
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, scenario: Scenario | str | PathLike, episodes: int = 1,
                 **options: Unpack[EnvOptions]) -> None:
        self.parts = EnvParts(scenario, episodes, True, options)
        self.scenario = self.parts.sc
        self.episodes, self.subnetworks = episodes, self.parts.subnetworks
        self.num_envs = episodes * self.subnetworks
        self.features = self.parts.features
        self.single_observation_space = self.parts.obs_space((len(self.features),))
        self.single_action_space = self.parts.codec.space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    def _name(self, i: int) -> str:
        slot, subnetwork = divmod(i, self.subnetworks)
        return f"sub-environment {i} (episode slot {slot}, subnetwork {subnetwork})"

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start ``episodes`` episodes: with ``seed`` episodes 0 .. episodes - 1 of that seed
        (``options={"first_episode": k}``: from k on), without one the next ones.

        Parameters
        ----------
        seed : int, optional
            The seed of the episodes (default: the scenario's on the first reset).
        options : dict, optional
            ``{"first_episode": k}``: start at episode k of the seed.

        Returns
        -------
        observations : numpy.ndarray
            (num_envs, F): each agent's features.
        infos : dict
            Empty.
        """
        obs, rng = self.parts.reset(seed, options)
        if rng is not None:
            self._np_random, self._np_random_seed = rng, self.parts.seed
        return obs.reshape(self.num_envs, -1), {}

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                     dict[str, Any]]:
        """One ms of every episode with ``actions`` (one per sub-environment).

        Parameters
        ----------
        actions : array_like or dict
            One power per sub-environment ((num_envs, 1) mW, or level indices with
            ``power_levels``); with sub-band actions a dict of ``power`` and ``subbands``.

        Returns
        -------
        observations : numpy.ndarray
            (num_envs, F); of the next episode for the sub-environments whose episode ended.
        rewards : numpy.ndarray
            (num_envs,).
        terminated : numpy.ndarray
            (num_envs,) bool: the agent's plant fell (``terminate_on_fall``).
        truncated : numpy.ndarray
            (num_envs,) bool: the episode reached its horizon, or another of its plants fell.
        infos : dict
            On the step an episode ends: ``final_obs``, ``final_info`` (``episode``,
            ``length``, ``mean_lqr``) and their masks.

        Raises
        ------
        ValueError
            An action of the wrong shape or dtype, or a power outside [0, Pmax] (unless
            ``clip_actions``); the message names the first offending sub-environment.
        """
        p = self.parts
        power, mask = p.codec.decode(actions, self.num_envs, self._name)
        shape = (self.episodes, self.subnetworks)
        out = p.stepper.step(power.reshape(shape), None if mask is None else mask.reshape(shape))
        rewards = p.reward(out.cost, power.reshape(shape)).reshape(-1)
        infos: dict[str, Any] = {}
        if out.final_obs is not None and out.mean_lqr is not None:  # some slot ended
            ended = np.repeat(out.ended, self.subnetworks)
            final = out.final_obs.reshape(self.num_envs, -1)
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(ended):  # an episode's end only
                final_obs[i] = final[i]
            infos = {"final_obs": final_obs, "_final_obs": ended,
                     "final_info": {"episode": np.repeat(out.episode, self.subnetworks),
                                    "_episode": ended,
                                    "length": np.repeat(out.length, self.subnetworks),
                                    "_length": ended,
                                    "mean_lqr": out.mean_lqr.reshape(-1), "_mean_lqr": ended},
                     "_final_info": ended}
        return (out.obs.reshape(self.num_envs, -1), rewards, out.fallen.reshape(-1),
                out.truncated.reshape(-1), infos)

    def state(self) -> np.ndarray:
        """The global state of every episode, [episodes, N F]: all its agents' features."""
        return self.parts.stepper.global_state()

    @property
    def episode_index(self) -> np.ndarray:
        """The episode each sub-environment is in now, (num_envs,)."""
        return np.repeat(self.parts.stepper.episode, self.subnetworks)
