"""seasquirt's master flies FMI 3.0 FMUs (seasquirt.fmi3_master), alone or mixed with FMI 2.0.

A component whose FMU is FMI 3.0 runs as one (fmpy's FMU3Slave behind the
FMU2Slave calls the master makes), so the FMI 3.0 folder flies the autonomous
scenario, and a scenario may take its plant from it and the rest from the FMI
2.0 folder; both give the all-FMI 2.0 run bit for bit, and so does a run
resumed from a checkpoint taken through fmi3SerializeFMUState.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from fmpy import read_model_description

from seasquirt.fmi3_master import fmi2_view, fmi_version, load_fmi3
from seasquirt.run import run_scenario
from seasquirt.scenario import ScenarioError
from seasquirt.scenario import load_scenario
from tests.fmi3_harness import twins

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def folders(built_fmus):
    """(FMI 2.0 folder, FMI 3.0 folder) of the session's FMUs and their twins."""
    made = twins(built_fmus)
    return next(iter(built_fmus.values())).parent, next(iter(made.values())).parent


@pytest.fixture(scope="module")
def reference(folders):
    output = run_scenario(load_scenario("autonomous"), fmu_dir=folders[0], plot=False)
    assert output.error is None
    return output.result


def _same(a, b):
    assert a.names == b.names and a.data.shape == b.data.shape
    assert np.array_equal(a.data, b.data, equal_nan=True), max(
        (float(np.nanmax(np.abs(a[n] - b[n]))), n) for n in a.names)


def test_the_master_reads_an_fmi3_fmu_as_the_fmi2_variables_a_scenario_sets(folders):
    path = folders[1] / "MissionSchedule.fmu"
    assert fmi_version(path) == "3.0" and fmi_version(folders[0] / "MissionSchedule.fmu") == "2.0"
    view, _ = load_fmi3(path)
    variables = {v.name: v for v in view.modelVariables}
    assert variables["schedule"].type == "String"  # the text form, as in FMI 2.0
    assert variables["schedule_rows"].type == "Integer"
    assert variables["depth_command"].type == "Real"
    assert "time" not in variables and not any(v.dimensions for v in variables.values())
    plant = {v.name: v for v in fmi2_view(read_model_description(
        str(folders[1] / "SeaSquirtPlant.fmu"))).modelVariables}
    assert plant["dynamics"].type == "Enumeration"  # set by its item's name


def test_the_master_flies_the_fmi3_twins_bit_for_bit(folders, reference):
    output = run_scenario(load_scenario("autonomous"), fmu_dir=folders[1], plot=False)
    assert output.error is None
    _same(reference, output.result)
    assert len(reference.time) == 2400


def test_a_scenario_mixing_an_fmi3_plant_with_fmi2_components_flies_the_same(folders, reference):
    scenario = load_scenario("autonomous")
    components = dict(scenario.components)
    components["plant"] = dataclasses.replace(components["plant"],
                                              fmu=str(folders[1] / "SeaSquirtPlant.fmu"))
    output = run_scenario(dataclasses.replace(scenario, components=components),
                          fmu_dir=folders[0], plot=False)
    assert output.error is None
    _same(reference, output.result)


def test_a_master_checkpoint_of_fmi3_twins_resumes_bit_for_bit(folders, tmp_path):
    scenario = load_scenario("autonomous").with_experiment(stop_time=100.0)
    whole = run_scenario(scenario, fmu_dir=folders[1], plot=False)
    run_scenario(scenario, out_dir=tmp_path / "first", fmu_dir=folders[1], plot=False,
                 checkpoint_every=200)
    checkpoint = tmp_path / "first" / "autonomous.checkpoint"
    assert checkpoint.stat().st_size > 0
    resumed = run_scenario(scenario, out_dir=tmp_path / "resumed", fmu_dir=folders[1],
                           plot=False, resume_from=checkpoint)
    assert resumed.error is None
    _same(whole.result, resumed.result)


def test_seasquirt_run_fmi3_writes_the_fmi2_runs_result(folders, tmp_path):
    from seasquirt.cli import main

    common = ["run", "autonomous", "--stop-time", "60", "--quiet", "--no-plot"]
    assert main(["--fmu-dir", str(folders[0]), *common, "--out", str(tmp_path / "2")]) == 0
    assert main(["--fmu-dir", str(folders[0]), *common, "--fmi", "3",
                 "--out", str(tmp_path / "3")]) == 0
    fmi2 = (tmp_path / "2" / "autonomous.csv").read_bytes()
    assert fmi2 == (tmp_path / "3" / "autonomous.csv").read_bytes()


def test_a_foreign_fmi3_port_the_master_cannot_carry_is_named_before_any_step(folders):
    # fmi2_view is what the master reads; give it an FMI 3.0 description with a Float32 input
    original = read_model_description(str(folders[1] / "RobustController.fmu"))
    measurement = next(v for v in original.modelVariables if v.name == "measurement")
    measurement.type = "Float32"
    with pytest.raises(ScenarioError, match=r"input 'measurement' is Float32"):
        fmi2_view(original)
