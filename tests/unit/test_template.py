"""``seasquirt new controller``: the generated controller against the port contract, its PD
against the formula, its input checks, and the generator's refusals."""

import ast
import importlib.util
import itertools
import math
import tomllib

import numpy as np
import pytest
from pythonfmu.enums import Fmi2Causality, Fmi2Variability

from seasquirt.cli import main
from seasquirt.template import (CHANNEL_UNITS, CHANNELS, GAINS, LAW_READS, LINE_LIMIT,
                                TemplateError, render_controller, render_scenario,
                                write_controller)
from seasquirt_fmus.common.angles import wrap_deg
from seasquirt_fmus.common.ports import CONTROLLER_INPUTS, CONTROLLER_OUTPUTS
from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, HEADING_NOMINAL
from seasquirt_fmus.common.thrust_map import delivered_thrust, thrust_command
from seasquirt_fmus.controller.mixing import mix_heading

SAMPLE_TIME = 0.2  # [s] T


def _load(tmp_path, name, channel):
    """The generated module, imported from its file, and an instance of its controller."""
    (path,) = [p for p in write_controller(name, directory=tmp_path, channel=channel)
               if p.suffix == ".py"]
    spec = importlib.util.spec_from_file_location(f"generated_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module, getattr(module, name)(instance_name="under_test")


def _by_name(slave):
    return {variable.name: variable for variable in slave.vars.values()}


def _set(slave, **values):
    variables = _by_name(slave)
    for name, value in values.items():
        slave.set_real([variables[name].value_reference], [value])


@pytest.mark.parametrize("channel", CHANNELS)
def test_declares_exactly_the_contract_ports_with_their_types_and_units(tmp_path, channel):
    _, slave = _load(tmp_path, f"Pd{channel.title()}", channel)
    variables = list(slave.vars.values())
    inputs = [v for v in variables if v.causality == Fmi2Causality.input]
    outputs = [v for v in variables if v.causality == Fmi2Causality.output]
    assert [v.name for v in inputs] == [p.name for p in CONTROLLER_INPUTS]
    assert [v.name for v in outputs] == [p.name for p in CONTROLLER_OUTPUTS]
    xml = slave.to_xml()
    declared = {node.get("name"): node for node in xml.find("ModelVariables")}
    for port in CONTROLLER_INPUTS + CONTROLLER_OUTPUTS:
        node = declared[port.name]
        (kind,) = list(node)
        assert kind.tag == port.type, port.name
        assert (kind.get("unit") or "") == port.unit, port.name
        # discrete, as the built-in controllers: a continuous Boolean makes fmpy refuse the FMU
        assert node.get("variability") == "discrete", port.name
        assert port.description in node.get("description"), port.name
    units = {unit.get("name") for unit in xml.find("UnitDefinitions")}
    assert units == {p.unit for p in CONTROLLER_INPUTS + CONTROLLER_OUTPUTS if p.unit} | {"s"}
    assert not any(v.name == "channel" for v in variables)  # the scenario unsets it
    parameters = [v for v in variables if v.causality == Fmi2Causality.parameter]
    assert all(v.variability == Fmi2Variability.fixed for v in parameters)


@pytest.mark.parametrize("channel", CHANNELS)
def test_every_input_is_commented_with_its_unit_and_whether_the_law_reads_it(channel):
    source = render_controller("Documented", channel).splitlines()
    column = CHANNELS.index(channel)
    for port in CONTROLLER_INPUTS:
        (comment,) = [line.strip() for line in source if line.strip().startswith(
            f"# {port.name} [")]
        unit = port.unit or ("Boolean" if port.type == "Boolean"
                             else CHANNEL_UNITS[port.name][column])
        assert comment.startswith(f"# {port.name} [{unit}"), comment
        reads = "read by the law" in comment and "not read" not in comment
        assert reads == (port.name in LAW_READS[channel]), comment


@pytest.mark.parametrize("channel", CHANNELS)
def test_the_law_reads_what_the_comments_say(channel):
    """LAW_READS (which the comments follow) is what law() and command_thrusters() read."""
    tree = ast.parse(render_controller("Reads", channel))
    (cls,) = [node for node in tree.body if isinstance(node, ast.ClassDef)]
    methods = [node for node in cls.body if isinstance(node, ast.FunctionDef)
               and node.name in ("law", "command_thrusters")]
    read = {node.attr for method in methods for node in ast.walk(method)
            if isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Load)
            and isinstance(node.value, ast.Name) and node.value.id == "self"}
    contract = {p.name for p in CONTROLLER_INPUTS}
    assert read & contract == LAW_READS[channel]


def test_generated_files_compile_and_keep_the_line_limit():
    for channel in CHANNELS:
        source = render_controller("Lines", channel)
        compile(source, "Lines.py", "exec")
        for text in (source, render_scenario("Lines", channel)):
            assert max(len(line) for line in text.splitlines()) <= LINE_LIMIT


def test_depth_law_is_the_pd_through_the_thrust_map(tmp_path):
    _, slave = _load(tmp_path, "DepthLaw", "depth")
    slave.exit_initialization_mode()
    cases = [  # desired, state, desired_rate, rate, c, e_f, e_r [ft, ft/s, lbf]
        (6.0, 5.9, 0.1, 0.05, -0.5, 1.8, 0.0),   # 0.8 + 0.6 + 0.5 = 1.9 lbf, commanded 3.7
        (6.0, 5.0, 0.0, 0.0, 0.0, 1.8, 0.0),     # 8 lbf clipped to 5, commanded 6.8
        (5.0, 5.2, 0.0, 0.1, 0.25, 0.0, 0.3),    # -1.6 - 1.2 - 0.25 = -3.05, commanded -3.35
    ]
    for step, (desired, state, desired_rate, rate, c, forward, reverse) in enumerate(cases):
        _set(slave, desired=desired, state_estimate=state, desired_rate=desired_rate,
             rate_estimate=rate, c=c, forward_setpoint_error=forward,
             reverse_setpoint_error=reverse)
        assert slave.do_step(step * SAMPLE_TIME, SAMPLE_TIME)
        thrust = 8.0 * (desired - state) + 12.0 * (desired_rate - rate) - c
        thrust = max(-5.0, min(5.0, thrust))
        assert slave.control == pytest.approx(thrust_command(thrust, forward, reverse), abs=1e-12)
        assert delivered_thrust(slave.control, forward, reverse) == pytest.approx(thrust)
        assert (slave.thrust_port, slave.thrust_starboard, slave.robust_active) == (0, 0, False)
    assert slave.control == pytest.approx(-3.35)


def test_heading_law_wraps_the_error_and_mixes_around_the_speed(tmp_path):
    _, slave = _load(tmp_path, "HeadingLaw", "heading")
    slave.exit_initialization_mode()
    cases = [  # desired, state, desired_rate, rate, c, speed [deg, deg/s, lbf]
        (170.0, -170.0, 0.0, 0.0, 0.0, 1.68),   # the short way: -20 deg, not +340
        (45.0, 40.0, 2.0, 1.0, 0.3, 1.68),
        (90.0, 0.0, 0.0, 0.0, 0.0, 4.0),        # saturated: the speed offset yields
    ]
    for step, (desired, state, desired_rate, rate, c, speed) in enumerate(cases):
        _set(slave, desired=desired, state_estimate=state, desired_rate=desired_rate,
             rate_estimate=rate, c=c, speed=speed)
        assert slave.do_step(step * SAMPLE_TIME, SAMPLE_TIME)
        kp, _, kd, _ = GAINS["heading"]
        differential = kp * wrap_deg(desired - state) + kd * (desired_rate - rate) - c
        differential = max(-5.0, min(5.0, differential))
        expected = mix_heading(differential, speed, 5.0)
        assert (slave.control, slave.thrust_port, slave.thrust_starboard) == \
            pytest.approx(expected, abs=1e-12)
    assert slave.thrust_port == pytest.approx(5.0) and slave.thrust_starboard == \
        pytest.approx(0.0)


def _closed_loop_poles(model, kp, kd):
    """Eigenvalues of A - B K for eq. 3.2.4's linear part with the PD's gains."""
    a = np.array([[1.0, SAMPLE_TIME], [0.0, model.a1]])
    b = np.array([[model.b1], [model.b2]])
    return np.sort_complex(np.linalg.eigvals(a - b @ np.array([[kp, kd]])))


def test_heading_gains_place_the_poles_where_the_depth_gains_do():
    depth_kp, _, depth_kd, _ = GAINS["depth"]
    heading_kp, _, heading_kd, _ = GAINS["heading"]
    depth = _closed_loop_poles(DEPTH_IDENTIFIED, depth_kp, depth_kd)
    heading = _closed_loop_poles(HEADING_NOMINAL, heading_kp, heading_kd)
    # the docstrings' 0.822 +- 0.044j
    assert depth == pytest.approx([0.822 - 0.0438j, 0.822 + 0.0438j], abs=1e-3)
    assert heading == pytest.approx(depth, abs=2e-3)  # the rounded gains move them this little


def test_copied_thrust_map_agrees_with_seasquirts(tmp_path):
    module, _ = _load(tmp_path, "MapCopy", "depth")
    grid = (-6.0, -1.0, -0.2, 0.0, 0.3, 1.0, 2.05, 6.0)
    errors = (-0.5, 0.0, 0.3, 1.8)
    for value, forward, reverse in itertools.product(grid, errors, errors):
        assert module.thrust_command(value, forward, reverse) == \
            thrust_command(value, forward, reverse)
        assert module.delivered_thrust(value, forward, reverse) == \
            delivered_thrust(value, forward, reverse)


def test_a_non_finite_input_is_refused_by_name_and_the_step_discarded(tmp_path):
    _, slave = _load(tmp_path, "Guarded", "depth")
    slave.exit_initialization_mode()
    _set(slave, state_estimate=5.0)
    _set(slave, state_estimate=math.nan)
    assert slave.state_estimate == 5.0  # the last good value is kept
    assert not slave.do_step(0.0, SAMPLE_TIME)
    messages = [m.msg for m in slave.log_queue]
    assert any("input state_estimate = nan is not finite; keeping 5.0" in m for m in messages)
    assert any("step at t = 0.0 discarded" in m for m in messages)
    assert slave.do_step(SAMPLE_TIME, SAMPLE_TIME)  # the next good step goes on


def test_a_bad_parameter_fails_every_step(tmp_path):
    _, slave = _load(tmp_path, "BadLimit", "depth")
    _set(slave, thrust_limit=-1.0)
    slave.exit_initialization_mode()
    assert not slave.do_step(0.0, SAMPLE_TIME)
    assert not slave.do_step(SAMPLE_TIME, SAMPLE_TIME)
    assert any("parameter thrust_limit = -1.0 must be finite and > 0" in m.msg
               for m in slave.log_queue)


def test_acts_once_per_sample_instant(tmp_path):
    """With a communication step T / 4 the law acts at the instants k T only."""
    _, slave = _load(tmp_path, "Sampled", "depth")
    slave.exit_initialization_mode()
    controls = []
    for step in range(8):
        _set(slave, state_estimate=5.0, desired=5.0 + 0.1 * step)
        assert slave.do_step(step * SAMPLE_TIME / 4, SAMPLE_TIME / 4)
        controls.append(slave.control)
    assert controls[0] == controls[3] and controls[4] == controls[7] != controls[0]
    assert controls[4] == pytest.approx(8.0 * 0.4)  # desired 5.4 at t = T


def test_scenario_flies_the_controller_in_place_of_the_channels(tmp_path):
    write_controller("Flown", directory=tmp_path, channel="heading")
    scenario = tomllib.loads((tmp_path / "Flown.toml").read_text())
    assert scenario["extends"] == "autonomous"
    assert scenario["components"] == {"controller_heading": {"fmu": "Flown.fmu",
                                                             "unset": ["channel"]}}


def test_refuses_to_overwrite_and_writes_nothing(tmp_path):
    (tmp_path / "Taken.toml").write_text("mine\n")
    with pytest.raises(TemplateError, match=r"Taken\.toml exists already; not overwritten"):
        write_controller("Taken", directory=tmp_path)
    assert not (tmp_path / "Taken.py").exists()
    assert (tmp_path / "Taken.toml").read_text() == "mine\n"


@pytest.mark.parametrize("name, why", [
    ("2fast", "must be a Python identifier"), ("my-pd", "must be a Python identifier"),
    ("class", "must be a Python identifier"), ("Pd\u00e9", "must be a Python identifier"),
    ("", "must be a Python identifier"),
    ("json", "is taken"),  # pythonfmu's builder would import the standard library's
    ("Real", "is taken"), ("thrust_command", "is taken"),  # names the generated file uses
])
def test_bad_names_get_one_line(tmp_path, name, why):
    with pytest.raises(TemplateError, match=why) as raised:
        write_controller(name, directory=tmp_path)
    assert "\n" not in str(raised.value)
    assert list(tmp_path.iterdir()) == []


def test_cli_writes_and_prints_the_commands(tmp_path, capsys):
    assert main(["new", "controller", "CliPd", "--dir", str(tmp_path / "new")]) == 0
    printed = capsys.readouterr().out
    for command in ("pythonfmu build -f CliPd.py", "seasquirt check CliPd.fmu --channel depth",
                    "seasquirt run CliPd.toml",
                    "seasquirt grade CliPd.fmu --channel depth --runs 60"):
        assert command in printed
    assert sorted(p.name for p in (tmp_path / "new").iterdir()) == ["CliPd.py", "CliPd.toml"]
    assert main(["new", "controller", "CliPd", "--dir", str(tmp_path / "new")]) == 2
    error = capsys.readouterr().err
    assert error.startswith("seasquirt: error: ") and error.count("\n") == 1
    assert "CliPd.py" in error
