"""Scenario files: every key checked, messages that name the key."""

import textwrap

import pytest

from seasquirt.scenario import (ScenarioError, apply_overrides, builtin_scenarios,
                                component_seed, load_scenario)

GOOD = """\
name = "t"
[experiment]
stop_time = 10.0
seed = 3
[components.mission]
fmu = "MissionSchedule"
parameters = { schedule = "0 1 0 0" }
[components.probe]
fmu = "Probe"
[[connections]]
from = "mission.depth_command"
to = "probe.u"
"""


def _write(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return str(path)


def test_good_scenario_loads(tmp_path):
    scenario = load_scenario(_write(tmp_path, GOOD))
    assert scenario.experiment.steps == 50
    assert scenario.order == ("mission", "probe")
    assert scenario.connections[0].target_variable == "u"


@pytest.mark.parametrize("typo, named", [
    ("stop_tme = 10.0", "stop_tme"),
    ("sed = 3", "sed"),
])
def test_misspelt_experiment_key_is_named_with_a_suggestion(tmp_path, typo, named):
    text = GOOD.replace("stop_time = 10.0", typo) if "stop" in typo else GOOD.replace("seed = 3", typo)
    with pytest.raises(ScenarioError) as error:
        load_scenario(_write(tmp_path, text))
    message = str(error.value)
    assert repr(named) in message and "[experiment]" in message
    assert "did you mean" in message


def test_misspelt_top_level_and_component_keys(tmp_path):
    with pytest.raises(ScenarioError, match="'conections'.*did you mean 'connections'"):
        load_scenario(_write(tmp_path, GOOD.replace("[[connections]]", "[[conections]]")))
    with pytest.raises(ScenarioError, match="'paramters'.*components.mission"):
        load_scenario(_write(tmp_path, GOOD.replace("parameters = {", "paramters = {")))


def test_unknown_component_in_connection_is_named(tmp_path):
    with pytest.raises(ScenarioError, match="unknown component 'misson'.*did you mean 'mission'"):
        load_scenario(_write(tmp_path, GOOD.replace('from = "mission.', 'from = "misson.')))


def test_input_fed_twice_is_rejected(tmp_path):
    text = GOOD + '[[connections]]\nfrom = "mission.heading_command"\nto = "probe.u"\n'
    with pytest.raises(ScenarioError, match="fed twice"):
        load_scenario(_write(tmp_path, text))


def test_bad_experiment_values(tmp_path):
    with pytest.raises(ScenarioError, match="communication_step"):
        load_scenario(_write(tmp_path, GOOD.replace("seed = 3", "communication_step = 0.07")))
    with pytest.raises(ScenarioError, match="mode"):
        load_scenario(_write(tmp_path, GOOD.replace("seed = 3", 'mode = "jacobbi"')))
    with pytest.raises(ScenarioError, match="stop_time"):
        load_scenario(_write(tmp_path, GOOD.replace("stop_time = 10.0", "stop_time = nan")))
    scenario = load_scenario(_write(tmp_path, GOOD.replace("seed = 3", "communication_step = 0.05")))
    assert scenario.experiment.steps == 200


def test_unknown_scenario_is_named():
    with pytest.raises(ScenarioError, match="unknown scenario 'no-such-thing'"):
        load_scenario("no-such-thing")


def test_extends_merges_and_rewires(tmp_path):
    base = _write(tmp_path, GOOD, "base.toml")
    derived = _write(tmp_path, f'''\
        extends = "{base}"
        name = "derived"
        [experiment]
        stop_time = 20.0
        [components.mission.parameters]
        schedule = "0 2 0 0"
        [[connections]]
        from = "mission.speed_command"
        to = "probe.u"
        ''', "derived.toml")
    scenario = load_scenario(derived)
    assert scenario.name == "derived"
    assert scenario.experiment.stop_time == 20.0 and scenario.experiment.seed == 3
    assert scenario.components["mission"].parameters["schedule"] == "0 2 0 0"
    assert [c.source for c in scenario.connections] == ["mission.speed_command"]


def test_overrides_parse_values(tmp_path):
    scenario = load_scenario(_write(tmp_path, GOOD))
    changed = apply_overrides(scenario, ["probe.gain=2.5", "mission.schedule=0 3 0 0",
                                         "probe.flag=true"])
    assert changed.components["probe"].parameters == {"gain": 2.5, "flag": True}
    assert changed.components["mission"].parameters["schedule"] == "0 3 0 0"
    assert scenario.components["probe"].parameters == {}
    with pytest.raises(ScenarioError, match="unknown component 'prob'"):
        apply_overrides(scenario, ["prob.gain=1"])


def test_component_seeds_are_deterministic_and_distinct():
    assert component_seed(1, "estimator_depth") == component_seed(1, "estimator_depth")
    assert component_seed(1, "estimator_depth") != component_seed(1, "estimator_heading")
    assert component_seed(1, "plant") != component_seed(2, "plant")


def test_builtin_scenarios_all_load():
    names = builtin_scenarios()
    assert "depth-step" in names
    for name in names:
        load_scenario(name)
