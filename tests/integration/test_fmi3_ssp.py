"""``seasquirt export ssp --fmi 3``: the same system of the FMI 3.0 twins.

The archive must name only what the twins declare (a binding for a variable
an FMU lacks is dropped by every host measured, with a warning at most), with
each value in the SSP 1.0 element a host sets that FMI 3.0 type with; a table
goes by its text (``<table>_text``: SSP 1.0 holds no array). Ecos is the one
host here that runs an FMI 3.0 SSP; with every choice at its default (it
registers no FMI 3.0 Enumeration) the twins' SSP flies there as the FMI 2.0
SSP does, bit for bit.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from xml.etree.ElementTree import fromstring

import numpy as np
import pytest
from fmpy import read_model_description

from seasquirt.cli import main
from seasquirt.export_plan import build_plan
from seasquirt.scenario import load_scenario
from seasquirt.ssp import write_ssp
from tests.fmi3_harness import twins
from tests.host_process import run_host

pytestmark = pytest.mark.integration

SSV = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"
SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
# The SSP 1.0 element that sets each FMI 3.0 type (an Enumeration by its item's value).
ELEMENT = {"Float64": "Real", "Int32": "Integer", "UInt64": "Integer",
           "Enumeration": "Integer", "Boolean": "Boolean", "String": "String"}
# Depth steps on the six-dof plant with every choice at its FMU's default.
DEFAULT_CHOICES = """
name = "depth-steps-default-choices"
[experiment]
stop_time = 60.0
step_size = 0.2
seed = 3
[components.mission]
fmu = "MissionSchedule"
parameters = { schedule = "0 5 0 0; 10 6 0 0; 40 4 0 0" }
[components.controller]
fmu = "RobustController"
[components.plant]
fmu = "SeaSquirtPlant"
parameters = { initial_depth = 5.0 }
[[connections]]
from = "mission.depth_command"
to = "controller.reference"
[[connections]]
from = "mission.depth_command"
to = "controller.desired"
[[connections]]
from = "plant.depth_measured"
to = "controller.measurement"
[[connections]]
from = "controller.control"
to = "plant.thrust_vertical"
"""


@pytest.fixture(scope="module")
def folders(built_fmus):
    made = twins(built_fmus)
    return next(iter(built_fmus.values())).parent, next(iter(made.values())).parent


def _members(ssp: Path) -> dict:
    with zipfile.ZipFile(ssp) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def test_the_fmi3_ssp_names_only_what_the_twins_declare_in_the_element_of_its_type(
        folders, tmp_path):
    ssp = write_ssp(build_plan(load_scenario("autonomous"), folders[1]), tmp_path / "a.ssp")
    members = _members(ssp)
    root = fromstring(members["SystemStructure.ssd"])
    declared, checked = {}, 0
    for component in root.iter(f"{SSD}Component"):
        fmu = tmp_path / Path(component.get("source")).name
        fmu.write_bytes(members[component.get("source")])
        description = read_model_description(str(fmu))
        assert description.fmiVersion == "3.0"
        variables = {v.name: v for v in description.modelVariables}
        declared[component.get("name")] = variables
        for connector in component.iter(f"{SSD}Connector"):
            assert variables[connector.get("name")].causality == connector.get("kind")
        for parameter in fromstring(members[f"resources/{component.get('name')}.ssv"]).iter(
                f"{SSV}Parameter"):
            variable = variables[parameter.get("name")]
            assert variable.causality in ("parameter", "structuralParameter", "input")
            (element,) = list(parameter)
            assert element.tag == SSV + ELEMENT[variable.type], parameter.get("name")
            checked += 1
    assert declared["mission"]["schedule_text"].type == "String"
    assert declared["mission"]["schedule"].dimensions  # the array a host cannot set in SSP 1.0
    mission = fromstring(members["resources/mission.ssv"])
    assert {p.get("name") for p in mission.iter(f"{SSV}Parameter")} >= {"schedule_text"}
    channel = [p for p in fromstring(members["resources/estimator_heading.ssv"]).iter(
        f"{SSV}Parameter") if p.get("name") == "channel"]
    assert channel[0][0].get("value") == "2"  # heading, the Enumeration's item value
    assert checked >= 15


def test_ecos_flies_the_fmi3_ssp_as_the_fmi2_ssp_bit_for_bit(folders, tmp_path):
    scenario_file = tmp_path / "steps.toml"
    scenario_file.write_text(DEFAULT_CHOICES)
    scenario = load_scenario(scenario_file)
    keys = ["plant.depth", "controller.control", "mission.depth_command"]
    runs = []
    for generation, folder in zip("23", folders):
        ssp = write_ssp(build_plan(scenario, folder), tmp_path / f"fmi{generation}.ssp")
        runs.append(run_host("ecos", ssp, 60.0, keys, out=tmp_path / f"fmi{generation}.npz"))
    (time2, values2), (time3, values3) = runs
    assert np.array_equal(time2, time3) and len(time3) == 300
    for key in keys:
        assert np.array_equal(values2[key], values3[key]), key
    assert values3["mission.depth_command"][-1] == 4.0  # [ft] the table's text was applied
    assert abs(values3["plant.depth"][-1] - 4.0) < 0.5  # [ft] and the loop followed it


def test_export_fmi3_is_an_ssp_only(folders, tmp_path, capsys):
    code = main(["--fmu-dir", str(folders[0]), "export", "osp", "autonomous", "--fmi", "3",
                 "--out", str(tmp_path / "osp")])
    assert code == 2
    assert "SSP only" in capsys.readouterr().err
    assert main(["--fmu-dir", str(folders[0]), "export", "ssp", "autonomous", "--fmi", "3",
                 "--out", str(tmp_path / "a.ssp")]) == 0
    with zipfile.ZipFile(tmp_path / "a.ssp") as archive:
        description = archive.read("resources/SeaSquirtPlant.fmu")
    (tmp_path / "plant.fmu").write_bytes(description)
    assert read_model_description(str(tmp_path / "plant.fmu")).fmiVersion == "3.0"
