from __future__ import annotations

import tempfile
from pathlib import Path

import pytest
from hypothesis import settings
from hypothesis.configuration import set_hypothesis_home_dir

from cosim.scenario import Scenario, load_scenario

# hypothesis: the same examples on every run (no flaky shrink hunts) and no example database
# (nothing written into the repository, no state carried between runs)
set_hypothesis_home_dir(Path(tempfile.gettempdir()) / "cosim-tests-hypothesis")  # its caches
settings.register_profile("cosim", derandomize=True, database=None, deadline=None)
settings.load_profile("cosim")

ROOT = Path(__file__).resolve().parents[1]
N30 = ROOT / "scenarios" / "n30.yaml"


def small(*overrides: str) -> Scenario:
    """The paper's N = 30 scenario shrunk to seconds: 6 subnetworks, 300 steps."""
    return load_scenario(N30, overrides=["deployment.subnetworks=6", "horizon_steps=300",
                                         "episodes=4", *overrides])


@pytest.fixture
def small_scenario() -> Scenario:
    return small()
