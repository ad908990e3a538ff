from __future__ import annotations

from pathlib import Path

import pytest

from cosim.scenario import Scenario, load_scenario

ROOT = Path(__file__).resolve().parents[1]
N30 = ROOT / "scenarios" / "n30.yaml"


def small(*overrides: str) -> Scenario:
    """The paper's N = 30 scenario shrunk to seconds: 6 subnetworks, 300 steps."""
    return load_scenario(N30, overrides=["deployment.subnetworks=6", "horizon_steps=300",
                                         "episodes=4", *overrides])


@pytest.fixture
def small_scenario() -> Scenario:
    return small()
