"""Reinforcement-learning environments on cosim's own engine: a Gymnasium ``VectorEnv``
for parameter sharing ([`SubnetworkVecEnv`][cosim.rl.vector.SubnetworkVecEnv]), a PettingZoo
``ParallelEnv`` ([`SubnetworkParallelEnv`][cosim.rl.parallel.SubnetworkParallelEnv]) and a single
Gymnasium ``Env`` with a joint action ([`SubnetworkEnv`][cosim.rl.single.SubnetworkEnv]). One step
is one ms of every episode, run by the engine's event streams and kernels with the agents' powers as
the scheme ([`cosim.rl.stepper`][cosim.rl.stepper]); docs/rl.md. Needs ``gymnasium`` (and
``pettingzoo`` for the parallel one): ``pip install -e ".[rl]"``."""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {"SubnetworkVecEnv": "vector", "SubnetworkParallelEnv": "parallel",
         "SubnetworkEnv": "single", "EpisodeStepper": "stepper"}

__all__ = ["EpisodeStepper", "SubnetworkEnv", "SubnetworkParallelEnv", "SubnetworkVecEnv"]


try:  # Gymnasium's registry: gymnasium.make("cosim/Subnetworks-v0", scenario=...)
    from cosim.rl.registration import register as _register

    _register()
except ModuleNotFoundError as _exc:  # without gymnasium: the error comes on first use
    if _exc.name != "gymnasium":
        raise


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        try:
            module = importlib.import_module(f"cosim.rl.{_LAZY[name]}")
        except ModuleNotFoundError as exc:
            if exc.name in ("gymnasium", "pettingzoo"):
                raise ModuleNotFoundError(
                    f"cosim.rl.{name} needs {exc.name}: pip install -e \".[rl]\" (or "
                    f"pip install {exc.name})", name=exc.name) from exc
            raise
        return getattr(module, name)
    raise AttributeError(f"module 'cosim.rl' has no attribute {name!r}")
