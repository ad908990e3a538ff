"""The typed loader shared by scenario keys and scheme parameters; removed keys."""


import pytest

from cosim.scenario import ScenarioError, load_scenario
from tests.conftest import N30, ROOT, small


def test_scheme_parameters_get_the_scenario_type_messages():
    with pytest.raises(ScenarioError) as scheme_err:
        small("schemes.fixed.power_mw=true")
    with pytest.raises(ScenarioError) as scenario_err:
        small("radio.p_max_dbm=true")
    assert scheme_err.value.message == scenario_err.value.message == "must be a number, not True"
    assert scheme_err.value.key == "schemes.fixed.power_mw"
    with pytest.raises(ScenarioError, match="unknown parameter for round_robin"):
        small("schemes.rr5.power_mw=1")
    assert small("schemes.fixed.power_mw=2").scheme("fixed").params["power_mw"] == 2.0


def test_step_lengths_are_gone_but_old_files_load():
    from cosim.scenario.compat import OldKeyWarning

    # a committed run's scenario, saved before metrics.fallen_cost: it loads, with one warning
    with pytest.warns(OldKeyWarning, match="metrics.diverged_cost"):
        old = load_scenario(ROOT / "results" / "n30" / "scenario.yaml")
    assert old.deployment.subnetworks == 30 and "tti_ms" not in old.to_dict()["radio"]
    with pytest.raises(ScenarioError, match="sub-slots"):
        load_scenario(N30, overrides=["radio.tti_ms=0.5"])
    with pytest.raises(ScenarioError, match="plant step"):
        load_scenario(N30, overrides=["plant.sampling_ms=2"])


def _import_graph() -> dict[str, set[str]]:
    """module -> the cosim / viz modules it imports anywhere (also inside functions)."""
    import ast

    files = {".".join(f.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__"): f
             for pkg in ("cosim", "viz") for f in (ROOT / pkg).rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for mod, f in files.items():
        deps = set()
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                deps |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                deps |= {f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in files
                         else node.module for a in node.names}
        graph[mod] = {d for d in deps if d in files and d != mod}
    return graph


@pytest.mark.parametrize("a,b", [("cosim.recording", "viz.blueprint"),
                                 ("cosim.scenario", "cosim.schemes.base")])
def test_no_import_circle(a, b):
    graph = _import_graph()

    def reaches(src, dst, seen=()):
        return src == dst or any(reaches(n, dst, (*seen, src)) for n in graph[src]
                                 if n not in seen)

    assert not (reaches(a, b) and reaches(b, a)), f"{a} and {b} import each other"


def test_overrides_given_as_one_string_are_one_clear_line():
    from cosim.scenario import ScenarioError, load_scenario
    from tests.conftest import N30

    with pytest.raises(ScenarioError, match=r"overrides: must be a list of section.key=value "
                       r"strings, not one string \(give \['horizon_steps=5'\]\)"):
        load_scenario(N30, overrides="horizon_steps=5")
