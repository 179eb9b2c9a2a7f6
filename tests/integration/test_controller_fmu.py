"""The four controller FMUs through fmpy: clean descriptions, identical ports, Error on NaN,
and one closed loop in which only the controller FMU path changes."""

import math
import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from seasquirt.scenario import Component, Connection, Experiment, Scenario
from seasquirt_fmus.common.ports import (CONTROLLER_INPUTS, CONTROLLER_OUTPUTS,
                                         ESTIMATOR_TO_CONTROLLER)
from tests.fmu_harness import ERROR, LogCapture, fmi_status, set_value
from tests.support import fly

pytestmark = pytest.mark.integration

CONTROLLERS = ("PolePlacementController", "LQGController", "SlidingModeController",
               "RobustController")


def _do_step_status(fmu, time, step):
    """fmi2DoStep's status; fmpy raises for anything worse than a warning."""
    try:
        fmu.doStep(time, step)
    except FMICallException as failure:
        return failure.status
    return 0


@pytest.mark.parametrize("model_name", CONTROLLERS)
def test_validates_clean(built_fmus, model_name):
    assert validate_fmu(str(built_fmus[model_name])) == []


def _port_table(path):
    description = read_model_description(str(path))
    return [(v.name, v.causality, v.type, v.variability, v.unit, v.description)
            for v in description.modelVariables if v.causality in ("input", "output")]


def test_identical_port_lists_across_the_four(built_fmus):
    tables = {name: _port_table(built_fmus[name]) for name in CONTROLLERS}
    reference = tables["PolePlacementController"]
    assert [row[0] for row in reference] == [p.name for p in CONTROLLER_INPUTS + CONTROLLER_OUTPUTS]
    for name in CONTROLLERS[1:]:
        assert tables[name] == reference, name
    description = read_model_description(str(built_fmus["LQGController"]))
    units = {v.name: v.unit for v in description.modelVariables}
    assert units["control"] == "lbf" and units["speed"] == "lbf"


def _instantiate(path, tmp_path, logged, channel="depth"):
    description = read_model_description(str(path))
    unzipped = extract(str(path), unzipdir=str(tmp_path / path.stem))
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzipped,
                    modelIdentifier=description.coSimulation.modelIdentifier,
                    instanceName="controller")
    fmu.instantiate(callbacks=logged.callbacks, loggingOn=True)
    references = {v.name: v.valueReference for v in description.modelVariables}
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    assert set_value(fmu, description, "channel", channel) == 0
    fmu.exitInitializationMode()
    return fmu, references


@pytest.mark.parametrize("model_name", CONTROLLERS)
def test_nan_input_is_an_error_with_a_message_naming_it(built_fmus, model_name, tmp_path):
    logged = LogCapture()
    fmu, refs = _instantiate(built_fmus[model_name], tmp_path, logged)
    try:
        fmu.setReal([refs[name] for name in ("b1", "a1", "b2", "c", "reference", "desired",
                                             "desired_next", "measurement")],
                    [0.002, 0.9, 0.02, -0.5, 1.0, 1.0, 1.0, 0.0])
        fmu.doStep(0.0, 0.2)
        good = fmu.getReal([refs["control"]])[0]
        assert 0.0 < good <= 5.0
        assert fmi_status(fmu.setReal, [refs["b2"]], [math.nan]) == ERROR
        assert any("b2" in text and "nan" in text for _, text in logged.messages), logged.messages
        assert fmu.getReal([refs["control"]])[0] == good  # held, not NaN
        # The last good b2 was kept: the next step runs normally.
        fmu.doStep(0.4, 0.2)
        assert math.isfinite(fmu.getReal([refs["control"]])[0])
    finally:
        fmu.terminate()
        fmu.freeInstance()


def test_bad_parameter_fails_initialization_naming_it(built_fmus, tmp_path):
    logged = LogCapture()
    path = built_fmus["PolePlacementController"]
    description = read_model_description(str(path))
    unzipped = extract(str(path), unzipdir=str(tmp_path / "bad"))
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzipped,
                    modelIdentifier=description.coSimulation.modelIdentifier,
                    instanceName="bad")
    fmu.instantiate(callbacks=logged.callbacks, loggingOn=True)
    refs = {v.name: v.valueReference for v in description.modelVariables}
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmi_status(fmu.setReal, [refs["pole_2"]], [1.5])  # rejected here or at initialization
        assert fmi_status(fmu.exitInitializationMode) == ERROR
        assert _do_step_status(fmu, 0.0, 0.2) == ERROR
        assert any("pole_2 = 1.5" in text for _, text in logged.messages), logged.messages
    finally:
        fmu.terminate()
        fmu.freeInstance()


def _loop(controller_fmu):
    """Mission -> controller -> reduced plant, the plant's true state as a perfect estimate
    and the true parameters as constant inputs. Only ``controller_fmu`` varies."""
    truth = {"b1": 0.002, "a1": 0.9, "a2": -0.2, "b2": 0.02, "c": -0.5}
    return Scenario(
        name="controller-swap", description="", source="test",
        experiment=Experiment(stop_time=40.0),
        components={
            "mission": Component("mission", "MissionSchedule",
                                 {"schedule": "0 5 0 0; 2 6 0 0; 22 4 0 0"}),
            "controller": Component("controller", controller_fmu,
                                    {"channel": "depth", **truth}),
            "plant": Component("plant", "SeaSquirtPlant",
                               {"dynamics": "reduced", "initial_depth": 5.0}),
        },
        connections=(
            Connection("mission.depth_command", "controller.reference"),
            Connection("mission.depth_command", "controller.desired"),
            Connection("mission.depth_command", "controller.desired_next"),
            Connection("plant.depth", "controller.state_estimate"),
            Connection("plant.depth_rate", "controller.rate_estimate"),
            Connection("plant.depth_measured", "controller.measurement"),
            Connection("controller.control", "plant.thrust_vertical"),
        ),
        order=("mission", "controller", "plant"), record=None)


def test_one_loop_differs_only_in_the_controller_fmu(built_fmus):
    depths = {}
    for name in CONTROLLERS[:3]:
        result = fly(_loop(name))
        depths[name] = result["plant.depth"]
        assert not np.any(result["controller.robust_active"])
        assert np.all(np.abs(result["controller.control"]) <= 5.0)
        time = result.time
        # Settled on each command: 6 ft by t = 20 s, 4 ft by t = 40 s (5 % of the 1-2 ft steps).
        assert abs(depths[name][np.searchsorted(time, 20.0) - 1] - 6.0) < 0.05, name
        assert abs(depths[name][-1] - 4.0) < 0.1, name
    # Different laws really ran: the trajectories differ.
    assert not np.allclose(depths["PolePlacementController"], depths["LQGController"])



def _adaptive_loop(controller_fmu):
    """The adaptive depth loop of docs/design.md: mission, estimator (the thesis's poor initial
    estimates), controller, reduced plant with 0.02 ft depth noise. Only the controller varies."""
    connections = tuple(Connection(f"estimator.{name}", f"controller.{name}")
                        for name in ESTIMATOR_TO_CONTROLLER) + (
        Connection("mission.depth_command", "estimator.command"),
        Connection("plant.depth_measured", "estimator.measurement"),
        Connection("plant.thrust_vertical_held", "estimator.control"),
        Connection("plant.depth_measured", "controller.measurement"),
        Connection("controller.control", "plant.thrust_vertical"))
    return Scenario(
        name="adaptive-swap", description="", source="test",
        experiment=Experiment(stop_time=100.0, seed=3),
        components={
            "mission": Component("mission", "MissionSchedule",
                                 {"schedule": "0 5 0 0; 20 6 0 0; 60 4 0 0"}),
            "estimator": Component("estimator", "SeaSquirtEstimator", {"channel": "depth"}),
            "controller": Component("controller", controller_fmu, {"channel": "depth"}),
            "plant": Component("plant", "SeaSquirtPlant",
                               {"dynamics": "reduced", "initial_depth": 5.0,
                                "depth_noise_std": 0.02}),
        },
        connections=connections, order=("mission", "estimator", "controller", "plant"),
        record=None)


@pytest.mark.parametrize("model_name", CONTROLLERS[:3])
def test_adaptive_loop_with_the_estimator_swaps_only_the_controller(built_fmus, model_name):
    result = fly(_adaptive_loop(model_name))
    time, depth = result.time, result["plant.depth"]
    control = result["controller.control"]
    # The law's 5 lbf plus the estimated forward set-point error the command
    # inverts (common/thrust_map.py); this plant has no dead band, the
    # estimator's map is learned from its data (e_f 0.6-0.8 lbf after 100 s here:
    # a hold past the forward edge tells c and e_f apart only slowly).
    limit = 5.0 + np.maximum(result["estimator.forward_setpoint_error"], 0.0)
    assert np.all(np.isfinite(control)) and np.all(np.abs(control) <= limit + 1e-12)
    for end, command in ((60.0, 6.0), (100.0, 4.0)):
        settled = (time > end - 10.0) & (time < end)
        # Within 0.1 ft (the estimator's excitation, if any, is +-1 ft and would show).
        assert np.max(np.abs(depth[settled] - command)) < 0.1, (model_name, end)
