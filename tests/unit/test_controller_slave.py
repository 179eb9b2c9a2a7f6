"""The four controller slaves in-process: ports, timing, fallback, degenerate estimates."""

from dataclasses import replace
import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pythonfmu.enums import Fmi2Causality

from seasquirt_fmus.common.ports import CONTROLLER_INPUTS, CONTROLLER_OUTPUTS
from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, HEADING_NOMINAL
from seasquirt_fmus.controller.lqg_slave import LQGController
from seasquirt_fmus.controller.pole_placement_slave import PolePlacementController
from seasquirt_fmus.controller.pole_placement import pole_placement_gains
from seasquirt_fmus.controller.robust_slave import RobustController
from seasquirt_fmus.controller.sliding_mode_slave import SlidingModeController
from tests.support import T

SLAVES = (PolePlacementController, LQGController, SlidingModeController, RobustController)
ADAPTIVE = SLAVES[:3]
COMMON_PARAMETERS = {"channel", "sample_time", "thrust_limit", "thruster_limit",
                     "robust_pole_1", "robust_pole_2", "min_b2_fraction", "robust_bias",
                     "hold_integral_time", "hold_integral_band", "hold_integral_limit",
                     "mixing_priority", "turn_reserve"}


def make(cls, channel="depth", **parameters):
    slave = cls(instance_name=f"{cls.__name__}_{channel}")
    slave.channel = channel
    for name, value in parameters.items():
        setattr(slave, name, value)
    slave.initialize()
    return slave


def set_estimates(slave, params, state=0.0, rate=0.0):
    slave.b1, slave.a1, slave.a2, slave.b2, slave.c = params.as_tuple()
    slave.state_estimate, slave.rate_estimate = state, rate
    slave.measurement = state


def ports(cls, causality):
    slave = cls(instance_name="ports")
    return [(v.name, type(v).__name__, v.variability, v.description)
            for v in slave.vars.values() if v.causality == causality]


def test_identical_ports_on_all_four():
    inputs = ports(PolePlacementController, Fmi2Causality.input)
    outputs = ports(PolePlacementController, Fmi2Causality.output)
    assert [p[0] for p in inputs] == [p.name for p in CONTROLLER_INPUTS]
    assert [p[0] for p in outputs] == [p.name for p in CONTROLLER_OUTPUTS]
    for cls in SLAVES[1:]:
        assert ports(cls, Fmi2Causality.input) == inputs
        assert ports(cls, Fmi2Causality.output) == outputs
        names = {p[0] for p in ports(cls, Fmi2Causality.parameter)}
        assert COMMON_PARAMETERS <= names


def test_law_parameters_and_defaults():
    expected = {
        PolePlacementController: {"pole_1": 0.7, "pole_2": 0.8, "feedforward": True},
        LQGController: {"q1": 4.0, "q2": 1.0, "r": 0.15, "feedforward": True},
        SlidingModeController: {"lambda_slope": 1.0, "mu": 0.9, "eta": 0.1, "phi": 0.5,
                                "include_b1": False},
        RobustController: {"feedback": "measurement", "position_gain": -1.0,
                           "rate_gain": -1.0},
    }
    common = {"channel": "depth", "sample_time": 0.2, "thrust_limit": 5.0,
              "thruster_limit": 5.0, "robust_pole_1": 0.85, "robust_pole_2": 0.9,
              "min_b2_fraction": 0.1, "robust_bias": True, "hold_integral_time": 10.0,
              "hold_integral_band": 0.01, "hold_integral_limit": 0.2,
              "mixing_priority": "heading", "turn_reserve": 1.0}
    for cls, own in expected.items():
        slave = cls(instance_name="defaults")
        names = {p[0] for p in ports(cls, Fmi2Causality.parameter)}
        assert names == COMMON_PARAMETERS | set(own)
        for name, value in {**common, **own}.items():
            assert getattr(slave, name) == value, (cls.__name__, name)


@pytest.mark.parametrize("cls", ADAPTIVE)
def test_acts_only_at_sample_instants_and_holds_between(cls):
    """Communication step T/4: the output changes only when a multiple of T is in [t, t+h)."""
    slave = make(cls)
    set_estimates(slave, DEPTH_IDENTIFIED)
    slave.reference = slave.desired = slave.desired_next = 0.3
    controls = []
    for n in range(12):
        t = n * T / 4
        slave.state_estimate = slave.measurement = 0.01 * n  # changes every host step
        slave.step(t, T / 4)
        controls.append(slave.control)
    for n in range(12):
        if n % 4:
            assert controls[n] == controls[n - 1]
    assert len({controls[0], controls[4], controls[8]}) == 3
    assert slave.last_sample_index == 2


def test_sample_instant_detection_tolerates_float_time():
    slave = make(PolePlacementController)
    set_estimates(slave, DEPTH_IDENTIFIED)
    slave.reference = 1.0
    slave.step(0.1 + 0.1 + 0.1 + 0.1 - 0.0, 0.2)  # 0.4000000000000001
    assert slave.last_sample_index == 2
    slave.step(0.6 - 1e-12, 0.2)
    assert slave.last_sample_index == 3


@pytest.mark.parametrize("cls", ADAPTIVE)
@pytest.mark.parametrize("channel", ["depth", "heading"])
def test_safety_net_applies_the_robust_law_of_robust_controller(cls, channel):
    nominal = DEPTH_IDENTIFIED if channel == "depth" else HEADING_NOMINAL
    slave, robust = make(cls, channel), make(RobustController, channel)
    rng = np.random.default_rng(11)
    for n in range(40):
        active = n >= 10
        state, measurement, desired, desired_rate = rng.normal(0, [2, 2, 2, 0.5])
        for s in (slave, robust):
            set_estimates(s, nominal, state=state)
            s.measurement = measurement
            s.desired, s.desired_rate = desired, desired_rate
            s.reference, s.speed = 1.0, 2.0
            s.safety_net_active = active
            s.step(n * T, T)
        assert robust.robust_active
        assert slave.robust_active == active
        if active:
            assert slave.control == robust.control
            assert (slave.thrust_port, slave.thrust_starboard) == (
                robust.thrust_port, robust.thrust_starboard)


DEGENERATE = {
    "b2 zero": dict(b1=0.0, a1=0.5, a2=0.0, b2=0.0, c=0.0),  # the thesis's initial estimates
    "b2 tiny": dict(b1=1e-12, a1=0.9, a2=0.0, b2=1e-12, c=0.0),
    # The estimator's projection floor (b2 >= .001) with its initial b1 = 0: no information.
    "b2 at estimator floor": dict(b1=0.0, a1=0.5, a2=0.0, b2=1e-3, c=0.0),
    "b2 wrong sign": dict(b1=0.002, a1=0.9, a2=-0.2, b2=-0.02, c=-0.5),
    "uncontrollable": dict(b1=0.004, a1=2.0, a2=0.0, b2=0.02, c=0.0),  # b1(1-a1) + T b2 = 0
    "b2 nan": dict(b1=0.002, a1=0.9, a2=-0.2, b2=math.nan, c=-0.5),
    "a1 inf": dict(b1=0.002, a1=math.inf, a2=-0.2, b2=0.02, c=-0.5),
    "c nan": dict(b1=0.002, a1=0.9, a2=-0.2, b2=0.02, c=math.nan),
    "state nan": dict(b1=0.002, a1=0.9, a2=-0.2, b2=0.02, c=-0.5, state_estimate=math.nan),
    "huge c": dict(b1=0.002, a1=0.9, a2=-0.2, b2=0.02, c=1e300),
}


@pytest.mark.parametrize("case", sorted(DEGENERATE))
@pytest.mark.parametrize("cls", ADAPTIVE)
def test_degenerate_estimates_give_the_robust_law_or_a_limited_thrust(cls, case):
    slave = make(cls)
    robust = make(RobustController)
    for s in (slave, robust):
        set_estimates(s, DEPTH_IDENTIFIED, state=0.3)
        for name, value in DEGENERATE[case].items():
            setattr(s, name, value)
        s.measurement, s.desired, s.reference = 0.3, 1.0, 1.0
        s.step(0.0, T)
    assert math.isfinite(slave.control) and abs(slave.control) <= 5.0
    if case == "huge c":
        # The design is sound; the -c_hat term is just saturated.
        assert slave.control == -5.0 and not slave.robust_active
    elif case == "uncontrollable" and cls is SlidingModeController:
        # Sliding mode needs only b2 (eq. 3.2.24), not controllability of (A, B).
        assert not slave.robust_active
    else:
        assert slave.robust_active, case
        assert slave.control == robust.control
    if case in ("b2 zero", "b2 nan"):
        assert any("degenerate" in m.msg and "robust law acts" in m.msg
                   for m in slave.log_queue)


@settings(max_examples=300, deadline=None)
@given(values=st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=17,
                       max_size=17),
       flags=st.booleans(), channel=st.sampled_from(["depth", "heading"]),
       which=st.sampled_from(SLAVES))
def test_no_input_can_produce_a_non_finite_or_unlimited_output(values, flags, channel, which):
    """In-process the FMU's finite-input check is bypassed: the laws alone must hold."""
    slave = make(which, channel)
    names = [p.name for p in CONTROLLER_INPUTS if p.type == "Real"]
    for _ in range(2):  # twice, so the robust first difference is exercised
        for name, value in zip(names, values):
            setattr(slave, name, value)
        slave.safety_net_active = flags
        slave.step(slave.last_sample_index * T + T, T)
        for name in ("control", "thrust_port", "thrust_starboard"):
            assert math.isfinite(getattr(slave, name)), name
        # the law's 5 lbf plus the thrust map's set-point error, when one is accepted
        map_error = max((abs(v) for v in (slave.forward_setpoint_error,
                                          slave.reverse_setpoint_error)
                         if math.isfinite(v) and abs(v) <= 20.0), default=0.0)
        assert abs(slave.control) <= 5.0 + map_error
        assert abs(slave.thrust_port) <= 5.0 and abs(slave.thrust_starboard) <= 5.0


@pytest.mark.parametrize("cls", SLAVES)
def test_heading_wraps_170_to_minus_170_as_a_clockwise_turn(cls):
    """Section 6.2.1: from 170 deg, a -170 deg command is 20 deg clockwise: dT > 0."""
    turns = []
    for target in (-170.0, 190.0):
        slave = make(cls, "heading")
        set_estimates(slave, HEADING_NOMINAL, state=170.0)
        slave.measurement = 170.0
        slave.reference = slave.desired = slave.desired_next = target
        slave.step(0.0, T)
        turns.append(slave.control)
        assert slave.control > 0.0
        assert slave.thrust_port - slave.thrust_starboard == slave.control
    assert turns[0] == pytest.approx(turns[1], abs=1e-9)


def test_robust_first_difference_wraps_across_180():
    slave = make(RobustController, "heading")
    slave.measurement = slave.desired = 179.0
    slave.step(0.0, T)
    slave.measurement = slave.desired = -179.0
    slave.step(T, T)
    assert slave.robust.measured_rate == pytest.approx(2.0 / T)


@pytest.mark.parametrize("cls", SLAVES)
def test_heading_priority_and_depth_zero_horizontal_thrust(cls):
    heading = make(cls, "heading")
    set_estimates(heading, HEADING_NOMINAL, state=0.0)
    heading.measurement = 0.0
    heading.reference = heading.desired = heading.desired_next = 90.0  # a big turn: dT = 5
    heading.speed = 4.5  # would saturate the port thruster
    heading.step(0.0, T)
    assert heading.control > 2.0  # a real turn, so speed 4.5 must yield
    assert max(abs(heading.thrust_port), abs(heading.thrust_starboard)) == 5.0
    assert (heading.thrust_port + heading.thrust_starboard) / 2 == pytest.approx(
        5.0 - heading.control / 2)
    assert heading.thrust_port - heading.thrust_starboard == pytest.approx(heading.control)
    depth = make(cls, "depth")
    set_estimates(depth, DEPTH_IDENTIFIED)
    depth.reference = depth.desired = depth.desired_next = 2.0
    depth.speed = 3.0
    depth.step(0.0, T)
    assert depth.control > 0.0
    assert depth.thrust_port == 0.0 and depth.thrust_starboard == 0.0


@pytest.mark.parametrize("cls", SLAVES)
def test_speed_priority_keeps_the_forward_thrust_in_a_turn(cls):
    """At 3 ft/s (3.78 lbf per thruster) a full turn keeps the speed and gets what fits."""
    heading = make(cls, "heading", mixing_priority="speed")
    set_estimates(heading, HEADING_NOMINAL, state=0.0)
    heading.measurement = 0.0
    heading.reference = heading.desired = heading.desired_next = 90.0  # a big turn
    heading.speed = 3.78
    heading.step(0.0, T)
    assert (heading.thrust_port + heading.thrust_starboard) / 2 == pytest.approx(3.78)
    assert heading.control == pytest.approx(2.0 * (5.0 - 3.78))  # all that fits
    assert heading.thrust_port - heading.thrust_starboard == pytest.approx(heading.control)


@pytest.mark.parametrize("cls, name, value, message", [
    (PolePlacementController, "pole_1", math.nan, "pole_1 = nan"),
    (PolePlacementController, "pole_2", 1.0, "pole_2 = 1.0"),
    (PolePlacementController, "pole_1", -1.5, "pole_1 = -1.5"),
    (LQGController, "r", 0.0, "r = 0.0"),
    (LQGController, "q1", -1.0, "q1 = -1.0"),
    (SlidingModeController, "mu", 1.2, "mu = 1.2"),
    (SlidingModeController, "phi", -0.5, "phi = -0.5"),
    (RobustController, "thrust_limit", 0.0, "thrust_limit = 0.0"),
    (RobustController, "thruster_limit", -5.0, "thruster_limit = -5.0"),
    (RobustController, "robust_pole_1", 1.0, "robust_pole_1 = 1.0"),
    (LQGController, "sample_time", 0.0, "sample_time = 0.0"),
    (SlidingModeController, "min_b2_fraction", math.nan, "min_b2_fraction = nan"),
    (PolePlacementController, "channel", "pitch", "channel = 'pitch'"),
    (PolePlacementController, "hold_integral_time", math.nan, "hold_integral_time = nan"),
    (LQGController, "hold_integral_band", -0.01, "hold_integral_band = -0.01"),
    (RobustController, "hold_integral_limit", 0.0, "hold_integral_limit = 0.0"),
    (PolePlacementController, "mixing_priority", "turn", "mixing_priority = 'turn'"),
    (LQGController, "turn_reserve", 0.0, "turn_reserve = 0.0"),
    (SlidingModeController, "turn_reserve", 5.5, "turn_reserve = 5.5"),
])
def test_bad_parameters_raise_value_error_naming_them(cls, name, value, message):
    slave = cls(instance_name="bad")
    setattr(slave, name, value)
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        slave.check_parameters()  # what fmi2ExitInitializationMode runs first
        slave.initialize()


def test_bad_parameter_through_the_fmi_setter_fails_initialization_with_its_name():
    slave = PolePlacementController(instance_name="bad")
    slave.vars[[v.name for v in slave.vars.values()].index("pole_1")]  # exists
    slave._checked_set("pole_1", math.nan)
    slave.exit_initialization_mode()
    assert not slave.do_step(0.0, T)
    assert any("pole_1" in m.msg and "nan" in m.msg for m in slave.log_queue)


@pytest.mark.parametrize("cls", SLAVES)
def test_state_round_trip_continues_bit_identically(cls):
    def drive(slave, start, stop):
        out = []
        for n in range(start, stop):
            set_estimates(slave, DEPTH_IDENTIFIED, state=0.05 * n, rate=0.01 * n)
            slave.measurement = 0.05 * n + 0.01 * (n % 3)
            slave.reference = slave.desired = 1.0
            slave.desired_rate = 0.1
            slave.step(n * T, T)
            out.append(slave.control)
        return out

    original = make(cls)
    drive(original, 0, 5)
    state = original._get_fmu_state()
    reference = drive(original, 5, 10)
    restored = make(cls)
    restored._set_fmu_state(pickle.loads(pickle.dumps(state)))
    assert drive(restored, 5, 10) == reference


def test_host_step_longer_than_t_acts_once_per_step_with_a_true_rate():
    """h = 2T: one action per doStep; the robust first difference spans 2T."""
    slave = make(RobustController)
    for n, measurement in enumerate((0.0, 0.4, 0.8)):
        slave.measurement = measurement
        slave.step(n * 2 * T, 2 * T)
    assert slave.last_sample_index == 4
    assert slave.robust.measured_rate == pytest.approx(0.4 / (2 * T))


@pytest.mark.parametrize("cls", SLAVES)
@pytest.mark.parametrize("channel", ["depth", "heading"])
def test_every_controller_commands_the_inverse_of_the_thrust_map(cls, channel):
    """The law's thrust goes through thrust_command: a forward set-point error is added
    to a positive thrust, the reverse one subtracted from a negative thrust."""
    nominal = DEPTH_IDENTIFIED if channel == "depth" else HEADING_NOMINAL
    for offset in (+0.3, -0.3):  # position error that asks for thrust of each sign
        controls = {}
        for errors in ((0.0, 0.0), (1.8, 0.6)):
            slave = make(cls, channel=channel)
            set_estimates(slave, nominal)
            slave.c = 0.0
            slave.speed = 0.0
            slave.forward_setpoint_error, slave.reverse_setpoint_error = errors
            slave.reference = slave.desired = slave.desired_next = offset
            slave.step(0.0, T)
            controls[errors] = slave.control
        thrust = controls[(0.0, 0.0)]
        assert thrust != 0.0
        expected = thrust + 1.8 if thrust > 0 else thrust - 0.6
        if channel == "heading":
            # heading-priority mixing may clip Delta T after the inversion
            expected = max(-10.0, min(10.0, expected))
        assert controls[(1.8, 0.6)] == pytest.approx(expected, abs=1e-12), (cls.__name__, offset)


def test_fixed_gains_on_the_estimates_place_the_closed_loop_poles_of_eq_2_2_2():
    """feedback = estimate: u = kp (d_ref - d) + kd (w_ref - w) - c on the true state.

    On eq. 2.2.2's linear part (a2 = 0, c cancelled) the loop is x(N+1) = (A - B K) x
    with K = [kp, kd]; gains placed at .86 and .2 by the closed form must give those
    eigenvalues, and the controller's thrusts must reproduce (A - B K)^N x0 exactly.
    """
    model = DEPTH_IDENTIFIED
    poles = (0.86, 0.2)
    kp, kd = pole_placement_gains(model.a1, model.b1, model.b2, poles, T)
    a = np.array([[1.0, T], [0.0, model.a1]])
    b = np.array([[model.b1], [model.b2]])
    closed = a - b @ np.array([[kp, kd]])
    assert np.sort(np.linalg.eigvals(closed).real) == pytest.approx(sorted(poles), abs=1e-12)
    slave = make(RobustController, feedback="estimate", position_gain=kp, rate_gain=kd,
                 thrust_limit=1e3, robust_bias=True)
    slave.desired = slave.desired_rate = 0.0
    x = np.array([1.0, 0.0])  # [ft, ft/s]: 1 ft below the reference, at rest
    expected = x.copy()
    for n in range(40):
        set_estimates(slave, replace(model, a2=0.0, c=-0.5), state=x[0], rate=x[1])
        slave.measurement = 99.0  # ignored: the gains act on the estimates
        slave.act(n * T)
        thrust = slave.control + slave.c  # the law subtracts c; the true bias is c too
        x = a @ x + b[:, 0] * thrust
        expected = closed @ expected
        assert x == pytest.approx(expected, abs=1e-12)
    assert slave.robust_active and abs(x[0]) < 0.86 ** 40 * 2


def test_fixed_gains_need_both_or_neither():
    with pytest.raises(ValueError, match="position_gain = 8.0 and rate_gain = -1.0"):
        make(RobustController, feedback="estimate", position_gain=8.0)
    with pytest.raises(ValueError, match="rate_gain = -2.0"):
        make(RobustController, position_gain=8.0, rate_gain=-2.0)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 20.5])
def test_a_set_point_error_that_is_not_finite_or_out_of_range_maps_nothing(bad):
    """An in-process caller's bad e_f or e_r drops the whole map (both errors read 0)."""
    slave = make(PolePlacementController)
    for errors in ((bad, 0.6), (1.8, bad)):
        slave.forward_setpoint_error, slave.reverse_setpoint_error = errors
        assert slave._thrust_map() == (0.0, 0.0)
    slave.forward_setpoint_error, slave.reverse_setpoint_error = 1.8, 0.6
    assert slave._thrust_map() == (1.8, 0.6)
