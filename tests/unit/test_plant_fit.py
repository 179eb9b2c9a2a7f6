"""Eq. 2.2.2 / 6.2.1 fitted by least squares to the six-dof plant's own response.

The fitted values are the six-dof plant's "true" reduced parameters for a
scenario; run with ``-s`` to print them. The findings of the plant readme are
for Table A2.1 as printed (asked for explicitly); the last test is the default,
calibrated vehicle.
"""

import math

import numpy as np
import pytest

from seasquirt_fmus.plant.reduced_fit import fit_reduced_model, one_step_errors
from seasquirt_fmus.plant.sixdof import CALIBRATED, TABLE_A2_1, SixDofVehicle
from tests.support import T

DEPTH_STEP = 60.0 / 1023.0  # [ft] A/D step
HEADING_STEP = 360.0 / 1024.0  # [deg] compass step


def random_steps(rng, count, amplitude):
    """Piecewise-constant excitation: levels in +-amplitude held 2 to 6 s."""
    values = np.zeros(count)
    index = 0
    while index < count:
        hold = int(rng.integers(10, 30))
        values[index:index + hold] = rng.uniform(-amplitude, amplitude)
        index += hold
    return values


def excite(speed_each, samples=1500, seed=1, coefficients=TABLE_A2_1):
    rng = np.random.default_rng(seed)
    vertical = random_steps(rng, samples, 2.0) + 0.5  # around the 0.5 lbf buoyancy
    differential = random_steps(rng, samples, 2.0)
    vehicle = SixDofVehicle(coefficients, initial_depth=20.0)
    for k in range(100):  # settle at the speed first
        vehicle.advance(-20.0 + k * T, T, 0.5, speed_each, speed_each)
    log = np.zeros((samples, 4))
    for k in range(samples):
        log[k] = (vehicle.depth, vehicle.depth_rate, math.degrees(vehicle.state[11]),
                  vehicle.yaw_rate)
        vehicle.advance(k * T, T, vertical[k], speed_each + differential[k] / 2,
                        speed_each - differential[k] / 2)
    return log, vertical, differential


@pytest.mark.parametrize("speed_each", [0.0, 1.0])
def test_fitted_depth_model_is_stable_and_predicts_within_one_a_d_step(speed_each):
    log, vertical, _ = excite(speed_each)
    fit = fit_reduced_model(log[:, 0], log[:, 1], vertical, T)
    errors = one_step_errors(fit, log[:, 0], log[:, 1], vertical, T)
    print(f"\ndepth fit at {speed_each} lbf per thruster: {fit}; one-step error "
          f"rms {np.sqrt(np.mean(errors ** 2)):.5f} ft, max {np.abs(errors).max():.5f} ft")
    assert 0.0 < fit.a1 < 1.0
    assert fit.b2 > 0.0 and fit.b1 > 0.0 and fit.a2 < 0.0
    assert np.abs(errors).max() < DEPTH_STEP
    if speed_each == 0.0:
        # at hover eq. A3.26: a2 ~ Z_w|w| T / (mass - Z_w') = -0.183, c = W - B = -0.5
        assert fit.a2 == pytest.approx(-3.49 * T / (80 / 32.174 + 1.32), rel=0.1)
        assert fit.c == pytest.approx(-0.5, abs=0.01)
        assert fit.b2 == pytest.approx(T / (80 / 32.174 + 1.32), rel=0.1)


def test_fitted_heading_model_at_hover_is_stable_and_predicts_within_two_compass_steps():
    log, _, differential = excite(0.0)
    fit = fit_reduced_model(log[:, 2], log[:, 3], differential, T)
    errors = one_step_errors(fit, log[:, 2], log[:, 3], differential, T)
    print(f"\nheading fit at hover: {fit}; one-step error rms "
          f"{np.sqrt(np.mean(errors ** 2)):.4f} deg, max {np.abs(errors).max():.4f} deg")
    assert 0.0 < fit.a1 < 1.0 and fit.b2 > 0.0 and fit.a2 < 0.0
    assert abs(fit.c) < 0.01  # symmetric thrusters, no current: no bias
    # hb2 ~ T Y_T / (I_zz - N_r') in deg/s per lbf = 2.39
    assert fit.b2 == pytest.approx(math.degrees(T * 0.56 / 2.68), rel=0.1)
    assert np.abs(errors).max() < 2.0 * HEADING_STEP


def test_heading_at_speed_is_directionally_unstable_with_table_a2_1():
    """Finding: at speed the fitted ha1 exceeds 1 (Munk moment N_uv, no fins).

    The linear sway-yaw straight-line stability criterion
    C = Y_v (N_r - m x_g u) - N_v (Y_r - m u) (all per unit u) is negative.
    """
    m, x_g = 80.0 / 32.174, 0.12
    criterion = (-0.3) * (-0.32 - m * x_g) - (-1.57) * (0.042 - m)
    assert criterion < 0.0
    log, _, differential = excite(1.0)
    fit = fit_reduced_model(log[:, 2], log[:, 3], differential, T)
    print(f"\nheading fit at 1.0 lbf per thruster (u = 1.54 ft/s): {fit}")
    assert fit.a1 > 1.0


def test_heading_at_speed_is_directionally_stable_on_the_default_calibrated_vehicle():
    """N_uv = -0.05 > -0.076 makes C > 0: the fitted ha1 at speed is in (0, 1), as the thesis
    knew it (Section 6.2.1), where Table A2.1 as printed gives 1.15."""
    m, x_g = CALIBRATED.mass, CALIBRATED.x_g
    criterion = (CALIBRATED.Y_uv * (CALIBRATED.N_ur - m * x_g)
                 - CALIBRATED.N_uv * (CALIBRATED.Y_ur - m))
    assert criterion > 0.0
    log, _, differential = excite(1.0, coefficients=CALIBRATED)
    fit = fit_reduced_model(log[:, 2], log[:, 3], differential, T)
    print(f"\ncalibrated heading fit at 1.0 lbf per thruster: {fit}")
    assert 0.0 < fit.a1 < 1.0 and fit.b2 > 0.0
