"""Scenario files: every key checked, messages that name the key."""

import textwrap

import pytest

from seasquirt.scenario import (Connection, ScenarioError, apply_overrides, builtin_scenarios,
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


# -- composition: extends lists, layers, unset, relative paths ------------------------
ACCELEROMETER_BY_HAND = """\
name = "lqg-accelerometer-by-hand"
extends = "autonomous-lqg"
[components.plant.parameters]
accelerometer_noise_std = 0.003
accelerometer_bias = 0.03
[components.estimator_depth.parameters]
accelerometer_noise = 0.003
[[connections]]
from = "plant.vertical_acceleration_measured"
to = "estimator_depth.acceleration"
"""


def test_an_extends_list_composes_layers_as_a_hand_written_scenario(tmp_path):
    composed = load_scenario(_write(tmp_path, 'name = "c"\nextends = ["autonomous-lqg", '
                                              '"autonomous-accelerometer"]\n'))
    by_hand = load_scenario(_write(tmp_path, ACCELEROMETER_BY_HAND, "by-hand.toml"))
    # The second base extends autonomous too; its layer must not bring PP back.
    assert composed.components["controller_depth"].fmu == "LQGController"
    assert composed.components["controller_heading"].parameters["q1"] == pytest.approx(1 / 3600)
    assert composed.components == by_hand.components
    assert composed.connections == by_hand.connections
    assert (composed.order, composed.record, composed.experiment) == \
        (by_hand.order, by_hand.record, by_hand.experiment)
    # autonomous's connections and the accelerometer's, once
    assert composed.connections == load_scenario("autonomous").connections + (
        Connection("plant.vertical_acceleration_measured", "estimator_depth.acceleration"),)


def test_name_and_description_are_not_inherited(tmp_path):
    scenario = load_scenario(_write(tmp_path, 'extends = "autonomous"\n', "mine.toml"))
    assert (scenario.name, scenario.description) == ("mine", "")


def _bases_setting_one_key(tmp_path):
    _write(tmp_path, GOOD, "root.toml")
    for name, schedule in (("a", "0 1 0 0"), ("b", "0 2 0 0")):
        _write(tmp_path, f'extends = "root.toml"\n[components.mission.parameters]\n'
                         f'schedule = "{schedule}"\n[components.probe.parameters]\n'
                         f'only_{name} = 1\n', f"{name}.toml")


@pytest.mark.parametrize("bases, schedule", [('["a.toml", "b.toml"]', "0 2 0 0"),
                                             ('["b.toml", "a.toml"]', "0 1 0 0")])
def test_the_later_layer_wins_where_two_set_one_key(tmp_path, bases, schedule):
    _bases_setting_one_key(tmp_path)
    scenario = load_scenario(_write(tmp_path, f"extends = {bases}\n", "top.toml"))
    assert scenario.components["mission"].parameters["schedule"] == schedule
    assert scenario.components["probe"].parameters == {"only_a": 1, "only_b": 1}


def test_an_extends_loop_fails_showing_the_chain(tmp_path):
    _write(tmp_path, 'extends = "b.toml"\n' + GOOD, "a.toml")
    _write(tmp_path, 'extends = ["a.toml"]\n', "b.toml")
    with pytest.raises(ScenarioError, match="loops back on itself") as error:
        load_scenario(str(tmp_path / "a.toml"))
    a, b = tmp_path.resolve() / "a.toml", tmp_path.resolve() / "b.toml"
    assert f"{a} -> {b} -> {a}" in str(error.value)


def test_unset_drops_an_inherited_parameter_before_the_files_own(tmp_path):
    text = ('extends = "autonomous"\n[components.controller_depth]\n'
            'unset = ["channel"]\n[components.estimator_depth]\nunset = ["channel"]\n'
            'parameters = { channel = "heading" }\n')
    scenario = load_scenario(_write(tmp_path, text))
    assert scenario.components["controller_depth"].parameters == {}
    # unset applies before this file's own parameters, so they stay
    assert scenario.components["estimator_depth"].parameters == {"channel": "heading",
                                                                 "pitch_speed": 2.0}
    assert load_scenario("autonomous").components["controller_depth"].parameters == \
        {"channel": "depth"}


def test_unset_of_a_parameter_no_base_sets_is_named(tmp_path):
    text = 'extends = "autonomous"\n[components.controller_depth]\nunset = ["chanel"]\n'
    with pytest.raises(ScenarioError, match=r"components.controller_depth.unset names 'chanel',"
                                            r" which no base scenario sets \(its bases set "
                                            r"\['channel'\]\)"):
        load_scenario(_write(tmp_path, text))
    with pytest.raises(ScenarioError, match="must be a list of parameter names"):
        load_scenario(_write(tmp_path, text.replace('["chanel"]', '"channel"')))


def test_unset_of_the_plants_former_model_names_dynamics(tmp_path):
    text = 'extends = "depth-step"\n[components.plant]\nunset = ["model"]\n'
    with pytest.raises(ScenarioError, match="'model' was renamed to 'dynamics': unset "
                                            "'dynamics'"):
        load_scenario(_write(tmp_path, text))


def test_parameters_remember_the_file_that_set_them(tmp_path):
    path = _write(tmp_path, 'extends = "autonomous-lqg"\n[components.plant.parameters]\n'
                            'net_buoyancy = 0.1\n')
    scenario = load_scenario(path)
    builtins = builtin_scenarios()
    assert scenario.components["plant"].origins["net_buoyancy"] == path
    assert scenario.components["plant"].origins["dynamics"] == str(builtins["autonomous"])
    assert scenario.components["controller_heading"].origins["q1"] == \
        str(builtins["autonomous-lqg"])
    overridden = apply_overrides(scenario, ["plant.dynamics=reduced"])
    assert "dynamics" not in overridden.components["plant"].origins


def test_relative_paths_resolve_against_the_file_that_writes_them(tmp_path, monkeypatch):
    (tmp_path / "vehicle" / "sub").mkdir(parents=True)
    fmu = tmp_path / "vehicle" / "sub" / "Mine.fmu"
    fmu.write_bytes(b"not read at load time")
    _write(tmp_path / "vehicle", 'extends = "autonomous"\n[components.controller_depth]\n'
                                 'fmu = "sub/Mine.fmu"\nunset = ["channel"]\n', "base.toml")
    top = _write(tmp_path, 'extends = "vehicle/base.toml"\n', "top.toml")
    monkeypatch.chdir(tmp_path / "vehicle" / "sub")  # the current folder plays no part
    scenario = load_scenario(top)
    assert scenario.components["controller_depth"].fmu == str(fmu.resolve())
    assert scenario.components["controller_depth"].parameters == {}


def test_a_missing_file_says_where_it_looked_and_who_named_it(tmp_path):
    named_by = _write(tmp_path, 'extends = "autonomous"\n[components.controller_depth]\n'
                                'fmu = "Mine.fmu"\n')
    with pytest.raises(ScenarioError) as error:
        load_scenario(named_by)
    assert str(error.value) == (f"{named_by}: components.controller_depth.fmu = 'Mine.fmu': "
                                f"no such file {tmp_path.resolve() / 'Mine.fmu'} (a relative "
                                "path is resolved against the folder of the file that names it)")
    named_by = _write(tmp_path, 'extends = "my-base.toml"\n', "derived.toml")
    with pytest.raises(ScenarioError, match=f"{named_by}: extends 'my-base.toml': no such file "
                                            f"{tmp_path.resolve() / 'my-base.toml'}"):
        load_scenario(named_by)
    with pytest.raises(ScenarioError, match="extends 'autonomus' is not a built-in scenario; "
                                            "did you mean 'autonomous'"):
        load_scenario(_write(tmp_path, 'extends = "autonomus"\n'))
    with pytest.raises(ScenarioError, match=r"scenario file 'nowhere.toml' does not exist "
                                            r"\(looked for /"):
        load_scenario("nowhere.toml")


def test_a_base_files_misspelt_key_names_the_base(tmp_path):
    base = _write(tmp_path, GOOD.replace("fmu = \"Probe\"", "fmu = \"Probe\"\nunsett = []"),
                  "base.toml")
    with pytest.raises(ScenarioError, match=f"{base}: unknown key 'unsett' in "
                                            r"\[components.probe\]; did you mean 'unset'"):
        load_scenario(_write(tmp_path, 'extends = "base.toml"\n'))


def test_a_campaign_specs_scenario_path_resolves_beside_the_spec(tmp_path, monkeypatch):
    from seasquirt.campaign import load_campaign

    (tmp_path / "study" / "vehicles").mkdir(parents=True)
    _write(tmp_path / "study" / "vehicles", 'extends = "depth-step"\nname = "mine"\n', "mine.toml")
    spec = _write(tmp_path / "study", 'scenario = "vehicles/mine.toml"\n', "spec.toml")
    monkeypatch.chdir(tmp_path)
    assert load_campaign(spec).scenario == str(tmp_path.resolve() / "study/vehicles/mine.toml")
    missing = _write(tmp_path / "study", 'scenario = "mine.toml"\n', "missing.toml")
    with pytest.raises(ScenarioError, match=f"{missing}: scenario = 'mine.toml': no such file "
                                            f"{tmp_path.resolve() / 'study' / 'mine.toml'}"):
        load_campaign(missing)


@pytest.mark.parametrize("name, law", [("autonomous-lqg-accelerometer", "LQGController"),
                                       ("autonomous-sm-accelerometer", "SlidingModeController")])
def test_the_built_in_compositions_fly_their_law_with_the_accelerometer(name, law):
    from seasquirt.campaign import load_campaign

    scenario = load_scenario(name)
    law_only, accelerometer = (load_scenario(n) for n in (name.rsplit("-", 1)[0],
                                                          "autonomous-accelerometer"))
    for channel in ("controller_depth", "controller_heading"):
        assert scenario.components[channel] == law_only.components[channel]
        assert scenario.components[channel].fmu == law
    for component in ("plant", "estimator_depth"):
        assert scenario.components[component] == accelerometer.components[component]
    assert scenario.connections == accelerometer.connections
    spec = load_campaign(f"learning-{name.split('-', 1)[1]}")
    assert spec.scenario == name and spec.runs == 1000


def test_a_profile_goes_over_what_the_bases_set_and_under_the_files_own(tmp_path):
    from seasquirt_fmus.common.profiles import THESIS_CONTROLLER, THESIS_DEPTH_ESTIMATOR

    path = _write(tmp_path, 'extends = "autonomous"\nprofile = "thesis"\n'
                            '[components.controller_heading.parameters]\nfeedforward = true\n')
    scenario = load_scenario(str(path))
    depth = scenario.components["estimator_depth"].parameters
    # autonomous sets pitch_speed = 2.0; the profile's 0.0 goes over it
    assert {k: depth[k] for k in THESIS_DEPTH_ESTIMATOR} == THESIS_DEPTH_ESTIMATOR
    assert scenario.components["estimator_heading"].parameters == {"channel": "heading"}
    thesis = THESIS_CONTROLLER["PolePlacementController"]
    assert {k: scenario.components["controller_depth"].parameters[k]
            for k in thesis} == thesis
    assert scenario.components["controller_heading"].parameters["feedforward"] is True
    # the built-in baseline is this profile over autonomous, nothing else
    baseline = load_scenario("autonomous-baseline")
    assert baseline.components["controller_depth"].parameters == \
        scenario.components["controller_depth"].parameters


def test_an_unknown_profile_is_named_with_the_known_ones(tmp_path):
    path = _write(tmp_path, 'extends = "autonomous"\nprofile = "thesys"\n')
    with pytest.raises(ScenarioError, match="profile = 'thesys' is not one of 'thesis', "
                                            "'default', 'accelerometer'; did you mean 'thesis'"):
        load_scenario(str(path))
