"""``seasquirt check``: a user's FMUs, the built-in ones, and each flaw's named message.

The FMUs under test are built here by tests/own_fmus.py: the PD depth
controller of examples/own-controller with the stock pythonfmu builder and in
C with the system compiler, and their flawed variants. A missing
``state_estimate`` (with no ``measurement`` either) is exit 1: the law then
never sees the depth and cannot hold one (the vehicle of that PD sinks with
the thrust pinned at its limit); the missing input itself is a warning.
"""

import time

import numpy as np
import pytest

from seasquirt.check import CheckError, check_fmu
from seasquirt.check_live import COMMANDS, TypicalInputs
from seasquirt.cli import main
from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, reduced_step
from tests.own_fmus import HANG_AFTER, NAN_AFTER

pytestmark = pytest.mark.integration


def _row(report, name):
    return next(row for row in report.rows if row.name == name)


def _cli(capsys, *arguments):
    code = main(["check", *map(str, arguments)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.mark.parametrize("form", ["python", "c"])
def test_the_users_pd_passes_with_a_warning_per_contract_input_it_does_not_read(own_fmus,
                                                                               form, capsys):
    fmu = own_fmus.python_pd() if form == "python" else own_fmus.c_pd()
    report = check_fmu(fmu)
    assert report.ok, report.problems
    assert report.live_steps == 40
    assert _row(report, "control").verdict == "ok"
    assert _row(report, "safety_net_active").fmu.startswith("Boolean input discrete")
    # eleven wired inputs it lacks (b1, a1, a2, b2, reference, the two look-aheads,
    # measurement_rate, measurement, thrust_time_constant, thrust_lagged) and `channel`
    missing = [w for w in report.warnings if w.startswith("no input")]
    assert len(missing) == 11
    assert any("'b1'" in w and "estimate of b1" in w for w in missing)
    assert any("unset = [\"channel\"]" in w for w in report.warnings)
    code, out, _ = _cli(capsys, fmu)
    assert code == 0
    assert "can fly the controller of the depth channel" in out
    assert "-> plant.thrust_vertical" in out and "PROBLEM" not in out


def test_the_c_pd_declares_the_contract_units(own_fmus):
    report = check_fmu(own_fmus.c_pd())
    assert _row(report, "c").fmu == "Real input discrete [lbf]"
    assert _row(report, "control").fmu == "Real output discrete [lbf]"


@pytest.mark.parametrize("channel", ["depth", "heading"])
def test_builtin_pole_placement_flies_both_channels_without_a_warning(built_fmus, channel):
    report = check_fmu(built_fmus["PolePlacementController"], channel=channel)
    assert report.ok and report.warnings == [], (report.problems, report.warnings)
    assert report.unconnected == ([] if channel == "heading" else ["speed"])


def test_builtin_estimator_passes_as_estimator(built_fmus):
    report = check_fmu(built_fmus["SeaSquirtEstimator"], role="estimator")
    assert report.ok, report.problems
    assert {r.name for r in report.rows if r.verdict == "ok"} >= {"measurement", "control",
                                                                 "state_estimate", "c"}


def test_the_pd_cannot_fly_heading_without_the_thruster_outputs(own_fmus):
    report = check_fmu(own_fmus.python_pd(), channel="heading")
    assert not report.ok
    assert [p.split("'")[1] for p in report.problems] == ["thrust_port", "thrust_starboard"]


@pytest.mark.parametrize("form", ["python", "c"])
def test_continuous_boolean_gets_the_fix(own_fmus, form, capsys):
    build = own_fmus.python_pd if form == "python" else own_fmus.c_pd
    fmu = build("continuous_boolean")
    report = check_fmu(fmu)
    assert _row(report, "safety_net_active").verdict == "problem"
    fix = [p for p in report.problems if "safety_net_active" in p]
    assert len(fix) == 1
    assert 'Boolean("safety_net_active", ..., variability=Fmi2Variability.discrete)' in fix[0]
    assert 'variability="discrete" in the modelDescription.xml' in fix[0]
    code, out, _ = _cli(capsys, fmu)
    assert code == 1 and " ".join(fix[0].split()) in " ".join(out.split())  # wrapped lines


def test_no_control_output_names_control_and_what_it_drives(own_fmus, capsys):
    report = check_fmu(own_fmus.python_pd("no_control"))
    assert len(report.problems) == 1
    assert report.problems[0].startswith("no output 'control'")
    assert "controller_depth.control -> plant.thrust_vertical" in report.problems[0]
    assert _cli(capsys, own_fmus.python_pd("no_control"))[0] == 1


def test_nan_output_names_control_and_the_time(own_fmus, capsys):
    report = check_fmu(own_fmus.python_pd("nan_control"))
    assert report.problems == [f"live test: output control = nan after the doStep at "
                               f"t = {NAN_AFTER:g} s"]
    # the steps before the NaN ran: t = 0, 0.2, ..., NAN_AFTER - 0.2
    assert report.live_steps == round(NAN_AFTER / 0.2)
    assert _cli(capsys, own_fmus.python_pd("nan_control"))[0] == 1


def test_missing_state_estimate_is_named_with_what_the_law_does_not_see(own_fmus, capsys):
    report = check_fmu(own_fmus.python_pd("no_state_estimate"))
    warning = [w for w in report.warnings if w.startswith("no input 'state_estimate'")]
    assert len(warning) == 1
    assert "estimator_depth.state_estimate feeds nothing" in warning[0]
    assert "filtered depth [ft] or heading [deg] at sample N" in warning[0]
    assert len(report.problems) == 1
    assert report.problems[0].startswith("declares neither state_estimate nor measurement")
    # its thrust sits at the 5 lbf limit whatever the command: the live test sees no answer
    assert any("did not change within 1 s" in w for w in report.warnings)
    assert _cli(capsys, own_fmus.python_pd("no_state_estimate"))[0] == 1


def test_a_continuous_control_output_is_warned_with_the_fix(own_fmus):
    report = check_fmu(own_fmus.python_pd("continuous_output"))
    assert report.ok, report.problems
    (warning,) = [w for w in report.warnings if w.startswith("output control is continuous")]
    assert "one sample earlier" in warning and "Fmi2Variability.discrete" in warning
    assert not any(w.startswith("output ") for w in check_fmu(own_fmus.python_pd()).warnings)


def test_reversed_sign_is_warned(own_fmus):
    report = check_fmu(own_fmus.python_pd("reversed_sign"))
    sign = [w for w in report.warnings if "check the law's signs" in w]
    assert len(sign) == 1 and "fell by" in sign[0]
    assert not [w for w in check_fmu(own_fmus.python_pd()).warnings if "signs" in w]


def test_wrong_unit_is_a_problem(own_fmus):
    report = check_fmu(own_fmus.c_pd("wrong_unit"))
    assert report.problems == ["c is in 'N'; the contract's unit is 'lbf' (declare "
                               "unit=\"lbf\" and convert in the FMU)"]


def test_a_hanging_dostep_is_ended_and_named(own_fmus, capsys):
    fmu = own_fmus.python_pd("hang")
    start = time.monotonic()
    report = check_fmu(fmu, timeout=2.0)
    assert time.monotonic() - start < 10.0
    assert report.problems == [f"live test: fmi2DoStep at t = {HANG_AFTER:g} s did not return "
                               "within 2 s (the live test was ended)"]
    assert report.live_steps == round(HANG_AFTER / 0.2)
    code, out, _ = _cli(capsys, fmu, "--timeout", 1)
    assert code == 1 and "did not return within 1 s" in out


def _fake_fmu(path, xml):
    import zipfile
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("modelDescription.xml", xml)
    return path


@pytest.mark.parametrize("case, expected", [
    ("missing", "does not exist (looked for"),
    ("text", "not an FMU (an FMU is a zip archive"),
    ("fmi3", "an FMI 3.0 FMU; seasquirt runs FMI 2.0 co-simulation FMUs"),
    ("fmi1", "an FMI 1.0 FMU"),
    ("model_exchange", "a model-exchange-only FMU"),
])
def test_bad_arguments_are_one_line_and_exit_2(tmp_path, capsys, case, expected):
    path = tmp_path / f"{case}.fmu"
    if case == "text":
        path.write_text("not a zip")
    elif case == "fmi3":
        _fake_fmu(path, '<fmiModelDescription fmiVersion="3.0" modelName="x" '
                        'instantiationToken="1"><CoSimulation modelIdentifier="x"/>'
                        '</fmiModelDescription>')
    elif case == "fmi1":
        _fake_fmu(path, '<fmiModelDescription fmiVersion="1.0" modelName="x" guid="1"/>')
    elif case == "model_exchange":
        _fake_fmu(path, '<fmiModelDescription fmiVersion="2.0" modelName="x" guid="1">'
                        '<ModelExchange modelIdentifier="x"/></fmiModelDescription>')
    code, out, err = _cli(capsys, path)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and expected in err
    with pytest.raises(CheckError):
        check_fmu(path)


def test_typical_inputs_fly_the_nominal_model_along_the_desired_trajectory():
    # The thrust the live test feeds an estimator makes eq. 2.2.2's rate equal the
    # reference model's rate at every sample, and the trajectory settles on the command.
    typical = TypicalInputs(steps=60)
    position, rate = COMMANDS["depth"][0], 0.0
    rates, desired_rates = [], []
    for n in range(1, 61):
        thrust = typical.values(n, role="estimator", channel="depth")["control"]
        position, rate = reduced_step(position, rate, thrust, DEPTH_IDENTIFIED, 0.2)
        rates.append(rate)
        desired_rates.append(typical.values(n, role="controller", channel="depth")
                             ["desired_rate"])
    np.testing.assert_allclose(rates, desired_rates, atol=1e-12)
    last = typical.values(59, role="controller", channel="depth")
    assert last["desired"] == pytest.approx(COMMANDS["depth"][1], abs=1e-3)
