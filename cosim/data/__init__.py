"""The paper's published numbers, ``cosim/data/paper-results.json``: Table II (p99 of the
mean LQR cost per scheme and density), the training specification of Sec. IV-A3 (trials,
start-up trials, EI candidates, episodes, the search ranges K and Lambda), the learned CICA
policy (k*, eta0*), the evaluation setup and Fig. 2's curve. Transcribed from the paper
"Control-Aware Transmit Power Allocation for 6G In-Factory Subnetwork Control Systems"; this
file is the one place cosim reads them from."""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from typing import Any


@cache
def paper_results() -> dict[str, Any]:
    """The whole file, parsed once per process (treat it as read-only)."""
    return json.loads(resources.files("cosim.data").joinpath("paper-results.json").read_text())
