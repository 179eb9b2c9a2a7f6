"""The FMI 3.0 twins: validation, types, statuses, checkpoints, and the autonomous mission.

The closed loop is flown with fmpy's FMI 3.0 API by :class:`tests.fmi3_harness.ClosedLoop`,
which uses nothing of seasquirt's master, yet must give the FMI 2.0 run of
``seasquirt run autonomous`` bit for bit: the twins run the same slave code
through the same FMI 2.0 runtime, and a Float64 crosses both interfaces as the
same double.
"""

from __future__ import annotations

import math
import zipfile
from xml.etree.ElementTree import fromstring

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from seasquirt import build
from seasquirt.run import run_scenario
from seasquirt.scenario import load_scenario
from tests.fmi3_harness import ERROR, FATAL, OK, ClosedLoop, Fmu3, twins

pytestmark = pytest.mark.integration

MODELS = sorted(spec.model_name for spec in build.discover())


@pytest.fixture(scope="module")
def fmi3_fmus(built_fmus):
    """{model_name: Path} of the FMI 3.0 twins of the session's FMI 2.0 FMUs."""
    return twins(built_fmus)


def test_every_fmi3_fmu_validates_clean(fmi3_fmus):
    assert sorted(fmi3_fmus) == MODELS
    problems = {name: validate_fmu(str(path)) for name, path in fmi3_fmus.items()}
    assert problems == {name: [] for name in MODELS}


def test_each_fmi2_variable_has_its_fmi3_counterpart(built_fmus, fmi3_fmus):
    """Same names, descriptions, units, causalities and starts; a table's cells in its array."""
    for name in MODELS:
        fmi2 = read_model_description(str(built_fmus[name])).modelVariables
        fmi3 = {v.name: v for v in read_model_description(str(fmi3_fmus[name])).modelVariables}
        assert fmi3["time"].causality == "independent"
        arrays = {n: v for n, v in fmi3.items() if v.dimensions}
        cells = {}
        for array in arrays.values():  # a row count's start gives the first dimension
            starts = array.start.split() if isinstance(array.start, str) else list(array.start)
            assert len(starts) == math.prod(array.shape), array.name
        for variable in fmi2:
            if "[" in variable.name:
                stem = variable.name.split("[")[0]
                cells.setdefault(stem, []).append(variable)
                continue
            twin = fmi3.get(f"{variable.name}_text") or fmi3[variable.name]  # a table's text
            assert twin.description == variable.description, variable.name
            counts = {d.valueReference for a in arrays.values() for d in a.dimensions}
            structural = twin.valueReference in counts  # a table's row count
            assert (twin.causality, twin.variability) == (
                "structuralParameter" if structural else variable.causality,
                variable.variability)
            expected = ("UInt64",) if structural else {
                "Real": "Float64", "Integer": ("Int32", "Enumeration"), "Boolean": "Boolean",
                "String": "String"}[variable.type]
            assert twin.type in expected, variable.name
            assert (twin.unit or "") == (variable.unit or ""), variable.name
            if twin.type == "Enumeration":  # the FMI 2.0 Integer 1..n names the items
                legend = ", ".join(f"{i.value} = {i.name}" for i in twin.declaredType.items)
                assert f"({legend})" in variable.description, variable.name
            if variable.causality in ("parameter", "input") and variable.type == "Boolean":
                assert str(twin.start).lower() == str(variable.start).lower(), variable.name
            elif variable.causality in ("parameter", "input") and variable.type != "String":
                # pythonfmu writes an FMI 2.0 Real start with 16 digits, not always the
                # double's shortest round-trip text (yaw_rate_quantization); FMI 3.0's is that
                assert float(twin.start) == pytest.approx(float(variable.start), rel=1e-15,
                                                          abs=0), variable.name
        for stem, members in cells.items():  # the FMI 2.0 cells in use, in order
            array = arrays[stem]
            starts = array.start.split() if isinstance(array.start, str) else list(array.start)
            assert [float(s) for s in starts] == [float(m.start)
                                                  for m in members[:len(starts)]], stem
    schedule = {v.name: v for v in
                read_model_description(str(fmi3_fmus["MissionSchedule"])).modelVariables}
    rows, columns = schedule["schedule"].dimensions
    assert rows.valueReference == schedule["schedule_rows"].valueReference
    assert int(columns.start) == 4 and schedule["schedule"].shape == (4, 4)  # 4 default rows
    assert schedule["schedule_rows"].type == "UInt64"
    with zipfile.ZipFile(fmi3_fmus["MissionSchedule"]) as archive:  # fmpy reads no UInt64 max
        count = fromstring(archive.read("modelDescription.xml")).find(
            "ModelVariables/UInt64[@name='schedule_rows']")
    assert (count.get("min"), count.get("max")) == ("0", "64")


def test_closed_loop_under_fmu3slave_matches_the_fmi2_run_bit_for_bit(built_fmus, fmi3_fmus):
    scenario = load_scenario("autonomous")
    stop = scenario.experiment.stop_time
    reference = run_scenario(scenario, fmu_dir=next(iter(built_fmus.values())).parent,
                             plot=False)
    assert reference.error is None
    result = reference.result
    loop = ClosedLoop(fmi3_fmus)
    try:
        loop.initialize(stop)
        steps = len(result.time)
        rows = loop.fly(0, steps)
    finally:
        loop.close()
    assert steps == round(stop / loop.h) == 2400
    compared = 0
    for column in result.names:
        component, output = column.split(".", 1)
        ours = np.array([float(rows[n][(component, output)]) for n in range(steps)])
        theirs = result[column]
        assert np.array_equal(ours, theirs, equal_nan=True), (
            column, float(np.nanmax(np.abs(ours - theirs))))
        compared += 1
    # the master records every output of every component (Float64, Boolean and Int32 ones)
    assert compared == len(rows[0]) == 77


def test_a_nan_input_is_fmi3_error_naming_the_variable(fmi3_fmus):
    for model, name in (("PolePlacementController", "measurement"),
                        ("SeaSquirtEstimator", "measurement"),
                        ("SeaSquirtPlant", "thrust_vertical")):
        fmu = Fmu3(fmi3_fmus[model], "nan")
        fmu.fmu.enterInitializationMode(startTime=0.0)
        fmu.fmu.exitInitializationMode()
        assert fmu.set(name, math.nan) == ERROR
        assert f"input {name} = nan is not finite; keeping 0.0" in fmu.errors()
        assert fmu.status(fmu.fmu.doStep, 0.0, 0.2) == OK  # the last good value was kept
        fmu.fmu.terminate()
        fmu.fmu.freeInstance()


def test_enumerations_go_through_int64_and_a_wrong_call_is_error_never_fatal(fmi3_fmus):
    fmu = Fmu3(fmi3_fmus["PolePlacementController"], "enum")
    channel = fmu.variables["channel"]
    assert channel.type == "Enumeration" and channel.declaredType.name == "Channel"
    assert [i.name for i in channel.declaredType.items] == ["depth", "heading"]
    assert fmu.set("channel", "heading") == OK
    assert fmu.fmu.getInt64([channel.valueReference]) == [2]
    assert fmu.set("channel", 7) == ERROR
    assert ("parameter channel = 7 is not one of 1 (depth), 2 (heading); keeping 'heading'"
            in fmu.errors())
    calls = [(fmu.fmu.setInt32, [channel.valueReference], [1]),  # an Enumeration is Int64
             (fmu.fmu.setFloat64, [fmu.variables["robust_active"].valueReference], [1.0]),
             (fmu.fmu.setFloat64, [99999], [1.0]),
             (fmu.fmu.setFloat32, [channel.valueReference], [1.0])]
    assert [fmu.status(f, vr, v) for f, vr, v in calls] == [ERROR] * 4
    errors = fmu.errors()
    assert any("fmi3SetInt32: channel" in e and "fmi3SetInt64" in e for e in errors)
    assert any(e.startswith("fmi3SetFloat64: robust_active") for e in errors)
    assert any("no variable has value reference 99999" in e for e in errors)
    assert not [level for level, _ in fmu.messages if level == FATAL]
    fmu.fmu.freeInstance()


def test_a_checkpoint_through_fmi3_resumes_bit_identically(fmi3_fmus):
    stop, cut = 120.0, 250  # [s], the step after which the state is saved
    steps = round(stop / 0.2)
    loop = ClosedLoop(fmi3_fmus)
    loop.initialize(stop)
    first = loop.fly(0, cut)
    saved = {}
    for name, fmu in loop.fmus.items():
        state = fmu.fmu.getFMUState()
        saved[name] = fmu.fmu.serializeFMUState(state)
        fmu.fmu.freeFMUState(state)
    values = dict(loop.values)
    uninterrupted = loop.fly(cut, steps)
    unzipped = {name: fmu.unzipped for name, fmu in loop.fmus.items()}
    loop.close()
    resumed = ClosedLoop(fmi3_fmus, {loop.scenario["components"][n]["fmu"]: d
                                     for n, d in unzipped.items()})
    resumed.initialize(stop)
    for name, fmu in resumed.fmus.items():
        fmu.fmu.setFMUState(fmu.fmu.deserializeFMUState(saved[name]))
    resumed.values = values  # the master's checkpoint holds the connection values too
    again = resumed.fly(cut, steps)
    resumed.close()
    assert len(first) == cut and sorted(again) == list(range(cut, steps))
    assert again == uninterrupted
