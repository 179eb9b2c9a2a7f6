"""``seasquirt new controller``'s FMUs, built with pythonfmu's own builder, fly the autonomous
mission through seasquirt's master from the generated scenario file."""

import math
import subprocess
import sys

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from seasquirt.cli import main
from seasquirt.template import write_controller
from tests.fmu_harness import DISCARD, ERROR, OK, LogCapture, fmi_status
from tests.support import fly_output

pytestmark = pytest.mark.integration

STOP_TIME = 120.0  # [s] the autonomous schedule's first depth step (20 s) and heading step (50 s)
SAMPLE_TIME = 0.2  # [s] T


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """{channel: (fmu, scenario file)}: written by the generator, built by `pythonfmu build`."""
    folder = tmp_path_factory.mktemp("own-controller")
    built = {}
    for channel, name in (("depth", "TemplateDepthPd"), ("heading", "TemplateHeadingPd")):
        write_controller(name, directory=folder, channel=channel)
        # the command the generator prints, run where it says (python -m: this environment's)
        completed = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f",
                                    f"{name}.py"], cwd=folder, capture_output=True, text=True,
                                   timeout=300)
        assert completed.returncode == 0, completed.stderr[-2000:]
        built[channel] = (folder / f"{name}.fmu", folder / f"{name}.toml")
    return built


def _flown(scenario_file):
    return fly_output(scenario_file, stop_time=STOP_TIME)


def _window(time, values, start, end):
    return values[(time >= start - 1e-9) & (time < end - 1e-9)]


@pytest.mark.parametrize("channel", ["depth", "heading"])
def test_fmpy_validates_the_built_fmu_without_a_problem(generated, channel):
    fmu, _ = generated[channel]
    assert validate_fmu(str(fmu)) == []


@pytest.mark.parametrize("channel", ["depth", "heading"])
def test_seasquirt_check_passes_the_built_fmu(generated, channel, capsys):
    fmu, _ = generated[channel]
    assert main(["check", str(fmu), "--channel", channel]) == 0
    printed = capsys.readouterr().out
    assert f"can fly the controller of the {channel} channel" in printed


def test_depth_pd_follows_the_first_depth_step(generated):
    """5 -> 6 ft at 20 s: risen like the reference model, small overshoot, held near 6 ft."""
    fmu, scenario_file = generated["depth"]
    output = _flown(scenario_file)
    assert output.summary["fmus"]["controller_depth"]["fmu"] == str(fmu)
    time = np.asarray(output.result.time)
    depth = np.asarray(output.result["plant.depth"])
    assert np.all(_window(time, np.asarray(output.result["mission.depth_command"]), 20, 50) == 6)
    # 90 % of the step within 5 s: the reference model (poles 0.7, 0.8) gets there in about 3 s
    after = _window(time, depth, 20, 25)
    assert after.max() >= 5.9
    # overshoot under a fifth of the step; then held: the last 10 s before the heading step
    # within 0.15 ft of 6 (the PD has no integral action, the thrust map is still being
    # identified: 5.88 ft measured; a zero or wrong-signed thrust leaves the vehicle surfacing)
    assert _window(time, depth, 20, 50).max() < 6.2
    assert abs(_window(time, depth, 40, 50).mean() - 6.0) < 0.15
    assert abs(_window(time, depth, 60, 80).mean() - 6.0) < 0.1  # and closer once it has


def test_heading_pd_follows_the_first_heading_step(generated):
    """0 -> 45 deg at 50 s: 90 % within 5 s, overshoot under 5 deg, held within 1 deg."""
    _, scenario_file = generated["heading"]
    output = _flown(scenario_file)
    time = np.asarray(output.result.time)
    heading = np.asarray(output.result["plant.heading"])
    assert np.all(_window(time, np.asarray(output.result["mission.heading_command"]), 50, 80)
                  == 45)
    assert _window(time, heading, 50, 55).max() >= 40.5
    assert _window(time, heading, 50, 80).max() < 50.0
    assert abs(_window(time, heading, 65, 80).mean() - 45.0) < 1.0
    # the horizontal thrusters get Delta T / 2 around the mission's 1.68 lbf (eq. 6.2.3)
    port = _window(time, np.asarray(output.result["controller_heading.thrust_port"]), 60, 80)
    starboard = _window(time, np.asarray(output.result["controller_heading.thrust_starboard"]),
                        60, 80)
    assert np.allclose((port + starboard) / 2, 1.68)


def test_a_nan_input_is_named_in_the_log_and_the_step_discarded(generated, tmp_path):
    """Through FMI, as a host sees it: pythonfmu's binary reports a refused doStep as Discard."""
    fmu, _ = generated["depth"]
    description = read_model_description(str(fmu))
    variables = {v.name: v.valueReference for v in description.modelVariables}
    log = LogCapture()
    slave = FMU2Slave(guid=description.guid, unzipDirectory=extract(str(fmu), str(tmp_path)),
                      modelIdentifier=description.coSimulation.modelIdentifier,
                      instanceName="controller_depth")
    slave.instantiate(callbacks=log.callbacks, loggingOn=True)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.setReal([variables["state_estimate"], variables["desired"]], [5.0, 6.0])
    assert fmi_status(slave.doStep, 0.0, SAMPLE_TIME) == OK
    assert slave.getReal([variables["control"]]) == [pytest.approx(5.0)]  # 8 lbf, clipped
    slave.setReal([variables["rate_estimate"]], [math.inf])
    assert fmi_status(slave.doStep, SAMPLE_TIME, SAMPLE_TIME) == DISCARD
    errors = [text for level, text in log.messages if level >= ERROR]
    assert any("input rate_estimate = inf is not finite; keeping 0.0" in t for t in errors)
    assert fmi_status(slave.doStep, 2 * SAMPLE_TIME, SAMPLE_TIME) == OK
    slave.terminate()
    slave.fmi2FreeInstance(slave.component)  # the library stays loaded (tests/fmu_harness.py)
