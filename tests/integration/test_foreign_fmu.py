"""A foreign FMU in a built-in scenario: the master says what it does not fit, and where.

The PD depth controllers of tests/own_fmus.py (pythonfmu, stock builder) stand in
for a user's FMU: it declares only the inputs its law reads and no ``channel``,
and flies ``autonomous`` from a scenario file beside it that drops the inherited
``channel`` with ``unset``.
"""

import json
import shutil

import pytest
from fmpy import read_model_description

from seasquirt.campaign.report import run_metrics
from seasquirt.cli import main
from seasquirt.master import Master, SimulationError
from seasquirt.run import run_scenario
from seasquirt.scenario import ScenarioError, builtin_scenarios, load_scenario
from seasquirt_fmus.common.ports import ESTIMATOR_TO_CONTROLLER
from tests.own_fmus import NAN_AFTER
from tests.support import T, fly_output

pytestmark = pytest.mark.integration

SWAP = """\
name = "{name}"
extends = "autonomous"
[components.controller_depth]
fmu = "{fmu}"
unset = ["channel"]
"""


def _beside(tmp_path, fmu, name="swap", extra=""):
    """A scenario file flying ``fmu`` as controller_depth, both in ``tmp_path``."""
    shutil.copy(fmu, tmp_path / fmu.name)
    path = tmp_path / f"{name}.toml"
    path.write_text(SWAP.format(name=name, fmu=fmu.name) + extra)
    return path


def _unfed(fmu, built_fmus):
    """Independently of the master: estimator outputs of the contract the FMU lacks as inputs."""
    estimator = {v.name for v in read_model_description(
        str(built_fmus["SeaSquirtEstimator"])).modelVariables if v.causality == "output"}
    inputs = {v.name for v in read_model_description(str(fmu)).modelVariables
              if v.causality == "input"}
    return [n for n in ESTIMATOR_TO_CONTROLLER if n in estimator and n not in inputs]


def test_an_inherited_parameter_the_fmu_lacks_names_its_base_and_the_unset(tmp_path,
                                                                          built_fmus):
    # MissionSchedule has no `channel`; autonomous sets one for controller_depth.
    path = tmp_path / "swap.toml"
    path.write_text('extends = "autonomous"\n[components.controller_depth]\n'
                    'fmu = "MissionSchedule"\n')
    with pytest.raises(ScenarioError) as error:
        Master(load_scenario(str(path)))
    assert str(error.value) == (
        f"{path}: component 'controller_depth' (MissionSchedule.fmu) has no parameter "
        "'channel'; its parameters and inputs: sample_time, schedule, schedule[i,j], "
        "schedule_rows; 'channel' is inherited "
        f"from {builtin_scenarios()['autonomous']}: drop it with unset = [\"channel\"] in "
        "[components.controller_depth]")
    assert main(["run", str(path), "--out", str(tmp_path), "--quiet"]) == 2


@pytest.mark.parametrize("name", sorted(builtin_scenarios()))
def test_no_built_in_scenario_leaves_a_contract_input_unfed(name, built_fmus):
    with Master(load_scenario(name), strict=True) as master:
        assert master.warnings == []


def test_the_pd_flies_autonomous_and_the_inputs_it_lacks_are_a_warning(tmp_path, capsys,
                                                                       own_fmus, built_fmus):
    fmu = own_fmus.python_pd()
    unfed = _unfed(fmu, built_fmus)
    assert "b1" in unfed and "state_estimate" not in unfed and len(unfed) >= 9
    expected = [
        f"controller_depth ({fmu.name}) has no input for {len(unfed)} of the contract inputs "
        f"estimator_depth.* feeds: {', '.join(unfed)}; its law does not see them",
        # autonomous's explicit connection to the input the PD does not declare
        f"controller_depth ({fmu.name}) has no input for the connection plant.depth_measured "
        f"-> controller_depth.measurement of {builtin_scenarios()['autonomous']}; it is left "
        "out and its law does not see it"]
    path = _beside(tmp_path, fmu)
    assert main(["run", str(path), "--out", str(tmp_path), "--quiet", "--no-plot",
                 "--stop-time", "30"]) == 0
    error_lines = capsys.readouterr().err.splitlines()
    assert [f"seasquirt: warning: {text}" for text in expected] == error_lines[-2:]
    summary = json.loads((tmp_path / "swap.json").read_text())
    assert summary["warnings"] == expected and summary["error"] is None
    assert summary["fmus"]["controller_depth"]["fmu"] == str((tmp_path / fmu.name).resolve())
    log = (tmp_path / "swap.log").read_text().splitlines()
    assert all(f"[WARNING] controller_depth: {text}" in log for text in expected)
    # --strict: the same findings are an error before the first step; nothing is written.
    strict_out = tmp_path / "strict"
    assert main(["run", str(path), "--out", str(strict_out), "--quiet", "--strict"]) == 2
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert error == (f"seasquirt: error: {path}: {'; '.join(expected)} (strict: every input a "
                     "connection feeds must be an input of its FMU)")
    assert not strict_out.exists()


def test_a_controller_without_state_estimate_is_warned_about(tmp_path, own_fmus, built_fmus):
    fmu = own_fmus.python_pd("no_state_estimate")
    output = fly_output(_beside(tmp_path, fmu), stop_time=2.0)  # warned, and flown
    warning = output.summary["warnings"][0]
    assert "state_estimate" in _unfed(fmu, built_fmus)
    assert warning.startswith(f"controller_depth ({fmu.name}) has no input for ")
    assert "feeds: state_estimate, " in warning and warning.endswith("its law does not see them")


def test_a_validation_error_is_one_line_per_problem_and_exit_2(tmp_path, capsys, own_fmus):
    fmu = own_fmus.python_pd("continuous_boolean")
    path = _beside(tmp_path, fmu)
    assert main(["run", str(path), "--out", str(tmp_path), "--quiet"]) == 2
    error = capsys.readouterr().err
    assert "Traceback" not in error
    lines = error.strip().splitlines()
    assert lines[-2].startswith(f"seasquirt: error: {(tmp_path / fmu.name).resolve()}: its "
                                "modelDescription.xml is not valid FMI (1 problem(s)")
    assert lines[-1].strip().startswith(f"{fmu.name}: variable safety_net_active (line ")
    assert "Boolean variables cannot be continuous" in lines[-1]
    assert "variability=Fmi2Variability.discrete" in lines[-1]


@pytest.mark.parametrize("mode, failing_time", [("gauss-seidel", NAN_AFTER),
                                                ("jacobi", NAN_AFTER + T)])
def test_a_nan_names_the_connection_that_carried_it_and_is_counted(tmp_path, own_fmus,
                                                                   mode, failing_time):
    fmu = own_fmus.python_pd("nan_control")
    scenario = load_scenario(str(_beside(tmp_path, fmu))).with_experiment(stop_time=10.0,
                                                                          mode=mode)
    output = run_scenario(scenario, plot=False)
    failure = output.failure
    assert isinstance(failure, SimulationError) and failure.instance == "plant"
    carried = (f"controller_depth.control -> plant.thrust_vertical carried nan at "
               f"t = {failing_time:g} s")
    assert failure.carried == (carried,)
    assert str(failure).startswith(f"{carried}; plant (SeaSquirtPlant.fmu): fmi2SetReal at "
                                   f"t = {failing_time:g} s returned ERROR")
    assert failure.brief.startswith(f"{carried}; plant (SeaSquirtPlant.fmu)")
    # The one NaN, controller_depth.control of the step at 5 s: in Gauss-Seidel order the
    # plant refuses it in that same step, whose row is never recorded; in Jacobi order
    # the step's row holds it and the plant refuses it one step later.
    assert output.summary["metrics"]["non_finite_values"] == 1
    assert failure.unrecorded_non_finite == (1 if mode == "gauss-seidel" else 0)
    # what a campaign's table takes from the summary
    assert run_metrics(output.summary)["non_finite_values"] == 1
    assert output.summary["steps_completed"] == round(failing_time / T)


def test_a_completed_run_with_non_finite_outputs_warns(tmp_path, capsys, own_fmus):
    # The NaN control feeds nothing here (the plant's vertical thrust comes from the
    # heading controller's differential), so the run completes with it recorded.
    extra = ('[[connections]]\nfrom = "controller_heading.control"\n'
             'to = "plant.thrust_vertical"\n')
    path = _beside(tmp_path, own_fmus.python_pd("nan_control"), extra=extra)
    assert main(["run", str(path), "--out", str(tmp_path), "--quiet", "--no-plot",
                 "--stop-time", "8"]) == 0
    nan_steps = round((8.0 - NAN_AFTER) / T)  # the rows from 5 s on
    expected = (f"controller_depth.control: {nan_steps} non-finite recorded value(s), the "
                f"first (nan) at t = {NAN_AFTER:g} s")
    assert f"seasquirt: warning: {expected}" in capsys.readouterr().err.splitlines()
    summary = json.loads((tmp_path / "swap.json").read_text())
    assert expected in summary["warnings"]
    assert summary["metrics"]["non_finite_values"] == nan_steps


@pytest.mark.parametrize("form", ["python", "c"])
def test_the_pd_in_either_form_flies_the_whole_mission_through_seasquirt_run(tmp_path, form,
                                                                            own_fmus):
    from seasquirt.metrics import spec_compliance
    from seasquirt.results import read_csv

    fmu = own_fmus.python_pd() if form == "python" else own_fmus.c_pd()
    assert main(["run", str(_beside(tmp_path, fmu)), "--out", str(tmp_path), "--quiet",
                 "--no-plot"]) == 0
    result = read_csv(tmp_path / "swap.csv")
    late = spec_compliance(result.time, result["plant.depth"], result["mission.depth_command"])
    # examples/own-controller/README.md: the four depth steps after 200 s meet the spec
    assert late.met == [True] * 4


def test_a_file_that_is_no_fmu_is_named_and_exit_2(tmp_path, capsys, built_fmus):
    (tmp_path / "Mine.fmu").write_bytes(b"a text file, not a zip archive")
    path = tmp_path / "swap.toml"
    path.write_text(SWAP.format(name="swap", fmu="Mine.fmu"))
    assert main(["run", str(path), "--out", str(tmp_path), "--quiet"]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        f"seasquirt: error: {(tmp_path / 'Mine.fmu').resolve()}: not an FMU (an FMU is a zip "
        "archive with a modelDescription.xml)")
