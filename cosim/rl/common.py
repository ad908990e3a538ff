"""What the three environments share: the scenario, the stepper, the action codec, the
reward, the observation space, and seeding."""

from __future__ import annotations

from collections.abc import Sequence
from os import PathLike
from typing import Any, TypedDict

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding

from cosim.radio import dbm_to_mw
from cosim.rl.actions import ActionCodec
from cosim.rl.observe import feature_lows
from cosim.rl.rewards import Reward
from cosim.rl.stepper import EpisodeStepper
from cosim.scenario import Scenario, load_scenario


class AgentOptions(TypedDict, total=False):
    """The keyword options of the single-agent environment (their meaning and defaults:
    [`SubnetworkVecEnv`][cosim.rl.vector.SubnetworkVecEnv]; the defaults are
    [`DEFAULTS`][cosim.rl.common.DEFAULTS])."""

    terminate_on_fall: bool
    power_levels: int | None
    p_min_dbm: float
    subband_actions: bool | None
    clip_actions: bool
    reward: str
    power_penalty: float
    overrides: Sequence[str]
    subbands_from: str | None


class EnvOptions(AgentOptions, total=False):
    """The keyword options of the multi-agent environments: the single agent's and
    ``team_reward``."""

    team_reward: bool | float


DEFAULTS: EnvOptions = {
    "terminate_on_fall": False, "power_levels": None, "p_min_dbm": -40.0,
    "subband_actions": None, "clip_actions": False, "reward": "cost", "power_penalty": 0.0,
    "team_reward": False, "overrides": (), "subbands_from": None}
"""Every option's default, in one place for the three environments."""


class EnvParts:
    """The pieces of an environment, from the scenario, the episodes stepped together, whether
    they reset themselves and the constructor's keyword ``options`` (see
    [`cosim.rl.SubnetworkVecEnv`][cosim.rl.vector.SubnetworkVecEnv] for their meaning; an
    unknown one is a TypeError, as for any keyword argument)."""

    def __init__(self, scenario: Scenario | str | PathLike, episodes: int, autoreset: bool,
                 options: EnvOptions) -> None:
        unknown = sorted(set(options) - set(DEFAULTS))
        if unknown:
            raise TypeError(f"unexpected keyword argument {unknown[0]!r} (known: "
                            f"{', '.join(DEFAULTS)})")
        given: dict[str, Any] = {**DEFAULTS, **options}
        overrides, subband_actions = given["overrides"], given["subband_actions"]
        if isinstance(scenario, Scenario):
            if overrides:
                raise ValueError("overrides apply to a scenario path, not a loaded Scenario")
            self.sc = scenario
        else:
            self.sc = load_scenario(scenario, overrides=list(overrides))
        allocator = self._allocator(given["subbands_from"], subband_actions)
        if allocator is not None:
            subband_actions = False  # the allocator's sub-bands; the agents' powers
        self.stepper = EpisodeStepper(self.sc, episodes, given["terminate_on_fall"], autoreset,
                                      allocator)
        stepper = self.stepper
        self.subnetworks, self.subbands = stepper.subnetworks, stepper.subbands
        self.horizon_steps = stepper.horizon_steps
        self.codec = ActionCodec(float(dbm_to_mw(self.sc.radio.p_max_dbm)), self.subbands,
                                 given["power_levels"], given["p_min_dbm"], subband_actions,
                                 given["clip_actions"])
        self.reward = Reward(given["reward"], given["power_penalty"], given["team_reward"])
        self.features = self.stepper.features
        self.seed: int | None = None

    def _allocator(self, name: str | None, subband_actions: bool | None) -> Any:
        """The scenario's subband scheme ``name`` whose allocator (a built-in or a plugin)
        chooses the sub-bands while the agents choose the powers."""
        if name is None:
            return None
        from cosim.schemes import make_scheme

        spec = self.sc.scheme(name)
        if spec.kind != "subband" or self.sc.radio.subbands < 2:
            raise ValueError(f"subbands_from={name!r}: needs a kind: subband scheme and "
                             f"radio.subbands >= 2 (it is {spec.kind}, K = "
                             f"{self.sc.radio.subbands})")
        if subband_actions:
            raise ValueError("subbands_from and subband_actions=True both choose the "
                             "sub-bands; give one")
        from cosim.engine import sparse_refusal
        from cosim.sizing import medium_choice

        refused = sparse_refusal(spec) if medium_choice(self.sc)[0] == "sparse" else None
        if refused is not None:
            raise ValueError(f"subbands_from={name!r}: {refused[0]}: {refused[1]}, which the "
                             "sparse medium does not hold; set radio.interference.medium: dense")
        return make_scheme(spec.name, spec.kind, spec.params)

    def obs_space(self, shape: tuple[int, ...]) -> spaces.Box:
        """Observations are real features in their units ([`cosim.rl.observe`][cosim.rl.observe]),
        bounded below ([`feature_lows`][cosim.rl.observe.feature_lows]), not above (costs, SINRs and
        interference have no finite bound in the model); ``shape`` ends with F or is a
        multiple of F."""
        lows = feature_lows(self.subbands, self.stepper.noise_mw, self.stepper.classes)
        low = np.resize(lows, int(np.prod(shape))).reshape(shape)
        return spaces.Box(low, np.full(shape, np.inf), shape, dtype=np.float64)

    def reset(self, seed: int | None, options: dict[str, Any] | None
              ) -> tuple[np.ndarray, np.random.Generator | None]:
        """Reset the stepper: with ``seed`` the episodes ``first_episode`` (option, default
        0; other options are ignored, as PettingZoo's API test expects), ... of that cosim
        seed ([`cosim.engine.simulate`][cosim.engine.simulate]'s seed); without one the next
        episodes of the last seed (a seed drawn from fresh entropy the first time).
        Returns the observation [E, N, F] and the new ``np_random`` (or ``None``: unchanged)."""
        first = (options or {}).get("first_episode")  # other keys: not ours, ignored
        if isinstance(seed, np.integer):
            seed = int(seed)
        if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool)
                                 or seed < 0):
            raise ValueError(f"seed must be one whole number >= 0 for the whole batch (episode "
                             f"i of the batch draws from its own streams), got {seed!r}")
        rng = None
        if seed is not None or self.seed is None:
            rng, drawn = seeding.np_random(seed)
            self.seed = int(seed) if seed is not None else int(drawn % 2**31)
            start = 0
        else:
            start = self.stepper.next_episode
        if first is not None:
            if int(first) != first or first < 0:
                raise ValueError(f"first_episode must be a whole number >= 0, got {first!r}")
            start = int(first)
        return self.stepper.reset(self.seed, start), rng
