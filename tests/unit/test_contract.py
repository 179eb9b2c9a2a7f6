"""Role contracts, wildcard gaps and the explained fmpy validation messages."""

from types import SimpleNamespace

import pytest
from fmpy.validation import validate_fmu

from seasquirt import contract
from seasquirt.scenario import load_scenario
from seasquirt_fmus.common import ports

_VARIABLE_XML = {
    "boolean_default": '<ScalarVariable name="safety_net_active" valueReference="1" '
                       'causality="input"><Boolean start="false"/></ScalarVariable>',
    "no_start": '<ScalarVariable name="state_estimate" valueReference="1" causality="input">'
                '<Real/></ScalarVariable>',
    "fixed_input": '<ScalarVariable name="desired" valueReference="1" causality="input" '
                   'variability="fixed"><Real start="0"/></ScalarVariable>',
    "unknown_unit": '<ScalarVariable name="c" valueReference="1" causality="input">'
                    '<Real start="0" unit="lbf"/></ScalarVariable>',
}


def _fmpy_problems(tmp_path, flaw: str) -> list:
    """fmpy's own problems for a one-input modelDescription with ``flaw``."""
    xml = f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="PD" guid="{{0}}">
  <CoSimulation modelIdentifier="PD"/>
  <ModelVariables>
    {_VARIABLE_XML[flaw]}
    <ScalarVariable name="control" valueReference="2" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="2"/></Outputs>
    <InitialUnknowns><Unknown index="2"/></InitialUnknowns></ModelStructure>
</fmiModelDescription>
"""
    (tmp_path / "modelDescription.xml").write_text(xml)
    return validate_fmu(str(tmp_path))


def _causal(**causality_by_name) -> dict:
    return {name: SimpleNamespace(causality=c) for name, c in causality_by_name.items()}


ESTIMATOR = _causal(**{p.name: "output" for p in ports.ESTIMATOR_OUTPUTS},
                    **{p.name: "input" for p in ports.ESTIMATOR_INPUTS})
BUILTIN_CONTROLLER = _causal(**{p.name: "input" for p in ports.CONTROLLER_INPUTS},
                             **{p.name: "output" for p in ports.CONTROLLER_OUTPUTS})


def test_controller_without_state_estimate_has_exactly_that_gap():
    target = {k: v for k, v in BUILTIN_CONTROLLER.items() if k != "state_estimate"}
    gaps = contract.wildcard_gaps(ESTIMATOR, target)
    assert gaps == [ports.by_name(ports.CONTROLLER_INPUTS)["state_estimate"]]


def test_builtin_controller_inputs_leave_no_gap():
    assert contract.wildcard_gaps(ESTIMATOR, BUILTIN_CONTROLLER) == []


def test_gaps_in_contract_order_and_only_what_the_source_offers():
    target = _causal(desired="input", control="output", rate_estimate="output")
    source = {k: v for k, v in ESTIMATOR.items() if k != "b1"}
    names = [p.name for p in contract.wildcard_gaps(source, target)]
    # rate_estimate is declared, but as an output: the wildcard cannot feed it.
    expected = [n for n in ports.ESTIMATOR_TO_CONTROLLER if n not in ("desired", "b1")]
    assert names == expected and "rate_estimate" in names
    assert contract.wildcard_gaps(_causal(state_estimate="input"), {}) == []


def test_controller_depth_must_drive_the_plant_through_control():
    depth = contract.role_contract("controller", "depth")
    assert depth.component == "controller_depth"
    assert [p.name for p in depth.required_outputs] == ["control"]
    assert depth.port("control").peers == ("plant.thrust_vertical",)
    # the wildcard feeds every estimator output of the same name, plus the explicit measurement
    assert {p.name for p in depth.wired_inputs} == set(ports.ESTIMATOR_TO_CONTROLLER) | {
        "measurement"}
    assert depth.port("speed").wired is False  # only the heading channel gets the speed offset
    assert depth.port("state_estimate").peers == ("estimator_depth.state_estimate",)


def test_controller_heading_must_command_both_horizontal_thrusters():
    heading = contract.role_contract("controller", "heading")
    assert [p.name for p in heading.required_outputs] == ["thrust_port", "thrust_starboard"]
    assert heading.port("speed").peers == ("mission.speed_command",)


def test_required_outputs_are_the_sources_of_the_explicit_default_connections():
    scenario = load_scenario("autonomous")
    explicit = {c.source for c in scenario.connections if not c.source.endswith(".*")}
    found = set()
    for role in contract.ROLES:
        for channel in contract.CHANNELS:
            found |= {f"{c.component}.{p.name}"
                      for c in [contract.role_contract(role, channel)] for p in c.required_outputs}
    assert found == explicit


def test_unknown_role_or_channel_names_the_valid_ones():
    with pytest.raises(ValueError, match="controller, estimator, plant, mission"):
        contract.role_contract("autopilot")
    with pytest.raises(ValueError, match="depth, heading"):
        contract.role_contract("controller", "roll")


def test_fmpys_continuous_boolean_message_gets_the_pythonfmu_and_xml_fix(tmp_path):
    problems = _fmpy_problems(tmp_path, "boolean_default")
    boolean = [p for p in problems if "continuous" in p]
    assert len(boolean) == 1
    line = contract.explain_validation_problem("PD.fmu", boolean[0])
    assert line.startswith("PD.fmu: variable safety_net_active (line ")
    assert "Boolean(\"safety_net_active\", ..., variability=Fmi2Variability.discrete)" in line
    assert 'variability="discrete"' in line and "\n" not in line


def test_fmpys_missing_start_message_names_the_variable(tmp_path):
    problems = _fmpy_problems(tmp_path, "no_start")
    line = contract.explain_validation_problem("PD.fmu", problems[0])
    assert "variable state_estimate" in line and 'start="' in line


def test_fixed_input_is_told_which_variabilities_an_input_takes(tmp_path):
    problems = [p for p in _fmpy_problems(tmp_path, "fixed_input") if "combination" in p]
    line = contract.explain_validation_problem("PD.fmu", problems[0])
    assert "variable desired" in line
    assert '"discrete" or "continuous", not "fixed"' in line
    assert 'causality="parameter"' in line


def test_undefined_unit_is_told_to_declare_it(tmp_path):
    problems = _fmpy_problems(tmp_path, "unknown_unit")
    line = contract.explain_validation_problem("PD.fmu", problems[0])
    assert "variable c" in line and '<Unit name="lbf"/>' in line


def test_initial_unknowns_mismatch_names_what_to_add_and_remove():
    problem = ("ModelStructure/InitialUnknowns does not contain the expected set of variables. "
               "Expected {control, robust_active} but was {control, desired}.")
    line = contract.explain_validation_problem("PD.fmu", problem)
    assert "add robust_active" in line and "remove desired" in line
    assert "initial=Fmi2Initial.exact" in line  # what a pythonfmu author can do about it


def test_unknown_message_passes_through_on_one_line_with_the_fmu():
    problem = "ERROR (line 3, column 0): Element 'Foo': This element is not expected.\nmore"
    line = contract.explain_validation_problem("Mine.fmu", problem)
    assert line == ("Mine.fmu: ERROR (line 3, column 0): Element 'Foo': This element is not "
                    "expected. more")


def test_validation_messages_explain_each_problem(tmp_path):
    _fmpy_problems(tmp_path, "boolean_default")
    lines = contract.validation_messages(tmp_path)
    assert lines and all(line.startswith(f"{tmp_path.name}: ") for line in lines)
    assert any("Fmi2Variability.discrete" in line for line in lines)
