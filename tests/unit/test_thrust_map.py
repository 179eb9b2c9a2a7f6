"""The identified thrust map: its agreement with the plant's thrusters, its inverse,
its identification by the EKF on a reduced plant with a dead band, and FBI's use of it.
"""

import math

import numpy as np
import pytest

from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, reduced_step
from seasquirt_fmus.common.thrust_map import delivered_thrust, forward_active, thrust_command
from seasquirt_fmus.controller.pole_placement import PolePlacementLaw
from seasquirt_fmus.estimator.fbi import FastBuoyancyIdentification
from seasquirt_fmus.estimator.supervisor import EstimatorConfig, EstimatorSupervisor
from seasquirt_fmus.plant.thrusters import ThrusterParameters, static_thrust
from tests.support import T


@pytest.mark.parametrize("forward_error,reverse_error", [(0.0, 0.0), (1.8, 0.0), (0.9, 0.4),
                                                         (2.7, 1.1), (-0.5, 0.0)])
def test_map_is_the_plants_thruster_below_saturation(forward_error, reverse_error):
    # The plant's drive chain (set point, true dead zone, drive limit) is an
    # independent implementation of the same physics.
    thruster = ThrusterParameters(dead_zone_forward=0.6, dead_zone_reverse=0.4,
                                  forward_setpoint_error=forward_error,
                                  reverse_setpoint_error=reverse_error)
    for command in np.linspace(-6.0, 6.0, 481):
        expected = static_thrust(float(command), thruster)
        assert delivered_thrust(float(command), forward_error, reverse_error) == \
            pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("forward_error,reverse_error", [(0.0, 0.0), (1.8, 0.0), (2.7, 1.1)])
def test_inverse_delivers_the_requested_thrust(forward_error, reverse_error):
    for thrust in np.linspace(-5.0, 5.0, 401):
        command = thrust_command(float(thrust), forward_error, reverse_error)
        assert delivered_thrust(command, forward_error, reverse_error) == \
            pytest.approx(thrust, abs=1e-12)
        assert forward_active(command, forward_error) == (thrust > 0.0)


def test_a_negative_error_cannot_deliver_less_than_its_jump():
    # Driver set point past the edge by 0.5 lbf: any positive command gives >= 0.5 lbf.
    assert delivered_thrust(1e-9, -0.5, 0.0) == pytest.approx(0.5)
    assert thrust_command(0.3, -0.5, 0.0) == 0.0
    assert thrust_command(0.8, -0.5, 0.0) == pytest.approx(0.3)


def dead_band_thruster(command, forward_error):
    """The test's own thruster: no thrust in [0, e_f], command - e_f above it."""
    if command > forward_error:
        return command - forward_error
    return min(command, 0.0)


def run_reduced_loop(forward_error, seconds=400.0, quantum=0.05, q_forward_error=None,
                     seed=3):
    """Adaptive PP on the reduced depth plant with a dead band; the map inverted from the estimates."""
    config = EstimatorConfig(channel="depth", excitation_enable=True, seed=seed,
                             **({} if q_forward_error is None else
                                {"q_forward_error": q_forward_error}))
    supervisor = EstimatorSupervisor(config)
    law = PolePlacementLaw(feedforward=True)
    rng = np.random.default_rng(seed)
    d, w, command_held = 5.0, 0.0, 0.0
    n_samples = int(seconds / T)
    # +-1 ft steps with random dwell (10-40 s), the mission's kind of commands
    commands, level, k = np.empty(n_samples), 5.0, 0
    while k < n_samples:
        length = int(rng.integers(50, 200))
        commands[k:k + length] = level
        level = 6.0 if level == 5.0 else 5.0
        k += length
    log = {"e_f": [], "c": [], "b2": [], "d": []}
    for n in range(n_samples):
        y = quantum * round(d / quantum)
        supervisor.sample(y, command_held, float(commands[n]))
        thrust = law.control(supervisor.state_estimate, supervisor.rate_estimate, supervisor.b1,
                             supervisor.a1, supervisor.b2, supervisor.c, supervisor.reference,
                             a2=supervisor.a2, desired=supervisor.desired,
                             desired_rate=supervisor.desired_rate,
                             desired_rate_next=supervisor.desired_rate_next)
        if thrust is None or supervisor.safety_net_active:
            thrust = 2.0 * (supervisor.desired - y) - supervisor.c  # a crude fallback
            thrust = max(-5.0, min(5.0, thrust))
        command_held = thrust_command(thrust, supervisor.forward_setpoint_error,
                                      supervisor.reverse_setpoint_error)
        d, w = reduced_step(d, w, dead_band_thruster(command_held, forward_error),
                            DEPTH_IDENTIFIED, T)
        log["e_f"].append(supervisor.forward_setpoint_error)
        log["c"].append(supervisor.c)
        log["b2"].append(supervisor.b2)
        log["d"].append(d)
    return {key: np.asarray(value) for key, value in log.items()}, commands


def test_ekf_identifies_the_dead_band_and_the_buoyancy_apart():
    # Reduced depth plant (c = -0.5 lbf, b2 = 0.02) behind a 1.5 lbf dead band
    # written in this test; the estimator starts from e_f = 0 and the poor
    # start of Section 4.2.3. Commands past the dead band identify only
    # c - e_f = -2.0 lbf, at once; reverse commands (u + c) tell the two
    # apart, slowly here because this vehicle holds depth past the forward
    # edge and reverses only on the way up (measured: e_f 1.98 at 100 s, 1.81
    # at 400 s, 1.61 at 1000 s).
    log, _ = run_reduced_loop(forward_error=1.5, seconds=1200.0)
    late = slice(-500, None)  # the last 100 s
    offset = log["c"] - log["e_f"]
    assert np.median(offset[late]) == pytest.approx(DEPTH_IDENTIFIED.c - 1.5, abs=0.05)
    assert np.median(log["e_f"][late]) == pytest.approx(1.5, abs=0.15)
    assert np.median(log["c"][late]) == pytest.approx(DEPTH_IDENTIFIED.c, abs=0.15)
    early = abs(log["e_f"][1000] - 1.5)  # at 200 s
    assert abs(np.median(log["e_f"][late]) - 1.5) < 0.5 * early  # the split converges
    assert np.median(log["b2"][late]) == pytest.approx(DEPTH_IDENTIFIED.b2, rel=0.15)


def test_map_fixed_at_zero_when_not_identified():
    log, _ = run_reduced_loop(forward_error=0.0, seconds=100.0, q_forward_error=0.0)
    assert np.all(log["e_f"] == 0.0)


def fbi_window(thrusts, regimes, c_estimate=0.0):
    fbi = FastBuoyancyIdentification(window=len(thrusts), stillness_limit=0.5, min_change=0.2,
                                     thrust_spread_limit=2.0)
    for thrust, regime in zip(thrusts, regimes):
        fbi.push(thrust, 5.0, 0.0, regime)
    return fbi, fbi.check(5.0, 0.0, c_estimate)


def test_fbi_uses_a_quiet_window_on_one_side_of_the_dead_band():
    fbi, c_new = fbi_window([0.9, 1.1] * 40, [1] * 80)
    assert c_new == pytest.approx(-1.0)
    assert fbi.last_rejection == ""


def test_fbi_rejects_a_window_whose_commands_cross_the_dead_band():
    # The same quiet window, but 30 of its 80 commands sat inside the dead
    # band or reversed: its delivered-thrust average is only as good as the map.
    regimes = [1] * 50 + [0] * 20 + [-1] * 10
    fbi, c_new = fbi_window([1.0] * 80, regimes)
    assert c_new is None and fbi.last_rejection == "commands cross the dead band"
    fbi, c_new = fbi_window([1.0] * 80, [0] * 80)
    assert c_new is None


def test_fbi_rejects_a_window_whose_thrust_spreads_widely():
    fbi, c_new = fbi_window([0.0, 2.5] * 40, [1] * 80)
    assert c_new is None and fbi.last_rejection == "thrust spread"


def test_supervisor_feeds_fbi_the_delivered_thrust_estimate():
    # At rest with the map known (e_f = 1.8, not identified), commands of 2.05
    # lbf deliver 0.25: FBI must set c = -0.25, not minus the command average.
    config = EstimatorConfig(channel="depth", forward_setpoint_error_initial=1.8,
                             q_forward_error=0.0, gating_enable=False)
    supervisor = EstimatorSupervisor(config)
    for n in range(200):
        supervisor.sample(5.0, 2.05, 5.0)
    assert supervisor.buoyancy_identifications >= 1
    assert supervisor.fbi.last_average == pytest.approx(0.25)
    assert math.isfinite(supervisor.c)
