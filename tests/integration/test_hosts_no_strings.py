"""Every host configures the FMUs without one String: choices by number, tables in numeric form.

Some hosts (OMSimulator) apply Real, Integer and Boolean start values and drop
Strings. The exported SSP of a built-in scenario carries none: a choice
(``channel = "heading"``) is written as the Integer of its item, a table's text
(the mission ``schedule``, the plant's ``coefficient_overrides``) as its
numeric variables. These tests strip every String start value from the
exported parameter sets anyway, as such a host would, fly the SSP in libcosim
and Ecos and compare with our Jacobi master, which runs the same algorithm
(docs/hosts.md): the runs agree to rounding, so a start value the host did not
apply shows at once (the heading channel's estimator left on ``depth`` misses
the first heading step by degrees).

Also here: a choice value outside the items is refused by the FMU itself
(fmi2Error at the fmi2SetInteger, naming it), and by the master before the run
with the items named; no FMU or SSP component carries a name hosts reserve
(OMSimulator's ``model``, ``root``, ``system``); a scenario still writing the
plant's former ``model`` is told the new name.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmpy import read_model_description

from seasquirt.cli import main
from seasquirt.export import build_plan
from seasquirt.master import Master
from seasquirt.metrics import wrap_deg_array
from seasquirt.scenario import ScenarioError, apply_overrides, load_scenario
from seasquirt.ssp import SSD, SSV, write_ssp
from tests.support import fly

pytestmark = pytest.mark.integration

STOP = 120.0  # [s] both heading steps of the autonomous mission, the 75-95 s stuck thruster,
#               three tethered depth steps
SCENARIOS = ("autonomous", "fault-thruster-stuck", "tethered-lqg")
DEPTH_AGREEMENT = 1e-9  # [ft] "to rounding": libcosim's integer-nanosecond clock
HEADING_AGREEMENT = 1e-7  # [deg]
RESERVED = {"model", "root", "system"}  # OMSimulator parses these out of its signal paths
HOSTS_EXTRA = "pip install 'seasquirt-fmi[hosts]'"
NS = {"ssd": SSD, "ssv": SSV}


def _scenario(name):
    return load_scenario(name).with_experiment(stop_time=STOP)


def strip_strings(ssp: Path, out: Path) -> int:
    """Copy ``ssp`` to ``out`` without any ssv:String parameter; return how many went."""
    removed = 0
    with zipfile.ZipFile(ssp) as source, zipfile.ZipFile(out, "w") as target:
        for info in source.infolist():
            data = source.read(info.filename)
            if info.filename.endswith(".ssv"):
                root = ET.fromstring(data)
                parameters = root.find("ssv:Parameters", NS)
                for parameter in list(parameters):
                    if parameter.find("ssv:String", NS) is not None:
                        parameters.remove(parameter)
                        removed += 1
                data = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
            target.writestr(info, data)
    return removed


def string_starts(ssp: Path) -> list:
    """``[(file, parameter)]`` of every ssv:String start value in ``ssp``."""
    found = []
    with zipfile.ZipFile(ssp) as archive:
        for name in archive.namelist():
            if name.endswith(".ssv"):
                root = ET.fromstring(archive.read(name))
                found += [(name, p.get("name")) for p in root.iterfind(
                    "ssv:Parameters/ssv:Parameter", NS) if p.find("ssv:String", NS) is not None]
    return found


@pytest.fixture(scope="module")
def jacobi_runs(built_fmus):
    """Our master's Jacobi run of each scenario: {name: Result}."""
    return {name: fly(_scenario(name), mode="jacobi") for name in SCENARIOS}


@pytest.fixture(scope="module")
def stripped(built_fmus, tmp_path_factory):
    """Each scenario's exported SSP with every String start value removed: {name: Path}."""
    folder = tmp_path_factory.mktemp("no_strings")
    found = {}
    for name in SCENARIOS:
        exported = write_ssp(build_plan(_scenario(name)), folder / f"{name}.ssp")
        # The export writes none; a String-dropping host would lose nothing.
        assert string_starts(exported) == [], name
        found[name] = folder / f"{name}-stripped.ssp"
        assert strip_strings(exported, found[name]) == 0
        assert string_starts(found[name]) == []
    return found


HOST_SCRIPT = """
import sys
import numpy as np
from seasquirt.ecos import run_ecos
from seasquirt.ssp import run_libcosim
host, ssp, stop, out = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
run = run_libcosim if host == "libcosim" else run_ecos
_, values = run(ssp, stop, ["plant.depth", "plant.heading"])
np.savez(out, **values)
"""


def _host_run(host, ssp, out):
    """The host's run in a child process: a host that aborts (libcosim's C++ terminate on a
    failed FMU) fails this test, not the test session."""
    module = {"libcosim": "libcosimpy", "ecos": "ecospy"}[host]
    if importlib.util.find_spec(module) is None:
        pytest.skip(f"{host} ({module}) is in the hosts extra: {HOSTS_EXTRA}")
    done = subprocess.run([sys.executable, "-c", HOST_SCRIPT, host, str(ssp), repr(STOP),
                           str(out)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"{host} failed:\n{done.stderr[-3000:]}"
    return dict(np.load(out))


@pytest.mark.parametrize("host", ["libcosim", "ecos"])
@pytest.mark.parametrize("name", SCENARIOS)
def test_the_ssp_without_strings_flies_as_our_jacobi_master(host, name, stripped, jacobi_runs,
                                                           tmp_path):
    values = _host_run(host, stripped[name], tmp_path / "host.npz")
    jacobi = jacobi_runs[name]
    # The host's sample n is the state after step n + 1, our row n + 1.
    depth = values["plant.depth"][:-1] - jacobi["plant.depth"][1:]
    heading = wrap_deg_array(values["plant.heading"][:-1] - jacobi["plant.heading"][1:])
    print(f"{host} {name}: max |depth - jacobi| = {np.max(np.abs(depth)):.3g} ft, "
          f"max |heading - jacobi| = {np.max(np.abs(heading)):.3g} deg")
    assert len(depth) == round(STOP / 0.2) - 1
    assert np.max(np.abs(depth)) <= DEPTH_AGREEMENT
    assert np.max(np.abs(heading)) <= HEADING_AGREEMENT
    if name != "tethered-lqg":
        # the heading channel ran as heading: the 45 deg step of 50 s is flown (and
        # the -45 deg of 110 s begun), which the depth-channel defaults would not do
        assert np.max(jacobi["plant.heading"]) > 40.0


def test_a_channel_outside_the_items_fails_the_fmus_own_set(built_fmus, tmp_path):
    """fmi2SetInteger of a value that is no item: fmi2Error, and the log names the parameter."""
    from fmpy import extract
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    from seasquirt.fmu_log import drop_sink, make_callbacks

    path = str(built_fmus["SeaSquirtEstimator"])
    description = read_model_description(path)
    channel = next(v for v in description.modelVariables if v.name == "channel")
    items = [int(i.value) for i in channel.declaredType.items] if channel.declaredType \
        else list(range(1, int(channel.max) + 1))
    assert items == [1, 2]
    records = []
    key, callbacks = make_callbacks(records.append)
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=extract(path, str(tmp_path / "x")),
                    modelIdentifier=description.coSimulation.modelIdentifier,
                    instanceName="estimator")
    fmu.instantiate(callbacks=callbacks, loggingOn=True)
    try:
        fmu.setInteger([channel.valueReference], [2])  # an item: accepted
        with pytest.raises(FMICallException) as failure:
            fmu.setInteger([channel.valueReference], [7])
        assert int(failure.value.status) == 3  # fmi2Error
        errors = [r.message for r in records if r.status == 3]
        assert any("channel = 7" in m and "heading" in m for m in errors), errors
    finally:
        # fmi2FreeInstance only: freeInstance() would dlclose the library (tests/conftest.py)
        fmu.fmi2FreeInstance(fmu.component)
        drop_sink(key)


def test_no_fmu_variable_and_no_ssp_component_has_a_name_hosts_reserve(built_fmus, tmp_path):
    for model, path in built_fmus.items():
        names = {v.name for v in read_model_description(str(path)).modelVariables}
        assert not names & RESERVED, model
    plant = {v.name: v for v in read_model_description(
        str(built_fmus["SeaSquirtPlant"])).modelVariables}
    assert "model" not in plant and "dynamics" in plant
    for name in SCENARIOS + ("depth-step",):
        ssp = write_ssp(build_plan(_scenario(name)), tmp_path / f"{name}.ssp")
        with zipfile.ZipFile(ssp) as archive:
            root = ET.fromstring(archive.read("SystemStructure.ssd"))
        components = {c.get("name") for c in root.iterfind(".//ssd:Component", NS)}
        assert components and not components & RESERVED, name


def test_a_scenario_still_setting_the_plants_model_is_told_the_new_name(built_fmus, tmp_path,
                                                                        capsys):
    path = tmp_path / "old.toml"
    path.write_text('extends = "depth-step"\n[components.plant.parameters]\n'
                    'model = "reduced"\n')
    scenario = load_scenario(str(path))
    expected = "'model' was renamed to 'dynamics': write dynamics = ..."
    with pytest.raises(ScenarioError, match=expected):
        Master(scenario)
    with pytest.raises(ScenarioError, match=expected):
        build_plan(scenario)
    assert main(["run", "depth-step", "--set", "plant.model=reduced", "--stop-time", "1",
                 "--no-plot", "--quiet", "--out", str(tmp_path / "out")]) == 2
    assert "renamed to 'dynamics'" in capsys.readouterr().err


@pytest.mark.parametrize("assignment, message", [
    ("controller.channel=headng", "controller.channel = 'headng' is not one of 'depth' (1), "
                                  "'heading' (2)"),
    ("controller.channel=3", "controller.channel = 3 is not one of 'depth' (1), 'heading' (2)"),
    ("plant.dynamics=fivedof", "plant.dynamics = 'fivedof' is not one of 'sixdof' (1), "
                               "'reduced' (2)"),
    ("plant.initial_depth=5000.0", "plant.initial_depth = 5000.0 is outside its range "
                                   "[-5, 2000] ft")])
def test_set_is_checked_against_the_model_description_before_the_run(built_fmus, assignment,
                                                                      message):
    scenario = apply_overrides(load_scenario("depth-step"), [assignment])
    for prepare in (Master, build_plan):
        with pytest.raises(ScenarioError) as error:
            prepare(scenario)
        assert message in str(error.value)


def test_a_choice_by_item_value_flies_as_by_name(built_fmus):
    by_name = fly(_scenario("depth-step"), stop_time=20.0)
    by_value = fly(_scenario("depth-step"), stop_time=20.0,
                   overrides=["controller.channel=1", "plant.dynamics=2"])
    np.testing.assert_array_equal(by_name["plant.depth"], by_value["plant.depth"])
    assert abs(by_name["plant.depth"][-1] - 6.0) < 0.3  # the 10 s step to 6 ft is flown


def test_fmpy_users_give_names_and_text_and_the_fmu_gets_numbers(built_fmus):
    """fmu_start_values: what fmpy's simulate_fmu needs for a choice by name and a table by text."""
    from fmpy import simulate_fmu

    from seasquirt.start_values import fmu_start_values

    mission = built_fmus["MissionSchedule"]
    values = fmu_start_values(mission, {"schedule": "0 5 0 0; 10 7 45 1.68"})
    assert "schedule" not in values and values["schedule_rows"] == 2
    rows = simulate_fmu(str(mission), stop_time=20.0, output_interval=0.2, start_values=values)
    # fmpy stamps t_n with the output of the step from t_{n-1}: the command valid then
    late = rows["time"] > 10.0 + 1e-9
    assert np.all(rows["depth_command"][late] == 7.0)
    assert np.all(rows["depth_command"][~late] == 5.0)
    assert np.all(rows["heading_command"][late] == 45.0)
    controller = built_fmus["PolePlacementController"]
    assert fmu_start_values(controller, {"channel": "heading", "mixing_priority": "speed"}) == {
        "channel": 2, "mixing_priority": 2}
    with pytest.raises(ScenarioError, match="no parameter 'model'; it was renamed to 'dynamics'"):
        fmu_start_values(built_fmus["SeaSquirtPlant"], {"model": "reduced"})
