"""The FMI 3.0 twins' tables: arrays whose first dimension is the structural row count."""

from __future__ import annotations

import pytest
from fmpy import extract, read_model_description

from tests.fmi3_harness import ERROR, OK, Fmu3, twins

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def fmi3_fmus(built_fmus):
    return twins(built_fmus)


def test_the_schedule_is_a_float64_array_of_its_structural_row_count(fmi3_fmus):
    fmu = Fmu3(fmi3_fmus["MissionSchedule"], "array")
    vr = {name: v.valueReference for name, v in fmu.variables.items()}
    rows = [0.0, 5.0, 0.0, 0.0, 10.0, 7.0, 30.0, 1.5]  # [s, ft, deg, lbf] two rows
    assert fmu.fmu.getFloat64([vr["schedule"]], nValues=16)[4:8] == [20.0, 6.0, 0.0, 0.0]
    fmu.fmu.enterConfigurationMode()
    assert fmu.set("schedule_rows", 2) == OK
    fmu.fmu.exitConfigurationMode()
    assert fmu.status(fmu.fmu.setFloat64, [vr["schedule"]], rows) == OK
    assert fmu.fmu.getFloat64([vr["schedule"]], nValues=8) == rows
    assert fmu.status(fmu.fmu.setFloat64, [vr["schedule"]], rows + [0.0] * 8) == ERROR
    assert "fmi3SetFloat64: nValues = 16, but the 1 variables have 8 elements" in fmu.errors()
    fmu.fmu.enterInitializationMode(startTime=0.0)
    fmu.fmu.exitInitializationMode()
    fmu.fmu.doStep(10.0, 0.2)
    outputs = [vr["depth_command"], vr["heading_command"], vr["speed_command"]]
    assert fmu.fmu.getFloat64(outputs) == [7.0, 30.0, 1.5]  # the second row
    assert fmu.fmu.getFloat64([vr["time"], vr["depth_command"]]) == [10.2, 7.0]
    bad = rows[:4] + [-1.0] + rows[5:]  # row 2 at t = -1 s: the cell is named
    assert fmu.status(fmu.fmu.setFloat64, [vr["schedule"]], bad) == ERROR
    assert any(e.startswith("parameter schedule[2,1] = -1.0 is outside") for e in fmu.errors())
    assert fmu.set("schedule_rows", 65) == ERROR  # the FMI 2.0 form holds 64 rows
    assert any(e.startswith("parameter schedule_rows = 65 is outside") for e in fmu.errors())
    fmu.fmu.terminate()
    fmu.fmu.freeInstance()


def _fly_plant(path, unzipped, settings, steps=150):
    """Plant depth and heading over ``steps`` steps of fixed thrust, after ``settings``."""
    fmu = Fmu3(path, "tables", unzipped)
    vr = {name: v.valueReference for name, v in fmu.variables.items()}
    fmu.set("dynamics", "sixdof")
    for setter, name, values in settings:
        fmu.status(getattr(fmu.fmu, setter), [vr[name]], values)
    assert not fmu.errors(), fmu.errors()
    fmu.fmu.enterInitializationMode(startTime=0.0)
    fmu.fmu.exitInitializationMode()
    inputs = [vr["thrust_vertical"], vr["thrust_port"], vr["thrust_starboard"]]
    outputs = [vr["depth"], vr["heading"]]
    rows = []
    for n in range(steps):
        fmu.fmu.setFloat64(inputs, [1.0, 1.5, 1.0])  # [lbf]: dive, turn to starboard
        fmu.fmu.doStep(n * 0.2, 0.2)
        rows.append(fmu.fmu.getFloat64(outputs))
    fmu.fmu.terminate()
    fmu.fmu.freeInstance()
    return rows


def test_the_plants_tables_fly_as_arrays_exactly_as_their_text(fmi3_fmus):
    path = fmi3_fmus["SeaSquirtPlant"]
    unzipped = extract(str(path))
    names = next(v for v in read_model_description(str(path)).modelVariables
                 if v.name == "coefficient_overrides_name")
    items = {item.name: int(item.value) for item in names.declaredType.items}
    text = _fly_plant(path, unzipped, [
        ("setString", "coefficient_overrides_text", ["M_uw=0.5; N_uv=-0.02"]),
        ("setString", "buoyancy_events_text", ["5:0.1; 10:-0.2"])])
    arrays = _fly_plant(path, unzipped, [
        ("setUInt64", "coefficient_overrides_rows", [2]),
        ("setInt64", "coefficient_overrides_name", [items["M_uw"], items["N_uv"]]),
        ("setFloat64", "coefficient_overrides_value", [0.5, -0.02]),
        ("setUInt64", "buoyancy_events_rows", [2]),
        ("setFloat64", "buoyancy_events", [5.0, 0.1, 10.0, -0.2])])  # [s, lbf] row-major
    plain = _fly_plant(path, unzipped, [])
    assert arrays == text
    assert arrays != plain  # the rows took effect
