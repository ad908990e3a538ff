"""The paper's published numbers (``cosim/data/paper-results.json``, a copy of
shared/reference/paper-results.json): Table II, the training specification, Fig. 2."""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from typing import Any

# our scheme names -> the paper's Table II row names
TABLE2_ROWS = {"no_interference": "no_interference", "cica": "cica", "fixed": "fixed_power",
               "rr5": "round_robin_I5", "rr10": "round_robin_I10", "mpr": "max_product_rate"}


@cache
def paper_results() -> dict[str, Any]:
    """The whole file, parsed once per process (treat it as read-only)."""
    return json.loads(resources.files("cosim.data").joinpath("paper-results.json").read_text())


def paper_p99(subnetworks: int) -> dict[str, float]:
    """The paper's Table II p99 column for this density, keyed by our scheme names
    (empty where the paper has no such density)."""
    t = paper_results()["table2_p99_mean_lqr"]
    if subnetworks not in t["densities"]:
        return {}
    i = t["densities"].index(subnetworks)
    return {ours: t[theirs][i] for ours, theirs in TABLE2_ROWS.items()}
