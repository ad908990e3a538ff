"""The paper's Table II beside ours: which of a scenario's schemes are comparable with the
paper's published p99 (the numbers themselves:
[`cosim.data.paper_results`][cosim.data.paper_results])."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from cosim.data import paper_results

if TYPE_CHECKING:  # pragma: no cover
    from cosim.scenario import Scenario

# our scheme names -> the paper's Table II row names
TABLE2_ROWS = {"no_interference": "no_interference", "cica": "cica", "fixed": "fixed_power",
               "rr5": "round_robin_I5", "rr10": "round_robin_I10", "mpr": "max_product_rate"}


def paper_p99(subnetworks: int) -> dict[str, float]:
    """The paper's Table II p99 column for this density, keyed by our scheme names
    (empty where the paper has no such density)."""
    t = paper_results()["table2_p99_mean_lqr"]
    if subnetworks not in t["densities"]:
        return {}
    i = t["densities"].index(subnetworks)
    return {ours: t[theirs][i] for ours, theirs in TABLE2_ROWS.items()}


PAPER_SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
"""The paper's scenario files, ``scenarios/n<N>.yaml`` (the setups behind Table II)."""


def _model(d: dict[str, Any]) -> dict[str, Any]:
    """A resolved scenario's model: everything but its name, schemes, seed and episodes."""
    return {k: v for k, v in d.items() if k not in ("name", "schemes", "seed", "episodes")}


def comparable_paper_p99(scenario: Scenario) -> tuple[dict[str, float], str]:
    """The paper's p99 for the schemes of ``scenario`` whose setup is the paper's, and a note
    for the rest (empty when every scheme is comparable).

    Comparable means: the model equals that of ``scenarios/n<N>.yaml`` (seed and episode
    count may differ; the horizon is the full one), and the scheme has a Table II row and
    the same parameters as the file's scheme of that name.
    """
    n = scenario.deployment.subnetworks
    paper = paper_p99(n)
    if not paper:
        return {}, ""
    path = PAPER_SCENARIOS / f"n{n}.yaml"
    try:
        from cosim.scenario import load_scenario

        reference = load_scenario(path).to_dict()
    except Exception:  # the files are not installed: nothing to compare against
        return {}, f"paper p99 not shown: {path} (the paper's setup) is not available"
    mine = scenario.to_dict()
    if _model(mine) != _model(reference):
        diff = sorted(k for k in set(_model(mine)) | set(_model(reference))
                      if _model(mine).get(k) != _model(reference).get(k))
        return {}, (f"paper p99 not shown: the setup differs from the paper's {path.name} "
                    f"in {', '.join(diff)}")
    shown = {name: p for name, p in paper.items()
             if mine["schemes"].get(name) is not None
             and mine["schemes"].get(name) == reference["schemes"].get(name)}
    others = [s.name for s in scenario.schemes if s.name not in shown]
    notes = [f"paper p99 '-': no comparable Table II row for {', '.join(others)}"] if others \
        else []
    evaluated = int(paper_results()["evaluation"]["episodes"])
    if shown and scenario.episodes < evaluated:  # a short run's p99 is a noisy estimate
        notes.append(f"the paper's p99 is over {evaluated} episodes, ours over "
                     f"{scenario.episodes}: compare with care")
    return shown, "; ".join(notes)
