"""SeaSquirtPlant through fmpy: clean description, FMU run = in-process run bit for bit,
state save/restore, bad parameters named in the log."""

import math

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from seasquirt_fmus.common.ports import PLANT_INPUTS, PLANT_OUTPUTS
from seasquirt_fmus.plant.slave import SeaSquirtPlant
from tests.fmu_harness import ERROR, LogCapture, fmi_status, set_value
from tests.support import T

pytestmark = pytest.mark.integration

NAME = "SeaSquirtPlant"
OUTPUTS = [p.name for p in PLANT_OUTPUTS]
INPUTS = [p.name for p in PLANT_INPUTS]
NOISY = {"seed": 11, "depth_noise_std": 0.1, "heading_noise_std": 0.5, "yaw_rate_drift": 0.01,
         "thrust_disturbance_amplitude": 1.0, "thrust_disturbance_period": 15.0,
         "current_speed": 0.3, "current_direction": 30.0, "buoyancy_events": "10:-0.75",
         "port_forward_setpoint_error": 0.5}


def commands(n):
    return (2.0 * math.sin(0.15 * n), 1.0 + math.sin(0.05 * n), 1.0 - math.sin(0.05 * n))


class _Plant:
    """One fmpy instance of the plant with batched input/output references."""

    def __init__(self, path, tmp_path, parameters=None, instance="plant"):
        self.logged = LogCapture()
        description = read_model_description(str(path))
        unzipped = extract(str(path), unzipdir=str(tmp_path / instance))
        self.fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzipped,
                             modelIdentifier=description.coSimulation.modelIdentifier,
                             instanceName=instance)
        refs = {v.name: v.valueReference for v in description.modelVariables}
        self.fmu.instantiate(callbacks=self.logged.callbacks, loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        statuses = []  # a rejected parameter is fmi2Error from its setter or initialization
        for name, value in (parameters or {}).items():
            statuses.append(set_value(self.fmu, description, name, value))
        statuses.append(fmi_status(self.fmu.exitInitializationMode))
        self.initialization_status = max(statuses)
        self._inputs = [refs[n] for n in INPUTS]
        self._outputs = [refs[n] for n in OUTPUTS]

    def step(self, time, step, thrusts):
        self.fmu.setReal(self._inputs, list(thrusts))
        try:
            self.fmu.doStep(time, step)
        except FMICallException as failure:
            return failure.status
        return 0

    def outputs(self):
        return self.fmu.getReal(self._outputs)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def in_process(parameters, steps):
    plant = SeaSquirtPlant(instance_name="reference")
    plant.setup_experiment(0.0)
    for name, value in parameters.items():
        setattr(plant, name, value)
    plant.exit_initialization_mode()
    rows = []
    for n in range(steps):
        plant.thrust_vertical, plant.thrust_port, plant.thrust_starboard = commands(n)
        assert plant.do_step(n * T, T)
        rows.append([getattr(plant, name) for name in OUTPUTS])
    return np.array(rows)


def test_validates_clean_with_the_contract_ports(built_fmus):
    path = built_fmus[NAME]
    assert validate_fmu(str(path)) == []
    description = read_model_description(str(path))
    variables = {v.name: v for v in description.modelVariables}
    for port in PLANT_INPUTS:
        assert variables[port.name].causality == "input"
        assert variables[port.name].variability == "continuous"
    for port in PLANT_OUTPUTS:
        assert variables[port.name].causality == "output"
        assert variables[port.name].variability == "continuous"
        assert variables[port.name].unit == port.unit
    # a choice is an Integer 1..n that its description spells out (libcosim drops
    # Enumerations); no variable is named model
    dynamics = variables["dynamics"]
    assert (dynamics.type, dynamics.start, dynamics.min, dynamics.max) == ("Integer", "1", "1", "2")
    assert "1 = sixdof, 2 = reduced" in dynamics.description and "model" not in variables
    # the default vehicle is the one the thesis flew, the table one value away
    assert variables["coefficient_set"].start == "1"
    assert "1 = calibrated, 2 = table_a2_1" in variables["coefficient_set"].description
    assert "table_a2_1" in variables["coefficient_set"].description
    assert "calibrated" in description.description and "table_a2_1" in description.description
    assert float(variables["internal_step"].start) == 0.025
    assert description.defaultExperiment.stepSize == "0.2"
    assert all(not u.dependencies for u in description.outputs)


@pytest.mark.parametrize("model", ["sixdof", "reduced"])
def test_fmu_run_equals_the_in_process_run_bit_for_bit(built_fmus, tmp_path, model):
    parameters = dict(NOISY, dynamics=model)
    reference = in_process(parameters, 150)
    first = _Plant(built_fmus[NAME], tmp_path, parameters, "first")
    second = _Plant(built_fmus[NAME], tmp_path, parameters, "second")  # same process
    try:
        rows_first, rows_second = [], []
        for n in range(150):
            assert first.step(n * T, T, commands(n)) == 0
            assert second.step(n * T, T, commands(n)) == 0
            rows_first.append(first.outputs())
            rows_second.append(second.outputs())
    finally:
        first.close()
        second.close()
    assert np.array_equal(np.array(rows_first), reference)
    assert np.array_equal(np.array(rows_second), reference)
    depth_measured = reference[:, OUTPUTS.index("depth_measured")]
    assert np.std(np.diff(depth_measured)) > 0.05  # the noise really was on


def test_numeric_tables_fly_exactly_as_their_text(built_fmus, tmp_path):
    """A host that sets no String gives the buoyancy events and overrides as numbers."""
    text = dict(NOISY, buoyancy_events="10:-0.75; 20:0.25", coefficient_overrides="Z_ww=-3.2")
    numbers = dict(NOISY, buoyancy_events="")
    numbers.update({"buoyancy_events_rows": 2, "buoyancy_events[1,1]": 10.0,
                    "buoyancy_events[1,2]": -0.75, "buoyancy_events[2,1]": 20.0,
                    "buoyancy_events[2,2]": 0.25, "coefficient_overrides_rows": 1,
                    "coefficient_overrides_name[1]": "Z_ww",
                    "coefficient_overrides_value[1]": -3.2})
    runs = []
    for instance, parameters in (("text", text), ("numbers", numbers)):
        plant = _Plant(built_fmus[NAME], tmp_path, parameters, instance)
        try:
            assert plant.initialization_status == 0
            runs.append([plant.outputs() for n in range(150)
                         if plant.step(n * T, T, commands(n)) == 0])
        finally:
            plant.close()
    assert len(runs[0]) == 150 and runs[0] == runs[1]
    assert runs[0] != [row for row in in_process(NOISY, 150).tolist()]  # the tables acted


def test_state_restore_continues_bit_identically(built_fmus, tmp_path):
    plant = _Plant(built_fmus[NAME], tmp_path, NOISY)
    try:
        for n in range(60):
            plant.step(n * T, T, commands(n))
        state = plant.fmu.serializeFMUstate(plant.fmu.getFMUstate())
        first = []
        for n in range(60, 120):
            plant.step(n * T, T, commands(n))
            first.append(plant.outputs())
        plant.fmu.setFMUstate(plant.fmu.deSerializeFMUstate(state))
        for n in range(60, 120):
            plant.step(n * T, T, commands(n))
            assert plant.outputs() == first[n - 60]
    finally:
        plant.close()


@pytest.mark.parametrize("name, value", [("mass", -1.0), ("depth_quantization", 0.0),
                                         ("buoyancy_events", "5:"), ("dynamics", 3),
                                         ("coefficient_set", 3)])
def test_bad_parameter_fails_initialization_naming_it(built_fmus, tmp_path, name, value):
    plant = _Plant(built_fmus[NAME], tmp_path, {name: value})
    try:
        assert plant.initialization_status == ERROR
        assert plant.step(0.0, T, (0.0, 0.0, 0.0)) == ERROR
        assert any(name in text and str(value) in text for _, text in plant.logged.messages)
    finally:
        plant.close()


@pytest.mark.parametrize("model", ["sixdof", "reduced"])
def test_a_communication_step_of_T_over_2_gives_the_same_samples(built_fmus, tmp_path, model):
    parameters = dict(NOISY, dynamics=model)
    coarse = _Plant(built_fmus[NAME], tmp_path, parameters, "coarse")
    fine = _Plant(built_fmus[NAME], tmp_path, parameters, "fine")
    try:
        for n in range(100):
            assert coarse.step(n * T, T, commands(n)) == 0
            assert fine.step(n * T, T / 2, commands(n)) == 0
            assert fine.step(n * T + T / 2, T / 2, commands(n)) == 0
            assert np.allclose(fine.outputs(), coarse.outputs(), rtol=0.0, atol=1e-9)
    finally:
        coarse.close()
        fine.close()
