"""Start values against a hand-written modelDescription: choices by name, bounds, renames, tables."""

from __future__ import annotations

import pytest
from fmpy import read_model_description

from seasquirt.scenario import ScenarioError
from seasquirt.start_values import (Declarations, choice_items, numeric_form, renamed_to,
                                    start_value)
from seasquirt_fmus.common.parameters import Choice, Column, Parameter, Table

MODEL_DESCRIPTION = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Probe" guid="{probe}">
  <CoSimulation modelIdentifier="Probe"/>
  <TypeDefinitions>
    <SimpleType name="Channel"><Enumeration>
      <Item name="depth" value="1"/><Item name="heading" value="2"/>
    </Enumeration></SimpleType>
    <SimpleType name="Dynamics"><Enumeration>
      <Item name="sixdof" value="1"/><Item name="reduced" value="2"/>
    </Enumeration></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="channel" valueReference="0" causality="parameter" variability="fixed">
      <Enumeration declaredType="Channel" start="1"/></ScalarVariable>
    <ScalarVariable name="dynamics" valueReference="1" causality="parameter" variability="fixed">
      <Enumeration declaredType="Dynamics" start="1"/></ScalarVariable>
    <ScalarVariable name="gain" valueReference="2" causality="parameter" variability="fixed">
      <Real start="1.0" min="0.0" max="10.0" unit="ft"/></ScalarVariable>
    <ScalarVariable name="rows" valueReference="3" causality="parameter" variability="fixed">
      <Integer start="0" min="0" max="2"/></ScalarVariable>
    <ScalarVariable name="flag" valueReference="4" causality="parameter" variability="fixed">
      <Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="note" valueReference="5" causality="parameter" variability="fixed">
      <String start=""/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="6" causality="parameter" variability="fixed">
      <Integer start="1" min="1" max="3"/></ScalarVariable>
    <ScalarVariable name="free" valueReference="7" causality="parameter" variability="fixed">
      <Real start="0.0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>
"""


@pytest.fixture(scope="module")
def variables(tmp_path_factory):
    path = tmp_path_factory.mktemp("probe") / "modelDescription.xml"
    path.write_text(MODEL_DESCRIPTION)
    description = read_model_description(str(path), validate=False)
    return {v.name: v for v in description.modelVariables}


def test_a_choice_is_set_with_the_integer_of_its_item(variables):
    assert start_value(variables["channel"], "heading", where="s: c.channel") == ("Integer", 2)
    assert start_value(variables["dynamics"], "reduced", where="s: p.dynamics") == ("Integer", 2)
    # an item's value is accepted too
    assert start_value(variables["channel"], 1, where="s: c.channel") == ("Integer", 1)


@pytest.mark.parametrize("value", ["headng", 3, 0, True, 2.0])
def test_anything_else_names_the_component_parameter_value_and_items(variables, value):
    with pytest.raises(ScenarioError) as error:
        start_value(variables["channel"], value, where="my.toml: estimator.channel")
    assert str(error.value) == (f"my.toml: estimator.channel = {value!r} is not one of "
                                "'depth' (1), 'heading' (2)")


def test_an_integer_choice_takes_its_items_from_the_declarations(variables):
    declared = Declarations({"mode": Parameter("mode", "a", "", choices=Choice(
        "Mode", ("a", "b", "c")))})
    assert choice_items(variables["mode"], declared) == [("a", 1), ("b", 2), ("c", 3)]
    assert start_value(variables["mode"], "c", where="w", declared=declared) == ("Integer", 3)
    assert choice_items(variables["mode"]) is None
    # declarations of another build (four items where the FMU's max is 3) do not apply
    other = Declarations({"mode": Parameter("mode", "a", "", choices=Choice(
        "Mode", ("a", "b", "c", "d")))})
    assert choice_items(variables["mode"], other) is None
    with pytest.raises(ScenarioError, match="expected an integer"):
        start_value(variables["mode"], "c", where="w")


def test_numbers_outside_min_max_name_the_range(variables):
    assert start_value(variables["gain"], 10, where="w") == ("Real", 10.0)
    with pytest.raises(ScenarioError) as error:
        start_value(variables["gain"], 10.5, where="s.toml: plant.gain")
    assert str(error.value) == ("s.toml: plant.gain = 10.5 is outside its range [0, 10] ft "
                                "(the FMU's min/max)")
    with pytest.raises(ScenarioError, match=r"rows = 3 is outside its range \[0, 2\]"):
        start_value(variables["rows"], 3, where="s: m.rows")
    with pytest.raises(ScenarioError, match="is not finite"):
        start_value(variables["free"], float("nan"), where="w")
    assert start_value(variables["free"], -1e9, where="w") == ("Real", -1e9)


@pytest.mark.parametrize("name, value, expected", [
    ("gain", "1", "expected a number"), ("gain", True, "expected a number"),
    ("rows", 1.0, "expected an integer"), ("flag", 1, "expected true or false"),
    ("note", 3, "expected a string")])
def test_the_wrong_kind_names_what_is_expected(variables, name, value, expected):
    with pytest.raises(ScenarioError, match=expected):
        start_value(variables[name], value, where="w")


def test_a_former_name_is_reported_with_the_new_one(variables):
    assert renamed_to("model", variables) == "dynamics"
    assert renamed_to("dynamics", variables) is None
    assert renamed_to("modle", variables) is None
    declared = Declarations({"gain": Parameter("gain", 1.0, "", renamed_from=("k",))})
    assert renamed_to("k", variables, declared) == "gain"


def _rows(text, where):
    rows = []
    for row in filter(None, (r.strip() for r in text.split(";"))):
        fields = row.split()
        if len(fields) != 2:
            raise ValueError(f"{where}: row {row!r} needs two numbers")
        rows.append((float(fields[0]), float(fields[1])))
    return rows


def test_a_tables_text_becomes_its_numeric_variables():
    table = Table("events", "buoyancy steps", (Column("time", "s"), Column("change", "lbf")),
                  _rows, max_rows=2)
    declared = Declarations(tables={"events": table})
    names = ["events", "events_rows"] + [table.cell_name(i, j) for i, j, _ in table.cells()]
    fmu = dict.fromkeys(names)
    converted = numeric_form({"events": "10 0.5; 20 -0.5", "gain": 2.0}, fmu, declared,
                             where="s: plant")
    assert converted == {"gain": 2.0, "events_rows": 2, "events[1,1]": 10.0,
                         "events[1,2]": 0.5, "events[2,1]": 20.0, "events[2,2]": -0.5}
    # empty text: the FMU's own numeric form, nothing to set
    assert numeric_form({"events": ""}, fmu, declared, where="w") == {}
    # more rows than the numeric form holds: only the text can say it
    assert numeric_form({"events": "1 1; 2 2; 3 3"}, fmu, declared, where="w") == {
        "events": "1 1; 2 2; 3 3"}
    # an FMU without the numeric variables keeps the text
    assert numeric_form({"events": "1 1"}, {"events": None}, declared, where="w") == {
        "events": "1 1"}
    with pytest.raises(ScenarioError, match=r"s: plant.events: parameter events: row '1' needs"):
        numeric_form({"events": "1"}, fmu, declared, where="s: plant")


def test_a_one_row_tables_text_must_hold_one_row():
    table = Table("estimates", "initial estimates", (Column("b1"), Column("a1")), _rows)
    declared = Declarations(tables={"estimates": table})
    fmu = dict.fromkeys(["estimates", "estimates[1]", "estimates[2]"])
    assert numeric_form({"estimates": "0.1 0.5"}, fmu, declared, where="w") == {
        "estimates[1]": 0.1, "estimates[2]": 0.5}
    with pytest.raises(ScenarioError, match="w.estimates: parameter estimates: expected one "
                                            "row, got 2"):
        numeric_form({"estimates": "1 2; 3 4"}, fmu, declared, where="w")
