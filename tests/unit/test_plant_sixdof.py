"""Six-dof vehicle physics against closed-form results from Table A2.1's coefficients."""

import math
import pickle
from dataclasses import replace

import numpy as np
import pytest

from benchmarks.bench_plant_step import (DEPTH_COUNT, FRACTION, HEADING_COUNT, MANOEUVRES as
                                         STEP_MANOEUVRES, MARGIN, REFERENCE_STEP, worst_errors)
from benchmarks.bench_plant_step import trajectory as trajectory_at
from seasquirt_fmus.plant.sixdof import (COEFFICIENT_SETS, DEFAULT_INTERNAL_STEP, TABLE_A2_1,
                                         SixDofVehicle)
from tests.support import T

NEUTRAL = replace(TABLE_A2_1, net_buoyancy=0.0)


def run(vehicle, seconds, thrust_vertical=0.0, thrust_port=0.0, thrust_starboard=0.0,
        start=0.0):
    for k in range(round(seconds / T)):
        vehicle.advance(start + k * T, T, thrust_vertical, thrust_port, thrust_starboard)
    return vehicle


def test_zero_thrust_and_positive_buoyancy_rises_at_the_w_abs_w_speed_then_floats():
    vehicle = run(SixDofVehicle(TABLE_A2_1, initial_depth=20.0), 20.0)  # B - W = 0.5 lbf
    terminal = math.sqrt(0.5 / -TABLE_A2_1.Z_ww)  # [ft/s] 0.3785
    assert vehicle.depth < 20.0 - 0.8 * terminal * 20.0
    assert vehicle.depth_rate == pytest.approx(-terminal, rel=0.02)
    run(vehicle, 80.0, start=20.0)
    # floats where the emersion model's buoyancy equals the weight:
    # B x^3 (10 - 15 x + 6 x^2) = W with x = 1 + D / hull_height
    low, high = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (low + high)
        fraction = mid ** 3 * (10.0 - 15.0 * mid + 6.0 * mid ** 2)
        low, high = (mid, high) if fraction * 80.5 < 80.0 else (low, mid)
    floating_depth = (low - 1.0) * TABLE_A2_1.hull_height  # [ft] -0.043
    assert -TABLE_A2_1.hull_height < vehicle.depth < 0.0
    assert vehicle.depth == pytest.approx(floating_depth, abs=0.03)


def test_terminal_descent_speed_under_5_lbf_is_the_w_abs_w_balance():
    # Z_w|w| w|w| + T_v + (W - B) = 0  =>  w = sqrt((T_v - (B - W)) / -Z_w|w|)
    neutral = run(SixDofVehicle(NEUTRAL, initial_depth=5.0), 30.0, thrust_vertical=5.0)
    closed_form = math.sqrt(5.0 / -NEUTRAL.Z_ww)  # [ft/s] 1.197
    assert neutral.depth_rate == pytest.approx(closed_form, rel=2e-3)
    buoyant = run(SixDofVehicle(TABLE_A2_1, initial_depth=5.0), 30.0, thrust_vertical=5.0)
    # the 0.5 lbf excess buoyancy at x_b = 0.12 ft pitches the nose up ~2 deg and the
    # vehicle glides forward a little, so the descent is 1 % slower than the balance
    assert buoyant.depth_rate == pytest.approx(math.sqrt(4.5 / 3.49), rel=0.02)
    # the thesis says "< 1 ft/s"; Table A2.1's coefficients give more than that
    assert buoyant.depth_rate > 1.0


def test_roll_and_pitch_periods_are_the_pendulum_ones_of_the_mass_matrix():
    inverse = np.linalg.inv(NEUTRAL.mass_matrix())
    stiffness = NEUTRAL.weight * NEUTRAL.z_g  # [ft lbf/rad] Z_g W - Z_b B
    for index, kwargs, row in ((9, {"initial_roll": 2.0}, 3), (10, {"initial_pitch": 2.0}, 4)):
        vehicle = SixDofVehicle(NEUTRAL, initial_depth=10.0, **kwargs)
        angles = []
        for k in range(3000):
            vehicle.advance(k * 0.01, 0.01, 0.0, 0.0, 0.0)
            angles.append(vehicle.state[index])
        ups = [i for i in range(1, len(angles)) if angles[i - 1] < 0.0 <= angles[i]]
        period = (ups[-1] - ups[0]) * 0.01 / (len(ups) - 1)
        assert period == pytest.approx(2.0 * math.pi / math.sqrt(inverse[row, row] * stiffness),
                                       rel=0.01)


def test_pitch_and_roll_return_to_level_after_a_disturbance():
    vehicle = SixDofVehicle(NEUTRAL, initial_depth=10.0, initial_roll=10.0, initial_pitch=10.0)
    run(vehicle, 60.0)
    assert abs(vehicle.roll_deg) < 0.5 and abs(vehicle.pitch_deg) < 0.5


def test_forward_thrust_pitches_the_nose_down_by_the_thrust_line_moment():
    # z_h (T_p + T_s) = Z_g W sin(theta)  (no vertical force, so no w and no Munk moment)
    expected = math.degrees(math.asin(NEUTRAL.horizontal_thruster_z * 2.0
                                      / (NEUTRAL.weight * NEUTRAL.z_g)))  # -1.43 deg
    ahead = run(SixDofVehicle(NEUTRAL, initial_depth=10.0), 60.0, 0.0, 1.0, 1.0)
    astern = run(SixDofVehicle(NEUTRAL, initial_depth=10.0), 60.0, 0.0, -1.0, -1.0)
    assert ahead.pitch_deg == pytest.approx(expected, rel=0.03)
    assert astern.pitch_deg == pytest.approx(-expected, rel=0.03)  # Section 2.1.1: astern, up
    assert ahead.surge_speed == pytest.approx(math.sqrt(2.0 / -NEUTRAL.X_uu), rel=1e-3)


def test_vertical_thrust_reverses_above_the_munk_speed():
    """Finding: M_uw u w against Z_g W gives a control reversal at u* = sqrt(Z_g W / M_uw).

    A vertical force makes a body w; the Munk moment M_uw u w pitches the hull by
    theta = M_uw u w / (Z_g W), and the depth rate w - u theta changes sign at
    u* = 2.15 ft/s for Table A2.1 (readme.md, "Speed limits of Table A2.1").
    """
    u_star = math.sqrt(NEUTRAL.z_g * NEUTRAL.weight / NEUTRAL.M_uw)
    assert u_star == pytest.approx(2.153, abs=1e-3)

    def depth_rate_gain(thrust_each):
        rates = []
        for thrust_vertical in (0.3, -0.3):
            vehicle = run(SixDofVehicle(NEUTRAL, initial_depth=30.0), 80.0,
                          thrust_vertical, thrust_each, thrust_each)
            rates.append(vehicle.depth_rate)
        return (rates[0] - rates[1]) / 0.6, vehicle.surge_speed

    below, u_below = depth_rate_gain(1.5)
    above, u_above = depth_rate_gain(2.0)
    assert u_below < u_star < u_above
    assert below > 0.0 > above


def settle_at_depth(speed_each, seconds=80.0):
    """A simple PD depth hold at 10 ft with both horizontal thrusters at speed_each."""
    vehicle = SixDofVehicle(NEUTRAL, initial_depth=10.0)
    thrust_vertical = 0.0
    for k in range(round(seconds / T)):
        thrust_vertical = min(5.0, max(-5.0, 5.0 * (10.0 - vehicle.depth)
                                       - 10.0 * vehicle.depth_rate))
        vehicle.advance(k * T, T, thrust_vertical, speed_each, speed_each)
    return vehicle, thrust_vertical


def test_a_turn_at_speed_pushes_the_depth_down():
    vehicle, trim = settle_at_depth(1.0)  # u = 1.54 ft/s
    straight = pickle.loads(pickle.dumps(vehicle))
    turning = pickle.loads(pickle.dumps(vehicle))
    for k in range(100):  # 5 s of 3 lbf differential thrust, then 15 s straight
        differential = 3.0 if k < 25 else 0.0
        straight.advance(80.0 + k * T, T, trim, 1.0, 1.0)
        turning.advance(80.0 + k * T, T, trim, 1.0 + differential / 2, 1.0 - differential / 2)
    assert turning.depth - straight.depth > 0.1  # [ft] (0.24 ft measured)


def test_depth_and_heading_are_nearly_decoupled_at_low_speed():
    base = run(SixDofVehicle(NEUTRAL, initial_depth=10.0), 20.0)
    turned = run(SixDofVehicle(NEUTRAL, initial_depth=10.0), 20.0, 0.0, 1.0, -1.0)
    dived = run(SixDofVehicle(NEUTRAL, initial_depth=10.0), 20.0, 2.0, 0.0, 0.0)
    assert abs(turned.heading) > 90.0  # a real turn ...
    # ... at the rate where N_r|r| r|r| balances Y_T (T_p - T_s): 25.6 deg/s
    assert turned.yaw_rate == pytest.approx(math.degrees(math.sqrt(2.0 * 0.56 / 5.6)), rel=0.01)
    assert abs(turned.depth - base.depth) < 0.01  # ... moves the depth < 0.01 ft
    assert dived.depth - base.depth > 10.0  # a real dive ...
    assert abs(dived.heading - base.heading) < 0.01  # ... moves the heading < 0.01 deg


MANOEUVRES = {
    # sines on all three thrusters from a rolled and pitched start, at 1-3 ft/s
    "sines": (dict(initial_depth=10.0, initial_roll=5.0, initial_pitch=-3.0),
              lambda t: (3.0 * math.sin(0.5 * t) + 0.3, 1.5 + 2.0 * math.sin(0.3 * t),
                         1.5 - 2.0 * math.sin(0.3 * t))),
    # buoyant rise through the surface (the emersion model)
    "surfacing": (dict(initial_depth=3.0), lambda t: (0.0, 0.0, 0.0)),
    # hover: 2 lbf depth steps every 4 s and turns
    "hover steps": (dict(initial_depth=10.0),
                    lambda t: (2.0 if int(t / 4) % 2 else -1.0, 1.0 if int(t / 6) % 2 else -1.0,
                               0.0)),
}


@pytest.mark.parametrize("name", sorted(MANOEUVRES))
def test_halving_the_internal_step_changes_the_outputs_by_less_than_1e_6_ft(name):
    kwargs, command = MANOEUVRES[name]

    def trajectory(step):
        vehicle = SixDofVehicle(TABLE_A2_1, step, **kwargs)
        depths = []
        for k in range(300):
            vehicle.advance(k * T, T, *command(k * T))
            depths.append(vehicle.depth)
        return np.array(depths)

    default = SixDofVehicle().internal_step
    assert default == DEFAULT_INTERNAL_STEP == T / 8
    change = np.abs(trajectory(default) - trajectory(default / 2)).max()
    print(f"\n{name}: halving the {default} s step changes the depth by {change:.2e} ft")
    assert change < 1e-6


@pytest.mark.parametrize("coefficient_set", sorted(COEFFICIENT_SETS))
@pytest.mark.parametrize("manoeuvre", sorted(STEP_MANOEUVRES))
def test_the_default_internal_step_meets_the_readme_criterion_with_margin(coefficient_set,
                                                                         manoeuvre):
    """Worst 0.2 s depth and heading errors on aggressive manoeuvres, 120 s,
    against RK4 at 0.005 s: under 1/1000 of an A/D count with a factor 1.5 to spare."""
    coefficients, command = COEFFICIENT_SETS[coefficient_set], STEP_MANOEUVRES[manoeuvre]
    reference = trajectory_at(REFERENCE_STEP, command, coefficients)
    depth_error, heading_error, _ = worst_errors(DEFAULT_INTERNAL_STEP, command, coefficients,
                                                 reference)
    print(f"\n{coefficient_set}, {manoeuvre}: {depth_error:.2e} ft, {heading_error:.2e} deg")
    assert depth_error * MARGIN < FRACTION * DEPTH_COUNT
    assert heading_error * MARGIN < FRACTION * HEADING_COUNT


def test_the_vehicle_drifts_with_a_current():
    from seasquirt_fmus.plant.disturbances import DisturbanceParameters
    current = DisturbanceParameters(current_speed=0.5, current_direction=90.0)
    vehicle = run(SixDofVehicle(NEUTRAL, initial_depth=10.0, disturbances=current), 20.0)
    assert vehicle.east == pytest.approx(10.0, rel=1e-6)
    assert abs(vehicle.north) < 1e-6 and vehicle.surge_speed == pytest.approx(0.0, abs=1e-9)


def test_state_pickles_and_continues_bit_identically():
    vehicle = run(SixDofVehicle(initial_depth=10.0), 5.0, 1.0, 2.0, 1.0)
    copy = pickle.loads(pickle.dumps(vehicle))
    run(vehicle, 5.0, 1.0, 2.0, 1.0, start=5.0)
    run(copy, 5.0, 1.0, 2.0, 1.0, start=5.0)
    assert vehicle.state == copy.state


def test_true_outputs_are_the_output_properties_bit_for_bit():
    # the plant slave reads true_outputs(); the properties are the reference
    vehicle = run(SixDofVehicle(initial_depth=10.0, initial_heading=170.0, initial_roll=5.0),
                  8.0, 1.0, 2.5, 1.0)
    assert vehicle.true_outputs() == (
        vehicle.depth, vehicle.depth_rate, vehicle.heading, vehicle.yaw_rate,
        vehicle.pitch_deg, vehicle.roll_deg, vehicle.surge_speed, vehicle.north, vehicle.east)
