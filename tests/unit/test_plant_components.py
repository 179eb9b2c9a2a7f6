"""Thrusters, sensors, disturbances and the Appendix 1 kinematics."""

import math

import numpy as np
import pytest

from seasquirt_fmus.common.angles import wrap_deg
from seasquirt_fmus.common.kinematics import (attitude_kinematics, body_to_ned, down_rate,
                                              euler_rates, ned_to_body, rotation_matrix)
from seasquirt_fmus.plant.disturbances import (DisturbanceParameters, buoyancy_change_at,
                                               parse_buoyancy_events)
from seasquirt_fmus.plant.sensors import BLOCK, SensorParameters, SensorSuite, quantize
from seasquirt_fmus.plant.sixdof import SixDofVehicle, TABLE_A2_1
from seasquirt_fmus.plant.thrusters import (ThrusterParameters, static_thrust,
                                            static_thrust_constants, static_thrust_of)


# -- thrusters -------------------------------------------------------------------
def test_a_calibrated_thruster_gives_the_command_up_to_6_5_lbf():
    thruster = ThrusterParameters()
    for command in (-9.0, -6.5, -2.0, -0.01, 0.0, 0.01, 1.0, 6.5, 8.0):
        assert static_thrust(command, thruster) == pytest.approx(max(-6.5, min(6.5, command)))


def test_the_1_8_lbf_forward_setpoint_error_of_section_6_1_1():
    thruster = ThrusterParameters(forward_setpoint_error=1.8)
    # the depth loop settled at 2 lbf for 0.25 lbf of buoyancy: 2 - 1.8 = 0.2 lbf
    assert static_thrust(2.0, thruster) == pytest.approx(0.2)
    assert static_thrust(1.0, thruster) == 0.0  # a 1.8 lbf command dead band
    assert static_thrust(-2.0, thruster) == pytest.approx(-2.0)  # reverse side correct
    assert static_thrust(9.0, thruster) == pytest.approx(6.5)  # still full duty at the top


def test_a_set_point_too_high_jumps_and_battery_voltage_scales():
    assert static_thrust(0.1, ThrusterParameters(forward_setpoint_error=-0.4)) == pytest.approx(0.5)
    assert static_thrust(-1.0, ThrusterParameters(reverse_setpoint_error=0.5)) == pytest.approx(-0.5)
    low = ThrusterParameters(voltage_scale=(20.0 / 22.0) ** 2)
    assert static_thrust(6.5, low) == pytest.approx(6.5 * (20.0 / 22.0) ** 2)


def test_the_thrust_lag_reaches_63_percent_after_one_time_constant():
    vertical = ThrusterParameters(time_constant=0.5)
    vehicle = SixDofVehicle(initial_depth=10.0, vertical=vertical)
    vehicle.advance(0.0, 0.5, 4.0, 0.0, 0.0)
    assert vehicle.thrust_actual[0] == pytest.approx(4.0 * (1.0 - math.exp(-1.0)), rel=1e-12)


def test_the_precomputed_thrust_map_gives_static_thrusts_floats():
    thrusters = (ThrusterParameters(), ThrusterParameters(forward_setpoint_error=1.8),
                 ThrusterParameters(forward_setpoint_error=-0.4, reverse_setpoint_error=0.5,
                                    voltage_scale=(20.0 / 22.0) ** 2, dead_zone_reverse=0.7))
    commands = (-9.0, -6.5, -1.3, -1e-300, -0.0, 0.0, 1e-300, 0.1, 1.68, 2.0, 6.5, 8.0, math.nan)
    for thruster in thrusters:
        constants = static_thrust_constants(thruster)
        for command in commands:
            assert (math.copysign(1.0, static_thrust_of(command, constants))
                    == math.copysign(1.0, static_thrust(command, thruster)))
            assert static_thrust_of(command, constants) == static_thrust(command, thruster)


# -- sensors ---------------------------------------------------------------------
def make_sensors(**kwargs):
    return SensorSuite(SensorParameters(**kwargs), np.random.default_rng(3), 0.2)


def test_depth_gauge_quantizes_to_60_over_1023_and_clips_to_its_range():
    sensors = make_sensors()
    step = 60.0 / 1023.0
    assert step * 12.0 == pytest.approx(0.7038, abs=1e-4)  # [in] the thesis's 0.7 in
    for depth, expected in ((10.01, 171 * step), (-3.0, 0.0), (75.0, 60.0)):
        sensors.sample(depth, 0.0, 0.0, 0.0, 0.0)
        assert sensors.depth == pytest.approx(expected, abs=1e-12)


def test_noise_is_a_standard_deviation_added_before_quantization():
    sensors = make_sensors(depth_noise_std=0.3, depth_quantization=1e-6)
    readings = []
    for _ in range(4000):
        sensors.sample(30.0, 0.0, 0.0, 0.0, 0.0)
        readings.append(sensors.depth)
    assert np.std(readings) == pytest.approx(0.3, rel=0.05)
    # a coarse A/D with noise dithers: the mean reading recovers the true depth
    coarse = make_sensors(depth_noise_std=0.1, depth_quantization=60.0 / 1023.0)
    mean = np.mean([coarse.sample(30.02, 0.0, 0.0, 0.0, 0.0) or coarse.depth
                    for _ in range(4000)])
    assert mean == pytest.approx(30.02, abs=0.005)


def test_compass_wraps_to_minus_180_exclusive_180_inclusive():
    sensors = make_sensors()
    for heading in (180.0, -180.0, 179.9, -179.9, 540.0):
        sensors.sample(10.0, heading, 0.0, 0.0, 0.0)
        assert -180.0 < sensors.heading <= 180.0
    sensors.sample(10.0, -180.0, 0.0, 0.0, 0.0)
    assert sensors.heading == 180.0


def test_each_reading_takes_its_six_draws_in_stream_order_across_draw_blocks():
    noisy = SensorParameters(depth_noise_std=0.3, heading_noise_std=2.0, pitch_noise_std=0.5,
                             roll_noise_std=0.4, yaw_rate_noise_std=0.2, yaw_rate_bias=0.1,
                             yaw_rate_drift=0.05)
    sensors = SensorSuite(noisy, np.random.default_rng(11), 0.2)
    stream, bias = np.random.default_rng(11), noisy.yaw_rate_bias
    for k in range(2 * BLOCK + 7):  # past two refills of the block
        depth, heading = 0.1 * k, 178.0 + 0.05 * k  # the surface clip and the compass wrap
        sensors.sample(depth, heading, 1.0, -2.0, 3.0)
        n_depth, n_heading, n_pitch, n_roll, n_gyro, n_drift = stream.standard_normal(6)
        noisy_depth = min(max(depth + 0.3 * n_depth, 0.0), noisy.depth_range)
        expected = (min(quantize(noisy_depth, noisy.depth_quantization), noisy.depth_range),
                    wrap_deg(quantize(heading + 2.0 * n_heading, noisy.heading_quantization)),
                    quantize(1.0 + 0.5 * n_pitch, noisy.attitude_quantization),
                    quantize(-2.0 + 0.4 * n_roll, noisy.attitude_quantization),
                    quantize(3.0 + bias + 0.2 * n_gyro, noisy.yaw_rate_quantization))
        assert (sensors.depth, sensors.heading, sensors.pitch, sensors.roll,
                sensors.yaw_rate) == expected
        bias += 0.05 * math.sqrt(0.2) * n_drift


def test_gyro_bias_drifts_as_a_random_walk_of_the_given_intensity():
    finals = []
    for seed in range(200):
        sensors = SensorSuite(SensorParameters(yaw_rate_drift=0.01, yaw_rate_quantization=1e-9),
                              np.random.default_rng(seed), 0.2)
        for _ in range(500):  # 100 s
            sensors.sample(10.0, 0.0, 0.0, 0.0, 0.0)
        finals.append(sensors.gyro_bias)
    assert np.std(finals) == pytest.approx(0.01 * math.sqrt(100.0), rel=0.15)


# -- disturbances ------------------------------------------------------------------
def test_buoyancy_events_parse_sort_and_accumulate():
    events = parse_buoyancy_events(" 30:-1.0; 10 : 0.25 ;")
    assert events == ((10.0, 0.25), (30.0, -1.0))
    assert buoyancy_change_at(events, 9.9) == 0.0
    assert buoyancy_change_at(events, 10.0) == 0.25
    assert buoyancy_change_at(events, 31.0) == pytest.approx(-0.75)
    for bad in ("10", "a:1", "1:2:3", "-1:0.5", "nan:1"):
        with pytest.raises(ValueError, match="buoyancy_events"):
            parse_buoyancy_events(bad)


def test_a_buoyancy_loss_event_turns_the_rise_into_a_descent():
    events = DisturbanceParameters(buoyancy_events=parse_buoyancy_events("4:-1.5"))
    vehicle = SixDofVehicle(initial_depth=20.0, disturbances=events)
    for k in range(20):
        vehicle.advance(k * 0.2, 0.2, 0.0, 0.0, 0.0)
    assert vehicle.depth_rate < 0.0
    for k in range(20, 150):
        vehicle.advance(k * 0.2, 0.2, 0.0, 0.0, 0.0)
    assert vehicle.depth_rate == pytest.approx(math.sqrt(1.0 / 3.49), rel=0.02)


def test_the_sinusoidal_thrust_disturbance_acts_like_the_vertical_thrust():
    # at hover a 1 lbf, 60 s sine makes a slow depth oscillation (Fig. 4.8 open loop)
    wave = DisturbanceParameters(thrust_amplitude=1.0, thrust_period=60.0)
    neutral = SixDofVehicle(initial_depth=20.0, disturbances=wave)
    reference = SixDofVehicle(initial_depth=20.0)
    for k in range(75):  # a quarter period: the wave pushed down the whole time
        neutral.advance(k * 0.2, 0.2, 0.0, 0.0, 0.0)
        reference.advance(k * 0.2, 0.2, 0.0, 0.0, 0.0)
    assert neutral.depth - reference.depth > 1.0


def test_a_cross_flow_torque_turns_the_vehicle_clockwise():
    torque = DisturbanceParameters(yaw_torque=0.2)
    vehicle = SixDofVehicle(initial_depth=10.0, disturbances=torque)
    for k in range(50):
        vehicle.advance(k * 0.2, 0.2, 0.0, 0.0, 0.0)
    # N_r|r| r|r| = torque at the terminal yaw rate
    assert vehicle.yaw_rate == pytest.approx(math.degrees(math.sqrt(0.2 / 5.6)), rel=0.02)


# -- kinematics (Appendix 1, corrected) ----------------------------------------------
ANGLES = [(0.1, -0.2, 2.5), (-0.4, 0.3, -1.0), (0.0, 0.0, 0.0), (1.0, 1.2, 3.0)]


@pytest.mark.parametrize("phi, theta, psi", ANGLES)
def test_rotation_matrix_is_orthonormal_and_maps_velocities(phi, theta, psi):
    rot = np.array(rotation_matrix(phi, theta, psi))
    assert np.allclose(rot @ rot.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rot) == pytest.approx(1.0)
    body = np.array([1.3, -0.4, 0.7])
    assert np.allclose(body_to_ned(*body, phi, theta, psi), rot @ body, atol=1e-12)
    assert np.allclose(ned_to_body(*(rot @ body), phi, theta, psi), body, atol=1e-12)
    assert down_rate(*body, phi, theta) == pytest.approx((rot @ body)[2], abs=1e-12)


@pytest.mark.parametrize("phi, theta, psi", ANGLES)
def test_euler_rates_reproduce_the_body_rates(phi, theta, psi):
    """R_dot = R S(omega): integrate the Euler rates a tiny step and recover (p, q, r)."""
    omega = np.array([0.3, -0.2, 0.5])
    h = 1e-6
    rates = np.array(euler_rates(*omega, phi, theta))
    before = np.array(rotation_matrix(phi, theta, psi))
    after = np.array(rotation_matrix(*(np.array([phi, theta, psi]) + h * rates)))
    skew = before.T @ (after - before) / h
    assert np.allclose([skew[2, 1], skew[0, 2], skew[1, 0]], omega, atol=1e-5)
    assert len(attitude_kinematics(1.0, 0.0, 0.0, *omega, phi, theta, psi)) == 6


def test_table_a2_1_mass_matrix_is_symmetric_positive_definite():
    matrix = TABLE_A2_1.mass_matrix()
    assert np.allclose(matrix, matrix.T)
    assert matrix[2, 2] == pytest.approx(80.0 / 32.174 + 1.32)  # mass - Z_w' (eq. A3.5)
    assert np.linalg.eigvalsh(matrix).min() > 0.0
