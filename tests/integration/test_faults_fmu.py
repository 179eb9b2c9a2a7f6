"""SignalFaultInjector through fmpy: clean description, each mode's exact law, timing, state."""

import math

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from seasquirt.scenario import Component, Connection, Experiment, Scenario
from tests.support import T, fly_master

pytestmark = pytest.mark.integration

# Mission rows: the signal is the depth command, 1 ft then 2 ft from 1 s on.
SCHEDULE = "0 1 0 0; 1 2 0 0; 2 3 0 0"


def _run(built_fmus, parameters, stop=3.0, h=T):
    scenario = Scenario(
        "faults", "", Experiment(stop_time=stop, communication_step=h),
        {"mission": Component("mission", str(built_fmus["MissionSchedule"]),
                              {"schedule": SCHEDULE}),
         "faults": Component("faults", str(built_fmus["SignalFaultInjector"]), parameters)},
        (Connection("mission.depth_command", "faults.signal_in"),), ("mission", "faults"),
        None, "test")
    return fly_master(scenario)


def test_model_description_is_clean(built_fmus):
    path = str(built_fmus["SignalFaultInjector"])
    assert validate_fmu(path) == []
    description = read_model_description(path)
    assert description.coSimulation.canGetAndSetFMUstate
    assert description.coSimulation.canSerializeFMUstate
    names = {v.name: v for v in description.modelVariables}
    assert names["signal_in"].causality == "input" and names["signal_out"].causality == "output"
    assert names["start_time"].unit == "s"


@pytest.mark.parametrize("parameters, expected", [
    ({"mode": "none"}, [1] * 5 + [2] * 5 + [3] * 5),
    ({"mode": "dropout", "start_time": 0.6, "end_time": 1.4},
     [1] * 5 + [1] * 2 + [2] * 3 + [3] * 5),                       # holds 1 ft over [0.6, 1.4)
    ({"mode": "dropout", "dropout_hold": False, "dropout_value": -7.0, "start_time": 0.6,
      "end_time": 1.4}, [1] * 3 + [-7] * 4 + [2] * 3 + [3] * 5),
    ({"mode": "stuck", "start_time": 0.8, "end_time": 2.4},
     [1] * 4 + [1] * 8 + [3] * 3),                                  # frozen at x(0.8) = 1
    ({"mode": "stuck", "stuck_at_value": True, "stuck_value": 9.0, "start_time": 1.0},
     [1] * 5 + [9] * 10),
    ({"mode": "bias", "bias": 0.5, "start_time": 1.0, "end_time": 2.0},
     [1] * 5 + [2.5] * 5 + [3] * 5),
])
def test_each_mode_is_exact(built_fmus, parameters, expected):
    result, _ = _run(built_fmus, parameters)
    np.testing.assert_array_equal(result["faults.signal_out"], np.array(expected, dtype=float))
    if parameters["mode"] != "none":
        start, end = parameters.get("start_time", 0.0), parameters.get("end_time", math.inf)
        active = (result.time >= start - 1e-9) & (result.time < end - 1e-9)
        np.testing.assert_array_equal(result["faults.fault_active"], active.astype(float))


def test_noise_burst_is_seeded_zero_mean_and_sized(built_fmus):
    parameters = {"mode": "noise_burst", "noise_std": 2.0, "start_time": 0.0, "seed": 5}
    result, _ = _run(built_fmus, parameters, stop=200.0)
    command = result["mission.depth_command"]
    draws = 2.0 * np.random.default_rng(5).standard_normal(len(command))
    np.testing.assert_array_equal(result["faults.signal_out"], command + draws)
    noise = result["faults.signal_out"] - command
    assert abs(noise.mean()) < 4 * 2.0 / math.sqrt(len(noise))  # 4 standard errors
    assert np.std(noise) == pytest.approx(2.0, rel=0.1)
    again, _ = _run(built_fmus, parameters, stop=200.0)
    assert again["faults.signal_out"].tobytes() == result["faults.signal_out"].tobytes()


def test_half_step_host_sees_the_same_samples(built_fmus):
    parameters = {"mode": "noise_burst", "noise_std": 1.0, "start_time": 0.4, "end_time": 2.0}
    full, _ = _run(built_fmus, parameters)
    half, _ = _run(built_fmus, parameters, h=0.1)
    # One draw per sample T, held over both half steps.
    np.testing.assert_array_equal(half["faults.signal_out"][::2], full["faults.signal_out"])
    np.testing.assert_array_equal(half["faults.signal_out"][1::2], full["faults.signal_out"])


def test_wrap_keeps_compass_values_in_range(built_fmus):
    result, _ = _run(built_fmus, {"mode": "bias", "bias": 179.5, "wrap": True})
    out = result["faults.signal_out"]
    assert np.all((out > -180.0) & (out <= 180.0))
    assert out[-1] == pytest.approx(3 + 179.5 - 360.0)


@pytest.mark.parametrize("parameters, message", [
    ({"mode": "sticky"}, "mode = 'sticky' is not one of"),
    ({"mode": "bias", "start_time": 2.0, "end_time": 1.0}, "end_time = 1.0 must exceed"),
    ({"noise_std": -1.0}, r"noise_std = -1.0 is outside"),
    ({"bias": math.nan}, "bias = nan is not finite"),
])
def test_bad_parameters_are_named(built_fmus, parameters, message):
    """Named before the run (the master reads the FMU's items and min/max) or by the FMU."""
    from seasquirt.master import SimulationError
    from seasquirt.scenario import ScenarioError
    with pytest.raises((ScenarioError, SimulationError), match=message):
        _run(built_fmus, parameters)
