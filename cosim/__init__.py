"""cosim: a discrete-event co-simulator of wireless networked control in dense 6G
in-factory subnetworks (Abode et al., "Control-Aware Transmit Power Allocation for 6G
In-Factory Subnetwork Control Systems").

    from cosim import load_scenario, simulate
    sc = load_scenario("scenarios/n30.yaml")
    res = simulate(sc, "cica", episodes=20, seed=1)
    res.mean_lqr           # [episode, plant]
"""


import importlib
from typing import Any

_LAZY = {"simulate": "engine", "SimulationResult": "results", "Trace": "results",
         "Scenario": "scenario", "ScenarioError": "scenario", "load_scenario": "scenario",
         "SchemeSpec": "scenario",
         # the extension API (docs/extending.md): what a plugin subclasses and sees
         "Scheme": "schemes.base", "SlotView": "schemes.base", "Allocation": "schemes.base",
         "Allocator": "schemes.base", "PowerPolicy": "schemes.base",
         "AllocationError": "errors", "SchemeFailure": "errors",
         "Policy": "policy", "Param": "policy", "PluginError": "registry"}
"""Names loaded from their module on first use, so ``import cosim`` (and ``cosim --help``)
stays fast."""

__all__ = ["Allocation", "AllocationError", "Allocator", "Param", "PluginError", "Policy",
           "PowerPolicy", "Scenario", "ScenarioError", "Scheme", "SchemeFailure", "SchemeSpec",
           "SimulationResult", "SlotView", "Trace", "load_scenario", "simulate"]
__version__ = "0.1.0"


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f"cosim.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'cosim' has no attribute {name!r}")
