"""The restructured six-dof integrator gives the same floats as the one before its restructuring.

The oracle (tests/unit/sixdof_oracle.py) is the previous code kept verbatim: RK4
stages as lists and zips, every Table A2.1 term including its zeros. Equality is
exact (``==`` on every float of the state), on Table A2.1, on the calibrated
vehicle and on a vehicle with every term the folding leaves out made non-zero.
"""

import math
from dataclasses import replace

import pytest

from seasquirt_fmus.plant.disturbances import DisturbanceParameters
from seasquirt_fmus.plant.sixdof import CALIBRATED, TABLE_A2_1, SixDofVehicle, make_rhs
from seasquirt_fmus.plant.thrusters import ThrusterParameters

from .sixdof_oracle import OracleSixDofVehicle
from tests.support import T


# every term Table A2.1 has at zero, made non-zero (Y_rdot couples the M^-1 blocks)
EVERY_TERM = replace(TABLE_A2_1, y_g=0.01, y_b=-0.005, z_b=0.02, M_ww=-0.3, Y_rdot=0.01,
                     vertical_thruster_x=0.05)


def aggressive(t):
    """[lbf] the restructuring's manoeuvre: +-6.5 lbf vertical reversals every 5 s, full turns."""
    vertical = 6.5 if int(t / 5.0) % 2 == 0 else -6.5
    turn = 6.5 if int(t / 7.0) % 2 == 0 else -6.5
    return vertical, 0.5 * (6.5 + turn) if turn > 0 else 0.0, 0.5 * (6.5 - turn) if turn < 0 else 0.0


def sines(t):
    return (3.0 * math.sin(0.5 * t) + 0.3, 1.5 + 2.0 * math.sin(0.3 * t),
            1.5 - 2.0 * math.sin(0.3 * t))


CASES = {
    "table, sines, rolled start": (dict(coefficients=TABLE_A2_1, initial_depth=10.0,
                                        initial_roll=5.0, initial_pitch=-3.0), sines, T),
    "calibrated, aggressive": (dict(coefficients=CALIBRATED, initial_depth=20.0), aggressive, T),
    "table, surfacing": (dict(coefficients=TABLE_A2_1, initial_depth=1.0), lambda t: (0, 0, 0), T),
    "every term, sines": (dict(coefficients=EVERY_TERM, initial_depth=10.0, initial_roll=3.0),
                          sines, T),
    "lag, wave, current, torque, events, uneven steps": (
        dict(coefficients=CALIBRATED, initial_depth=10.0, initial_speed=1.0,
             vertical=ThrusterParameters(time_constant=0.3),
             port=ThrusterParameters(time_constant=0.3, forward_setpoint_error=0.5),
             disturbances=DisturbanceParameters(
                 thrust_amplitude=1.0, thrust_period=7.0, current_speed=0.4,
                 current_direction=30.0, yaw_torque=0.2,
                 buoyancy_events=((3.0, 0.5), (11.1, -1.0)))),
        sines, 0.13),
}


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("internal_step", [0.02, 0.05, 0.007])
def test_states_are_bit_identical_to_the_oracle(name, internal_step):
    kwargs, command, h = CASES[name]
    new = SixDofVehicle(internal_step=internal_step, **kwargs)
    old = OracleSixDofVehicle(internal_step=internal_step, **kwargs)
    for k in range(round(40.0 / h)):
        thrusts = command(k * h)
        new.advance(k * h, h, *thrusts)
        old.advance(k * h, h, *thrusts)
        assert new.state == old.state, f"step {k}"
        assert new.thrust_actual == old.thrust_actual
    assert all(math.isfinite(x) for x in new.state)


@pytest.mark.parametrize("coefficients", [TABLE_A2_1, EVERY_TERM], ids=["table", "every term"])
def test_folded_right_hand_side_equals_the_full_one(coefficients):
    old = OracleSixDofVehicle(coefficients, initial_depth=-0.2, initial_speed=1.3,
                              initial_roll=4.0, initial_pitch=-2.0, initial_heading=30.0)
    state = old.state
    state[1:6] = [0.2, -0.3, 0.05, -0.02, 0.1]
    rhs = make_rhs(coefficients, (0.0, 0.0))
    u, v, w, p, q, r, _, _, depth, phi, theta, psi = state
    assert list(rhs(u, v, w, p, q, r, depth, phi, theta, psi, 1.0, 2.0, -1.0, 80.3, 0.1)) == \
        old._rhs(state, 1.0, 2.0, -1.0, 80.3, 0.1)
