"""cosim: a discrete-event co-simulator of wireless networked control in dense 6G
in-factory subnetworks (Abode et al., "Control-Aware Transmit Power Allocation for 6G
In-Factory Subnetwork Control Systems").

    from cosim import load_scenario, simulate
    sc = load_scenario("scenarios/n30.yaml")
    res = simulate(sc, "cica", episodes=20, seed=1)
    res.mean_lqr           # [episode, plant]
"""

from cosim.engine import simulate
from cosim.results import SimulationResult, Trace
from cosim.scenario import Scenario, ScenarioError, load_scenario

__all__ = ["Scenario", "ScenarioError", "SimulationResult", "Trace", "load_scenario", "simulate"]
__version__ = "0.1.0"
