"""The environments in Gymnasium's registry: ``gymnasium.make("cosim/Subnetworks-v0",
scenario=...)`` (one episode, a joint action: [`SubnetworkEnv`][cosim.rl.single.SubnetworkEnv]) and
``gymnasium.make_vec("cosim/Subnetworks-v0", num_envs=E * N, scenario=...)`` (every
subnetwork of E episodes, parameter sharing:
[`SubnetworkVecEnv`][cosim.rl.vector.SubnetworkVecEnv]), registered when [`cosim.rl`][cosim.rl] is
imported, so ``gymnasium.make("cosim.rl:cosim/ Subnetworks-v0", ...)`` finds them without an import
of its own (Gymnasium's convention for packages, as procgen's port does)."""

from __future__ import annotations

from os import PathLike
from typing import Any

ENV_ID = "cosim/Subnetworks-v0"


def register() -> None:
    """Register ``ENV_ID`` with its single and vector entry points (once).

    Importing [`cosim.rl`][cosim.rl] calls it; calling it again changes nothing.

    Examples
    --------
    >>> import gymnasium
    >>> from cosim.rl.registration import ENV_ID, register
    >>> register()
    >>> spec = gymnasium.spec(ENV_ID)
    >>> spec.entry_point, spec.vector_entry_point
    ('cosim.rl.single:SubnetworkEnv', 'cosim.rl.registration:make_vector')
    """
    import gymnasium

    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="cosim.rl.single:SubnetworkEnv",
                           vector_entry_point="cosim.rl.registration:make_vector")


def make_vector(num_envs: int, scenario: Any, overrides: tuple[str, ...] | list[str] = (),
                **kwargs: Any) -> Any:
    """The vector entry point: ``num_envs`` sub-environments are the N subnetworks of
    ``num_envs / N`` episodes (``ValueError`` when N does not divide it).

    Parameters
    ----------
    num_envs : int
        Sub-environments: a multiple of the scenario's N.
    scenario : Scenario, str or os.PathLike
        A loaded scenario or the path of one.
    overrides : Sequence[str], optional
        ``section.key=value`` overrides of a scenario path.
    **kwargs
        The other arguments of [`SubnetworkVecEnv`][cosim.rl.vector.SubnetworkVecEnv].

    Returns
    -------
    SubnetworkVecEnv
        ``num_envs / N`` episodes of N agents.

    Raises
    ------
    ValueError
        ``num_envs`` is not a multiple of N.

    Examples
    --------
    >>> import gymnasium
    >>> import cosim.rl  # registers cosim/Subnetworks-v0
    >>> envs = gymnasium.make_vec("cosim/Subnetworks-v0", num_envs=60,
    ...                           scenario="scenarios/n30.yaml", overrides=["horizon_steps=2"])
    >>> envs.num_envs, envs.episodes
    (60, 2)
    """
    from cosim.rl.vector import SubnetworkVecEnv
    from cosim.scenario import Scenario, load_scenario

    sc = scenario if isinstance(scenario, Scenario) else load_scenario(
        scenario if isinstance(scenario, str | PathLike) else str(scenario),
        overrides=list(overrides))
    n = sc.deployment.subnetworks
    if num_envs < n or num_envs % n:
        raise ValueError(f"num_envs={num_envs}: the sub-environments are the {n} subnetworks "
                         f"of each episode, so num_envs must be a multiple of {n}")
    return SubnetworkVecEnv(sc, episodes=num_envs // n, **kwargs)
