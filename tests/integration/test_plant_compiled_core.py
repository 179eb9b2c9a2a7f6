"""The plant FMU's compiled six-dof core: shipped, selected, the same results, and its fallback.

Through the built FMU: the autonomous mission under the project's master with
``compiled_core`` true and false, on both coefficient sets with waves and a
current, gives the same recorded outputs (the tolerance of the requirement,
1e-12 ft and 1e-10 deg, and in fact every float); a NaN input is still fmi2Error
naming it; a build whose compiler is missing says so and ships an FMU that runs
the Python core, with the same outputs.
"""

import math
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from tests.fmu_harness import ERROR, OK, WARNING, LogCapture, fmi_status
from tests.support import T, fly_output

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]
LIBRARY = "plant/libsixdof_core.so"
# Section 4.2.2's 1 lbf wave and a 0.3 ft/s current across the track
WAVES_AND_CURRENT = ["plant.thrust_disturbance_amplitude=1.0",
                     "plant.thrust_disturbance_period=15.0", "plant.current_speed=0.3",
                     "plant.current_direction=30.0"]
COEFFICIENT_SETS = {  # the scenario calibrates by overrides: as printed needs them off
    "calibrated": ['plant.coefficient_set="calibrated"'],
    "table_a2_1": ['plant.coefficient_set="table_a2_1"', 'plant.coefficient_overrides=""'],
}
OUTPUTS = ("depth", "heading", "yaw_rate", "pitch", "roll", "north", "east")


def _core_lines(log):
    return [record.message for record in log if record.instance == "plant"
            and ("six-dof core" in record.message or "compiled_core" in record.message)]


@pytest.mark.parametrize("coefficient_set", sorted(COEFFICIENT_SETS))
def test_the_autonomous_mission_is_the_same_with_either_core(built_fmus, coefficient_set):
    fmu_dir = Path(built_fmus["SeaSquirtPlant"]).parent
    runs = {compiled: fly_output("autonomous", fmu_dir=fmu_dir, overrides=(
        COEFFICIENT_SETS[coefficient_set] + WAVES_AND_CURRENT
        + [f"plant.compiled_core={str(compiled).lower()}"])) for compiled in (True, False)}
    assert _core_lines(runs[True].log) == ["plant: six-dof core: compiled C (libsixdof_core.so)"]
    assert _core_lines(runs[False].log) == ["plant: six-dof core: Python (compiled_core = false)"]
    compiled, python = runs[True].result, runs[False].result
    depth_error = np.max(np.abs(compiled["plant.depth"] - python["plant.depth"]))
    heading_error = np.max(np.abs((compiled["plant.heading"] - python["plant.heading"]
                                   + 180.0) % 360.0 - 180.0))
    assert depth_error <= 1e-12 and heading_error <= 1e-10, (depth_error, heading_error)
    for name in OUTPUTS:  # the same floats, every one
        np.testing.assert_array_equal(compiled[f"plant.{name}"], python[f"plant.{name}"])
    assert np.ptp(python["plant.depth"]) > 2.0  # it flew the depth steps


# every sensor's noise, the gyro's drift, a lagged thruster and set-point errors: the
# compiled core's one call then covers the thrust map and every reading's arithmetic
NOISY_SENSORS = ["plant.depth_noise_std=0.1", "plant.heading_noise_std=0.5",
                 "plant.pitch_noise_std=0.2", "plant.roll_noise_std=0.2",
                 "plant.yaw_rate_noise_std=0.3", "plant.yaw_rate_drift=0.05",
                 "plant.thrust_time_constant=0.3", "plant.vertical_forward_setpoint_error=0.4",
                 "plant.port_reverse_setpoint_error=0.3", "plant.battery_voltage=20.0"]
MEASURED = ("depth_measured", "heading_measured", "pitch_measured", "roll_measured",
            "yaw_rate_measured")


def test_the_sensors_read_the_same_with_either_core(built_fmus):
    fmu_dir = Path(built_fmus["SeaSquirtPlant"]).parent
    runs = {compiled: fly_output("autonomous", fmu_dir=fmu_dir, overrides=(
        NOISY_SENSORS + WAVES_AND_CURRENT + [f"plant.compiled_core={str(compiled).lower()}"]))
        for compiled in (True, False)}
    compiled, python = runs[True].result, runs[False].result
    depth_error = np.max(np.abs(compiled["plant.depth"] - python["plant.depth"]))
    assert depth_error <= 1e-12, depth_error
    for name in OUTPUTS + MEASURED:  # the same floats, every one
        np.testing.assert_array_equal(compiled[f"plant.{name}"], python[f"plant.{name}"])
    assert np.ptp(python["plant.heading_measured"]) > 90.0  # it flew the turns


class _Plant:
    """One fmpy instance of a plant FMU with its log."""

    def __init__(self, path, unzipped, name, compiled=True):
        self.logged = LogCapture()
        description = read_model_description(str(path))
        self.refs = {v.name: v.valueReference for v in description.modelVariables}
        self.fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzipped,
                             modelIdentifier="SeaSquirtPlant", instanceName=name)
        self.fmu.instantiate(callbacks=self.logged.callbacks, loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.setBoolean([self.refs["compiled_core"]], [compiled])
        self.fmu.setReal([self.refs["thrust_disturbance_amplitude"]], [1.0])
        self.status = fmi_status(self.fmu.exitInitializationMode)
        self.inputs = [self.refs[n] for n in ("thrust_vertical", "thrust_port", "thrust_starboard")]
        self.outputs = [self.refs[n] for n in OUTPUTS]

    def fly(self, steps):
        rows = []
        for k in range(steps):
            self.fmu.setReal(self.inputs, [2.0 * math.sin(0.1 * k), 1.5, 1.0])
            self.fmu.doStep(k * T, T)
            rows.append(self.fmu.getReal(self.outputs))
        return rows

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def test_the_fmu_ships_the_core_and_compiled_core_selects_it(built_fmus, tmp_path):
    path = built_fmus["SeaSquirtPlant"]
    with zipfile.ZipFile(path) as archive:
        assert any(name.endswith(LIBRARY) for name in archive.namelist())
    unzipped = extract(str(path), unzipdir=str(tmp_path / "plant"))
    plants = [_Plant(path, unzipped, f"plant_{c}", compiled=c) for c in (True, False)]
    try:
        assert [p.status for p in plants] == [OK, OK]
        rows = [p.fly(100) for p in plants]
        assert rows[0] == rows[1]
        messages = [[text for _, text in p.logged.messages if "core" in text] for p in plants]
        assert messages == [["plant_True: six-dof core: compiled C (libsixdof_core.so)"],
                            ["plant_False: six-dof core: Python (compiled_core = false)"]]
    finally:
        for plant in plants:
            plant.free()


@pytest.mark.parametrize("port", ["thrust_vertical", "thrust_port", "thrust_starboard"])
def test_a_nan_input_is_fmi2error_naming_it_with_the_compiled_core(built_fmus, tmp_path, port):
    path = built_fmus["SeaSquirtPlant"]
    plant = _Plant(path, extract(str(path), unzipdir=str(tmp_path / port)), "plant")
    try:
        plant.fly(3)
        values = [1.0, 1.0, 1.0]
        values[plant.inputs.index(plant.refs[port])] = math.nan
        assert fmi_status(plant.fmu.setReal, plant.inputs, values) == ERROR
        errors = [text for status, text in plant.logged.messages if status == ERROR]
        assert any(port in text and "nan" in text for text in errors), errors
        assert fmi_status(plant.fmu.doStep, 3 * T, T) == OK  # on the last good value
        assert all(math.isfinite(x) for x in plant.fmu.getReal(plant.outputs))
    finally:
        plant.free()


PROBE = """
import sys, json, os
sys.path.insert(0, sys.argv[1])
from fmpy import extract
from tests.integration.test_plant_compiled_core import _Plant
plant = _Plant(sys.argv[2], extract(sys.argv[2]), "fallback")
rows = plant.fly(50)
print(json.dumps({"status": plant.status, "rows": rows, "log": plant.logged.messages}))
sys.stdout.flush()
os._exit(0)
"""


def test_a_build_without_a_compiler_says_so_and_its_fmu_runs_the_python_core(
        built_fmus, tmp_path):
    import json

    environment = {**os.environ, "CC": str(tmp_path / "no-such-compiler")}
    code = ("import sys; from pathlib import Path; from seasquirt.build import build_all; "
            "build_all(dest_dir=Path(sys.argv[1]), only=['SeaSquirtPlant'])")
    completed = subprocess.run([sys.executable, "-c", code, str(tmp_path / "out")],
                               capture_output=True, text=True, env=environment, timeout=300,
                               cwd=ROOT)
    assert completed.returncode == 0, completed.stderr
    assert ("SeaSquirtPlant without its compiled plant.sixdof_c (no C compiler "
            f"'{tmp_path / 'no-such-compiler'}' on PATH): it runs its Python code instead"
            in completed.stderr), completed.stderr
    fallback = tmp_path / "out" / "SeaSquirtPlant.fmu"
    with zipfile.ZipFile(fallback) as archive:
        assert not any(name.endswith(".so") and "resources" in name
                       for name in archive.namelist())
    # In a child: the fallback FMU carries pythonfmu's binary, loaded at no other path here.
    probe = subprocess.run([sys.executable, "-c", PROBE, str(ROOT), str(fallback)],
                           capture_output=True, text=True, timeout=120)
    assert probe.returncode == 0, probe.stderr
    report = json.loads(probe.stdout)
    assert report["status"] == OK
    warnings = [text for status, text in report["log"] if status == WARNING]
    assert any("compiled_core = true, but no compiled core at" in text
               and "runs its Python core" in text for text in warnings), report["log"]
    path = built_fmus["SeaSquirtPlant"]
    plant = _Plant(path, extract(str(path), unzipdir=str(tmp_path / "compiled")), "compiled")
    try:
        assert plant.fly(50) == report["rows"]
    finally:
        plant.free()
