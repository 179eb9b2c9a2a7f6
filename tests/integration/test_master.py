"""The master through fmpy: errors that name their cause, rows never lost, determinism."""

import json

import numpy as np
import pytest

from seasquirt.master import Master
from seasquirt.results import Recorder, read_csv
from seasquirt.run import run_scenario
from seasquirt.scenario import (Component, Connection, Experiment, Scenario, ScenarioError,
                                load_scenario)
from tests.probe import build_probe
from tests.support import fly

pytestmark = pytest.mark.integration


def _scenario(mission_fmu, probe_fmu, stop_time=3.0, probe_parameters=None, schedule=None,
              connections=None):
    return Scenario(
        name="probe-run", description="", source="test",
        experiment=Experiment(stop_time=stop_time),
        components={
            "mission": Component("mission", str(mission_fmu),
                                 {"schedule": schedule or "0 1 0 0; 1 2 0 0"}),
            "probe": Component("probe", str(probe_fmu), probe_parameters or {}),
        },
        connections=connections or (Connection("mission.depth_command", "probe.u"),),
        order=("mission", "probe"), record=None)


@pytest.fixture(scope="module")
def failing_probe(tmp_path_factory):
    return build_probe(tmp_path_factory.mktemp("failing"), gain=1.0, fail_after=1.5)


@pytest.fixture(scope="module")
def probe(tmp_path_factory):
    return build_probe(tmp_path_factory.mktemp("probe"), gain=3.0)


def test_failure_mid_run_keeps_the_finished_rows(built_fmus, failing_probe, tmp_path):
    scenario = _scenario(built_fmus["MissionSchedule"], failing_probe)
    output = run_scenario(scenario, out_dir=tmp_path, plot=False)
    assert output.error is not None
    assert "probe" in output.error and "fmi2DoStep at t = 1.6 s returned ERROR" in output.error
    assert "probe failure injected at t = 1.6" in output.error
    # Steps at t = 0.0 ... 1.4 completed (t = 1.6 > 1.5 failed): 8 rows.
    assert len(output.result.time) == 8
    written = read_csv(tmp_path / "probe-run.csv")
    np.testing.assert_array_equal(written.data, output.result.data)
    summary = json.loads((tmp_path / "probe-run.json").read_text())
    assert summary["steps_completed"] == 8 and summary["error"] == output.error


def test_out_of_range_parameter_is_refused_before_the_set(built_fmus, probe):
    # The probe's modelDescription gives offset min -100, max 100: the master says so
    # before any FMU is set, naming the parameter, the value and the range.
    scenario = _scenario(built_fmus["MissionSchedule"], probe, probe_parameters={"offset": 1e6})
    with pytest.raises(ScenarioError) as raised:
        Master(scenario)
    assert str(raised.value) == ("test: probe.offset = 1000000.0 is outside its range "
                                 "[-100, 100] ft (the FMU's min/max)")


def test_out_of_range_input_is_an_error_with_its_name(built_fmus, probe):
    scenario = _scenario(built_fmus["MissionSchedule"], probe, schedule="0 1 0 0; 1 5000 0 0")
    output = run_scenario(scenario, plot=False)
    assert "fmi2SetReal at t = 1 s returned ERROR" in output.error
    assert "input u = 5000.0 is outside [-1000.0, 1000.0]" in output.error
    assert output.result["probe.y"][-1] == 3.0  # the last good input, never 5000


def test_unknown_parameter_and_variable_are_named(built_fmus, probe):
    scenario = _scenario(built_fmus["MissionSchedule"], probe, probe_parameters={"ofset": 1.0})
    with pytest.raises(ScenarioError, match="no parameter 'ofset'; did you mean 'offset'"):
        Master(scenario)
    scenario = _scenario(built_fmus["MissionSchedule"], probe,
                         connections=(Connection("mission.depth_comand", "probe.u"),))
    with pytest.raises(ScenarioError, match="did you mean 'depth_command'"):
        Master(scenario)
    scenario = _scenario("NoSuchFmu", probe)
    with pytest.raises(ScenarioError, match="unknown FMU 'NoSuchFmu'"):
        Master(scenario)


def test_wildcard_connection_matches_names(built_fmus, probe):
    # mission outputs depth_command, heading_command, speed_command; the probe has input u:
    # no name in common, so the wildcard is an error that says so.
    scenario = _scenario(built_fmus["MissionSchedule"], probe,
                         connections=(Connection("mission.*", "probe.*"),))
    with pytest.raises(ScenarioError, match="matches no output/input pair"):
        Master(scenario)


def test_same_scenario_and_seed_are_bit_identical(built_fmus):
    scenario = load_scenario("depth-step").with_experiment(stop_time=30.0)
    scenario = scenario.__class__(**{**scenario.__dict__, "components": {
        **scenario.components,
        "plant": Component("plant", "SeaSquirtPlant",
                           {**scenario.components["plant"].parameters, "depth_noise_std": 0.1})}})
    first, second = fly(scenario), fly(scenario)
    assert np.array_equal(first.data, second.data)
    other_seed = fly(scenario, seed=2)
    assert not np.array_equal(first["plant.depth_measured"], other_seed["plant.depth_measured"])


def test_on_step_sees_every_step_and_stops_the_one_loop_between_steps(built_fmus):
    """Master.run's hook: (done, t0 + done h) after each step; False stops; `first` goes on."""
    scenario = load_scenario("depth-step").with_experiment(stop_time=10.0)
    with Master(scenario) as master:
        master.initialize()
        reference = Recorder(master)
        assert master.run(reference) == scenario.experiment.steps == 50
    seen = []

    def stop_after_twenty(done, time):
        seen.append((done, time))
        return False if done == 20 else None
    with Master(scenario) as master:
        master.initialize()
        recorder = Recorder(master)
        assert master.run(recorder, on_step=stop_after_twenty) == 20
        assert recorder.rows_done == 20
        # The same master goes on from the step it stopped at: the same loop, the same bits.
        assert master.run(recorder, first=20, on_step=lambda done, time: seen.append(
            (done, time))) == 50
        with pytest.raises(ValueError, match="first = 51"):
            master.run(recorder, first=51)
    assert [done for done, _ in seen] == list(range(1, 51))
    assert [time for _, time in seen] == [0.0 + done * 0.2 for done in range(1, 51)]
    assert recorder.result().data.tobytes() == reference.result().data.tobytes()
