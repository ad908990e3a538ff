from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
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


def per_episode(result, metrics: tuple[str, ...] = ("sinr_db", "delivered", "fallen",
                                                  "median_cost")) -> np.ndarray:
    """Table II's metrics of a result episode by episode, [metric, episode]: the mean SINR in
    dB of its transmissions, the delivered share, the fallen share and the median cost."""
    values = {
        "sinr_db": lambda: result.sinr_db_sum / np.maximum(result.tx_count, 1),
        "delivered": lambda: result.delivered.sum(1) / result.generated.sum(1),
        "fallen": lambda: (result.mean_lqr > result.fallen_cost).mean(1),
        "median_cost": lambda: np.median(result.mean_lqr, axis=1)}
    return np.stack([values[name]() for name in metrics])


def small(*overrides: str) -> Scenario:
    """The paper's N = 30 scenario shrunk to seconds: 6 subnetworks, 300 steps."""
    return load_scenario(N30, overrides=["deployment.subnetworks=6", "horizon_steps=300",
                                         "episodes=4", *overrides])


@pytest.fixture
def small_scenario() -> Scenario:
    return small()
