"""Sweeps pass typed policies: fixed ones as the policy object, learned ones as search ranges
by parameter name; a policy of four parameters (as the control-aware one) goes through
the spec, the plan, the workers' tasks, the store and the table without k or eta0."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

import cosim.schemes as schemes
from cosim.policy import Param, Policy
from cosim.scenario import ScenarioError
from cosim.schemes.base import Allocation, Scheme, SlotView
from cosim.schemes.cica import CicaPolicy
from cosim.sweep.execute import run_task
from cosim.sweep.plan import make_plan
from cosim.sweep.spec import spec_from_dict
from cosim.sweep.store import Store
from cosim.sweep.table import results_table
from tests.conftest import N30

SMALL = {"deployment.subnetworks": 3, "horizon_steps": 40}


def test_fixed_and_learned_entries_are_typed(tmp_path):
    spec = spec_from_dict({
        "scenario": str(N30), "schemes": ["paper", "learned", "narrow"], "set": SMALL,
        "policies": {"paper": {"k": 0.12, "eta0": 56},
                     "learned": {"train": "cell", "trials": 3},
                     "narrow": {"train": "cell", "trials": 3, "eta0_range": [10, 90]}},
    }, path=str(tmp_path / "s.yaml"))
    paper, learned, narrow = (spec.policies[n] for n in ("paper", "learned", "narrow"))
    assert paper.policy == CicaPolicy.paper() and not paper.learned and paper.kind == "cica"
    assert learned.policy is None and learned.ranges == {"k": (0, 1), "eta0": (0, 200)}
    assert narrow.ranges == {"k": (0, 1), "eta0": (10.0, 90.0)}
    assert spec.resolved["policies"]["narrow"]["eta0_range"] == [10.0, 90.0]
    plan = make_plan(spec)
    assert plan.points[0].scenario.scheme("paper").params == {
        **plan.points[0].scenario.scheme("cica").params}
    for bad, message in [({"k": 0.1, "eta0": -1}, "policies.p.eta0: must be >= 0"),
                         ({"k": 0.1, "eta0": 5, "zeta": 1}, "policies.p.zeta: unknown key"),
                         ({"train": "cell", "k_range": [0.5, 0.2]},
                          "policies.p.k_range: must be [low, high] with 0 <= low < high"),
                         ({"train": "cell", "kind": "fixed"}, "policies.p.kind: must be a "
                          "scheme kind with a tunable policy")]:
        with pytest.raises(ScenarioError, match=message.replace("[", r"\[")):
            spec_from_dict({"scenario": str(N30), "schemes": ["p"], "policies": {"p": bad}},
                           path="s.yaml")


@dataclass(frozen=True)
class QuadPolicy(Policy):
    """A stand-in for a four-parameter policy."""

    a: float
    b: float
    c: float
    d: float

    kind = "quad"
    PARAMS = tuple(Param(n, (0.0, 2.0), lambda v: v > 0, "must be > 0", n)
                   for n in ("a", "b", "c", "d"))


class Quad(Scheme):
    kind = "quad"
    POLICY = QuadPolicy
    PARAMS = {n: (float, 1.0, lambda v: v > 0, "must be > 0") for n in "abcd"}

    def allocate(self, view: SlotView) -> Allocation:
        p = self.params
        power = min(view.p_max_mw, p["a"] * p["b"] / (p["c"] + p["d"]))
        return Allocation(np.full(view.nonempty.shape, power), view.nonempty)


@pytest.fixture
def quad(monkeypatch):
    monkeypatch.setitem(schemes.SCHEME_KINDS, "quad", Quad)
    monkeypatch.setitem(schemes.POLICIES, "quad", QuadPolicy)


def test_a_four_parameter_policy_runs_through_the_sweep(tmp_path, quad):
    spec = spec_from_dict({
        "scenario": str(N30), "schemes": ["cica", "q_fixed", "q_learned"], "episodes": 2,
        "set": {**SMALL, "schemes.quad.kind": "quad"},
        "policies": {"q_fixed": {"scheme": "quad", "a": 0.5, "b": 1, "c": 1, "d": 1},
                     "q_learned": {"scheme": "quad", "train": {"set": {}}, "trials": 1,
                                   "c_range": [0.5, 1.5]}},
    }, path=str(tmp_path / "s.yaml"))
    fixed, learned = spec.policies["q_fixed"], spec.policies["q_learned"]
    assert fixed.policy == QuadPolicy(0.5, 1.0, 1.0, 1.0) and fixed.kind == "quad"
    assert learned.kind == "quad" and learned.ranges == {
        "a": (0, 2), "b": (0, 2), "c": (0.5, 1.5), "d": (0, 2)}
    assert spec.resolved["policies"]["q_fixed"] == {"scheme": "quad", "kind": "quad", "a": 0.5,
                                                    "b": 1.0, "c": 1.0, "d": 1.0}
    plan = make_plan(spec)
    assert list(plan.trainings) == ["q_learned"] and plan.sha == make_plan(spec).sha
    chosen = QuadPolicy(a=2.0, b=1.0, c=1.0, d=1.0)  # as a training would store it
    store = Store.open(tmp_path / "out", plan.sha, spec.resolved)
    store.put_training("q_learned", {"policy": chosen, "trial": 0})
    assert store.policy("q_learned", "quad") == chosen
    assert store.db.execute("SELECT k, eta0 FROM trainings").fetchall() == [(0.0, 0.0)]
    sc = plan.points[0].scenario
    for task in plan.tasks:
        pol = chosen if task.training else None
        payload, wall, worker = run_task(sc, task.scheme, pol, "quad" if pol else None,
                                         task.first, task.n)
        store.put_task(task.key, task.point, task.scheme, task.first, task.n, wall, worker,
                       payload)
    df = results_table(plan, store).set_index("scheme")
    assert list(df.columns[-7:]) == ["k", "eta0", "a", "b", "c", "d", "wall_s"]
    assert df.loc["cica", ["k", "eta0"]].tolist() == [0.12, 56.0]
    assert df.loc["q_fixed", ["a", "b", "c", "d"]].tolist() == [0.5, 1.0, 1.0, 1.0]
    assert df.loc["q_learned", ["a", "b", "c", "d"]].tolist() == [2.0, 1.0, 1.0, 1.0]
    assert df.loc["q_learned", "kind"] == "quad" and np.isnan(df.loc["q_fixed", "k"])
    # powers 0.25 mW and 1 mW (= Pmax): the learned row transmits louder, as the policy says
    assert df.loc["q_learned", "mean_sinr_db"] != df.loc["q_fixed", "mean_sinr_db"]
    store.close()
