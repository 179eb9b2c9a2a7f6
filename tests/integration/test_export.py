"""`seasquirt export`: the files' contents, checked against the FMUs and our master."""

from __future__ import annotations

import importlib.util
import re
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest
from fmpy import read_model_description

from seasquirt.cli import main
from seasquirt.container import container_output_names, write_container
from seasquirt.export import build_plan
from seasquirt.master import Master
from seasquirt.osp import OSP_NAMESPACE, write_osp
from seasquirt.scenario import (Component, Connection, Experiment, Scenario, ScenarioError,
                                component_seed, load_scenario)
from seasquirt.ssp import OSP_SSP, SSC, SSD, SSV, write_ssp
from seasquirt_fmus.common.ports import ESTIMATOR_TO_CONTROLLER

pytestmark = pytest.mark.integration

NS = {"ssd": SSD, "ssc": SSC, "ssv": SSV, "osp": OSP_SSP}


@pytest.fixture(scope="module")
def autonomous(built_fmus):
    return load_scenario("autonomous").with_experiment(stop_time=30.0)


@pytest.fixture(scope="module")
def ssp(autonomous, tmp_path_factory):
    return write_ssp(build_plan(autonomous), tmp_path_factory.mktemp("ssp") / "autonomous.ssp")


def _ssd(path):
    with zipfile.ZipFile(path) as archive:
        return ET.fromstring(archive.read("SystemStructure.ssd"))


def _ssv(path, resource):
    with zipfile.ZipFile(path) as archive:
        root = ET.fromstring(archive.read(resource))
    values = {}
    for parameter in root.iterfind("ssv:Parameters/ssv:Parameter", NS):
        (typed,) = list(parameter)
        values[parameter.get("name")] = (typed.tag.split("}")[1], typed.get("value"))
    return values


def test_ssp_passes_fmpys_schema_validation(ssp):
    from fmpy.ssp.ssd import read_ssd

    system = read_ssd(str(ssp), validate=True).system
    assert [e.name for e in system.elements] == list(load_scenario("autonomous").order)


def test_ssp_connections_are_our_masters_expanded_wildcards(autonomous, ssp):
    with Master(autonomous) as master:
        expected = {(c.source, c.target) for c in master.concrete_connections()}
    found = {(f"{c.get('startElement')}.{c.get('startConnector')}",
              f"{c.get('endElement')}.{c.get('endConnector')}")
             for c in _ssd(ssp).iterfind(".//ssd:Connection", NS)}
    assert found == expected
    # The two wildcards alone give one estimator -> controller connection per
    # shared port name (18: the 14 of the estimates and reference model, the
    # thrust map's two and the thruster lag's two) each.
    shared = len(ESTIMATOR_TO_CONTROLLER)
    assert shared == 18
    assert sum(1 for s, t in found if s.startswith("estimator_depth.")
               and t.startswith("controller_depth.")) == shared
    # + the 14 explicit ones (with the pitch and the yaw-rate gyro)
    assert len(found) == 2 * shared + 14


def test_ssp_connectors_carry_the_fmus_types_and_units(built_fmus, ssp):
    root = _ssd(ssp)
    declared_units = {u.get("name") for u in root.iterfind("ssd:Units/ssc:Unit", NS)}
    for component in root.iterfind(".//ssd:Component", NS):
        with zipfile.ZipFile(ssp) as archive:
            assert archive.read(component.get("source")) == \
                Path(built_fmus[Path(component.get("source")).stem]).read_bytes()
        description = read_model_description(str(built_fmus[Path(component.get("source")).stem]))
        variables = {v.name: v for v in description.modelVariables}
        for connector in component.iterfind("ssd:Connectors/ssd:Connector", NS):
            variable = variables[connector.get("name")]
            (typed,) = [c for c in connector if c.tag.startswith(f"{{{SSC}}}")]
            assert connector.get("kind") == variable.causality
            assert typed.tag == f"{{{SSC}}}{variable.type}"
            assert typed.get("unit") == variable.unit
            if variable.unit:
                assert variable.unit in declared_units
    # An input nothing feeds has no connector: fmpy's runner would zero it every step.
    depth_controller = root.find(".//ssd:Component[@name='controller_depth']", NS)
    names = {c.get("name") for c in depth_controller.iterfind(".//ssd:Connector", NS)}
    assert "speed" not in names and "measurement" in names and "control" in names


def _item_value(fmu, variable, item) -> str:
    """The value of ``item`` of the choice ``variable`` as the FMU's modelDescription numbers it."""
    (found,) = [v for v in read_model_description(str(fmu)).modelVariables if v.name == variable]
    if found.declaredType is not None:
        return next(i.value for i in found.declaredType.items if i.name == item)
    from seasquirt.start_values import declarations
    choices = declarations(read_model_description(str(fmu)).modelName).parameters[
        variable].choices
    return str(choices.items.index(item) + 1)


def test_ssp_parameters_are_what_our_master_sets(autonomous, ssp, built_fmus):
    everything = _ssv(ssp, "resources/parameters.ssv")
    variables = build_plan(autonomous).variables
    seeded = [name for name in autonomous.order if "seed" in variables[name]]
    assert {"plant", "estimator_depth", "estimator_heading"} <= set(seeded)
    tables = {"schedule", "coefficient_overrides"}
    choices = {"channel", "dynamics"}
    for name, component in autonomous.components.items():
        values = _ssv(ssp, f"resources/{name}.ssv")
        assert values == {k[len(name) + 1:]: v for k, v in everything.items()
                          if k.startswith(f"{name}.")}
        for parameter, value in component.parameters.items():
            if parameter in tables:
                assert parameter not in values  # the numeric form instead, below
            elif parameter not in choices:
                assert values[parameter][1] == (repr(float(value)) if isinstance(value, float)
                                                else str(value))
        if name in seeded:
            assert values["seed"] == ("Integer",
                                      str(component_seed(autonomous.experiment.seed, name)))
        if "sample_time" in variables[name]:
            assert values["sample_time"] == ("Real", "0.2")
    # No String at all: a choice is the Integer of its item, a table its numbers.
    assert {t for t, _ in everything.values()} == {"Real", "Integer"}
    plant, estimator = built_fmus["SeaSquirtPlant"], built_fmus["SeaSquirtEstimator"]
    assert everything["plant.dynamics"] == ("Integer", _item_value(plant, "dynamics", "sixdof"))
    assert everything["estimator_heading.channel"] == (
        "Integer", _item_value(estimator, "channel", "heading"))
    assert everything["estimator_heading.channel"] != everything["estimator_depth.channel"]
    # the schedule's 16 rows "time depth heading speed": the third is 50 s, 6 ft, 45 deg
    assert everything["mission.schedule_rows"] == ("Integer", "16")
    assert [everything[f"mission.schedule[3,{j}]"][1] for j in (1, 2, 3, 4)] == \
        ["50.0", "6.0", "45.0", "1.68"]
    # "M_uw=0.29; N_uv=-0.05"
    assert everything["plant.coefficient_overrides_rows"] == ("Integer", "2")
    assert everything["plant.coefficient_overrides_name[2]"] == (
        "Integer", _item_value(plant, "coefficient_overrides_name[2]", "N_uv"))
    assert everything["plant.coefficient_overrides_value[2]"] == ("Real", "-0.05")


def test_ssp_default_experiment_has_the_osp_fixed_step_annotation(ssp, autonomous, tmp_path):
    experiment = _ssd(ssp).find("ssd:DefaultExperiment", NS)
    assert float(experiment.get("stopTime")) == 30.0
    algorithm = experiment.find(".//osp:FixedStepAlgorithm", NS)
    assert float(algorithm.get("baseStepSize")) == 0.2
    assert _ssd(ssp).find(".//osp:StepSizeHint", NS) is None  # h = T: nothing to hint
    quarter = write_ssp(build_plan(autonomous.with_experiment(communication_step=0.05)),
                        tmp_path / "quarter.ssp")
    root = _ssd(quarter)
    assert float(root.find(".//osp:FixedStepAlgorithm", NS).get("baseStepSize")) == 0.05
    hints = [float(h.get("value")) for h in root.iterfind(".//osp:StepSizeHint", NS)]
    assert hints == [0.05] * 6
    # The FMUs still sample at T: sample_time stays 0.2.
    assert _ssv(quarter, "resources/plant.ssv")["sample_time"] == ("Real", "0.2")


def _libcosim_osp_schema() -> bytes:
    """The OspSystemStructure XSD libcosim validates against (embedded in libcosimc.so)."""
    libcosimpy = pytest.importorskip("libcosimpy", reason="libcosim (libcosimpy) is in the hosts "
                                     "extra: pip install 'seasquirt-fmi[hosts]'")

    library = Path(libcosimpy.__file__).parent / "libcosimc" / "libcosimc.so"
    data = library.read_bytes()
    for match in re.finditer(rb"<xs:schema.*?</xs:schema>", data, re.S):
        if b"OSPSystemStructure" in match.group(0)[:600]:
            return match.group(0)
    pytest.fail("no OspSystemStructure schema found in libcosimc.so")


def test_osp_file_is_valid_for_libcosims_own_schema(autonomous, tmp_path):
    from lxml import etree

    xml_path = write_osp(build_plan(autonomous), tmp_path / "osp")
    schema = etree.XMLSchema(etree.fromstring(_libcosim_osp_schema()))
    document = etree.parse(str(xml_path))
    assert schema.validate(document), schema.error_log
    root = ET.parse(xml_path).getroot()
    ns = {"o": OSP_NAMESPACE}
    assert root.find("o:Algorithm", ns).text == "fixedStep"
    assert float(root.find("o:BaseStepSize", ns).text) == 0.2
    simulators = root.findall("o:Simulators/o:Simulator", ns)
    assert [s.get("name") for s in simulators] == list(autonomous.order)
    assert {float(s.get("stepSize")) for s in simulators} == {0.2}
    for simulator in simulators:
        assert (tmp_path / "osp" / simulator.get("source")).exists()
    plant = root.find("o:Simulators/o:Simulator[@name='plant']", ns)
    values = {v.get("variable"): v[0] for v in plant.iterfind("o:InitialValues/o:InitialValue", ns)}
    assert values["dynamics"].tag == f"{{{OSP_NAMESPACE}}}Integer"
    assert values["dynamics"].get("value") == _item_value(
        build_plan(autonomous).fmu_paths["plant"], "dynamics", "sixdof")
    assert not [v for v in root.iter(f"{{{OSP_NAMESPACE}}}String")]
    assert len(root.findall("o:Connections/o:VariableConnection", ns)) == \
        2 * len(ESTIMATOR_TO_CONTROLLER) + 14


def test_container_validates_clean_and_exposes_every_output(autonomous, tmp_path):
    pytest.importorskip("fmu_manipulation_toolbox", reason="the container FMU's toolbox is in "
                        "the hosts extra: pip install 'seasquirt-fmi[hosts]'")
    from fmpy.validation import validate_fmu

    plan = build_plan(autonomous)
    fmu = write_container(plan, tmp_path / "autonomous_container.fmu")
    assert validate_fmu(str(fmu)) == []
    description = read_model_description(str(fmu))
    variables = {v.name: v for v in description.modelVariables}
    assert not [v for v in variables.values() if v.causality in ("input", "parameter")]
    outputs = [v.name for v in description.modelVariables if v.causality == "output"]
    assert outputs == container_output_names(plan)
    assert variables["plant.depth"].unit == "ft"
    assert variables["controller_heading.thrust_port"].unit == "lbf"
    assert variables["estimator_depth.safety_net_active"].type == "Boolean"
    assert float(description.defaultExperiment.stepSize) == 0.2
    with zipfile.ZipFile(fmu) as archive:
        text = archive.read("resources/container.txt").decode()
    lines = text.splitlines()
    assert lines[lines.index("# Container flags <MT> <Profiling> <Sequential>") + 1] == "0 0 1"
    embedded = [line.split()[0] for line in lines if line.endswith(".fmu 2 0")]
    assert embedded == [f"{name}.fmu" for name in autonomous.order]  # Gauss-Seidel order
    # No String start value: choices go in as Integers, the schedule and overrides as numbers.
    strings = [lines[i + 1] for i, line in enumerate(lines)
               if line.startswith("# Start values of ") and " - string:" in line]
    assert strings == ["0 0"] * len(autonomous.order)


def test_cli_writes_all_three(built_fmus, tmp_path, capsys):
    assert main(["export", "ssp", "depth-step", "--out", str(tmp_path / "d.ssp")]) == 0
    assert main(["export", "osp", "depth-step", "--out", str(tmp_path / "osp")]) == 0
    container = main(["export", "container", "depth-step", "--out", str(tmp_path / "d.fmu")])
    captured = capsys.readouterr()
    if importlib.util.find_spec("fmu_manipulation_toolbox") is None:
        # without the hosts extra the command says which extra to install
        assert container == 2 and "seasquirt-fmi[hosts]" in captured.err
    else:
        assert container == 0 and (tmp_path / "d.fmu").exists()
        assert "wrote container" in captured.out
    assert (tmp_path / "d.ssp").exists()
    assert (tmp_path / "osp" / "OspSystemStructure.xml").exists()
    assert main(["export", "ssp", "no-such-scenario"]) == 2
    assert "unknown scenario" in capsys.readouterr().err


def test_a_wildcard_matching_nothing_is_an_error(built_fmus):
    scenario = Scenario(
        name="bad", description="", source="test", experiment=Experiment(stop_time=1.0),
        components={"mission": Component("mission", "MissionSchedule"),
                    "plant": Component("plant", "SeaSquirtPlant")},
        connections=(Connection("mission.*", "plant.*"),), order=("mission", "plant"),
        record=None)
    with pytest.raises(ScenarioError, match="matches no output/input pair"):
        build_plan(scenario)


def test_a_misspelt_parameter_is_named(built_fmus):
    scenario = load_scenario("depth-step")
    scenario.components["plant"].parameters["initial_dept"] = 5.0
    try:
        with pytest.raises(ScenarioError, match="initial_dept"):
            build_plan(scenario)
    finally:
        del scenario.components["plant"].parameters["initial_dept"]


def test_a_foreign_controllers_scenario_exports_the_system_the_master_runs(tmp_path, capsys,
                                                                          built_fmus):
    # The C PD of tests/own_fmus.py has no `measurement` input, which autonomous wires to
    # controller_depth: the export leaves that inherited connection out, as the master does.
    from tests.own_fmus import build_c_pd

    fmu = build_c_pd(tmp_path)
    path = tmp_path / "swap.toml"
    path.write_text(f'extends = "autonomous"\n[components.controller_depth]\nfmu = "{fmu.name}"\n'
                    'unset = ["channel"]\n')
    scenario = load_scenario(str(path))
    plan = build_plan(scenario)
    assert [(c.source, c.target) for c in plan.left_out] == [
        ("plant.depth_measured", "controller_depth.measurement")]
    inputs = {v.name for v in read_model_description(str(fmu)).modelVariables
              if v.causality == "input"}
    with Master(scenario) as master:
        fed = {c.target_variable for c in master.concrete_connections()
               if c.target_component == "controller_depth" and c.target_variable in inputs}
    assert set(plan.connected_inputs("controller_depth")) == fed
    assert main(["export", "ssp", str(path), "--out", str(tmp_path / "swap.ssp")]) == 0
    assert "plant.depth_measured -> controller_depth.measurement" in capsys.readouterr().err
