"""The compiled six-dof core against the Python core it is generated from.

The library is generated (seasquirt_fmus.plant.sixdof_c) and compiled here with
the build's own function and flags (seasquirt.fmu_runtime.compile_library), then
called directly: one right-hand side against the Python one, and whole
``advance`` calls against the Python loop. The claim tested is the strong one the
readme makes: the same floats, bit for bit (the same IEEE operations in
the same order, libm's own sin, cos and tanh, no FMA contraction). The
mission-level tolerance (1e-12 ft, 1e-10 deg) is then met with room to spare.
"""

import math
import pickle
import random
import shutil
import struct
import subprocess
from dataclasses import replace

import pytest

from seasquirt.fmu_runtime import compile_library, library_identity
from seasquirt_fmus.common.angles import wrap_deg
from seasquirt_fmus.plant import sixdof_c
from seasquirt_fmus.plant.compiled_core import (VARYING, CompiledCore, CoreUnavailable,
                                                default_core, open_core)
from seasquirt_fmus.plant.disturbances import DisturbanceParameters
from seasquirt_fmus.plant.sixdof import (CALIBRATED, TABLE_A2_1, SixDofVehicle, make_rhs,
                                         rhs_values)
from seasquirt_fmus.plant.thrusters import ThrusterParameters

from .test_plant_sixdof_oracle import CASES, EVERY_TERM
from tests.support import T

# Section 4.2.2's 1 lbf wave and a 0.3 ft/s current across the track
WAVES_AND_CURRENT = DisturbanceParameters(thrust_amplitude=1.0, thrust_period=15.0,
                                          current_speed=0.3, current_direction=30.0)
# the autonomous mission's schedule: time [s], depth [ft], heading [deg]
SCHEDULE = ((0, 5, 0), (20, 6, 0), (50, 6, 45), (80, 4, 45), (110, 4, -45), (140, 6, -45),
            (170, 6, 0), (200, 5, 0), (230, 5, 90), (260, 7, 90), (290, 7, 0), (320, 5, 0),
            (350, 5, -60), (380, 6, -60), (410, 6, 0), (440, 5, 0))
CRUISE = 1.68  # [lbf] per horizontal thruster: u = 2 ft/s


@pytest.fixture(scope="module")
def core(tmp_path_factory):
    if library_identity() == "none":
        pytest.skip("no C compiler: the compiled core cannot be built here")
    compiled = compile_library(sixdof_c.c_source(), "test-sixdof-core",
                               tmp_path_factory.mktemp("core"), sixdof_c.C_FLAGS)
    assert compiled.path is not None, compiled.reason
    return open_core(str(compiled.path))


def bits(values) -> bytes:
    """The IEEE-754 bits of floats: unlike ``==``, tells -0.0 from 0.0."""
    return struct.pack(f"{len(values)}d", *values)


def random_arguments(generator, *, emerged=False):
    """(u, v, w, p, q, r, D, phi, theta, psi, T_v, T_p, T_s, B, N) of a moving vehicle."""
    return (generator.uniform(-2.0, 4.0), generator.uniform(-0.5, 0.5),
            generator.uniform(-1.0, 1.0), *(generator.uniform(-0.6, 0.6) for _ in range(3)),
            generator.uniform(-0.6, 0.0) if emerged else generator.uniform(0.0, 50.0),
            generator.uniform(-0.5, 0.5), generator.uniform(-0.5, 0.5),
            generator.uniform(-4.0, 4.0), *(generator.uniform(-6.5, 6.5) for _ in range(3)),
            generator.uniform(79.0, 81.0), generator.uniform(-0.3, 0.3))


@pytest.mark.parametrize("coefficients", [CALIBRATED, TABLE_A2_1, EVERY_TERM],
                         ids=["calibrated", "table", "every term"])
def test_one_right_hand_side_is_the_python_one_bit_for_bit(core, coefficients):
    generator = random.Random(3)
    for current in ((0.0, 0.0), (0.26, 0.15)):
        values = rhs_values(coefficients, current)
        python = make_rhs(coefficients, current)
        for k in range(400):  # a quarter of them partly out of the water
            arguments = random_arguments(generator, emerged=k % 4 == 0)
            assert bits(core.rhs(values, arguments)) == bits(python(*arguments)), arguments
        at_rest = (0.0,) * 6 + (5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, coefficients.buoyancy, 0.0)
        assert bits(core.rhs(values, at_rest)) == bits(python(*at_rest))  # zeros, signs too


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("internal_step", [0.025, 0.05, 0.007])
def test_advance_gives_the_python_states_bit_for_bit(core, name, internal_step):
    # the oracle's cases: both sets, every folded term, lags, wave, current, yaw
    # torque, buoyancy events, surfacing and uneven steps
    kwargs, command, h = CASES[name]
    python = SixDofVehicle(internal_step=internal_step, **kwargs)
    compiled = SixDofVehicle(internal_step=internal_step, core=core, **kwargs)
    for k in range(round(40.0 / h)):
        thrusts = command(k * h)
        python.advance(k * h, h, *thrusts)
        compiled.advance(k * h, h, *thrusts)
        assert bits(compiled.state) == bits(python.state), f"step {k}"
        assert bits(compiled.thrust_actual) == bits(python.thrust_actual)
    assert all(math.isfinite(x) for x in compiled.state)


def fly_autonomous_schedule(vehicle):
    """Depth [ft] and heading [deg] every T of a PD flight of the autonomous schedule.

    The commands come from the vehicle's own state, so a difference between two
    vehicles would feed back and grow instead of staying at one rounding.
    """
    depths, headings = [], []
    for k in range(round(480.0 / T)):
        time = k * T
        _, depth_command, heading_command = [row for row in SCHEDULE if row[0] <= time][-1]
        depth, depth_rate, heading, yaw_rate = vehicle.true_outputs()[:4]
        vertical = 4.0 * (depth_command - depth) - 6.0 * depth_rate - 0.25
        turn = 0.08 * wrap_deg(heading_command - heading) - 0.05 * yaw_rate
        vertical, turn = (max(-6.5, min(6.5, x)) for x in (vertical, turn))
        vehicle.advance(time, T, vertical, CRUISE + 0.5 * turn, CRUISE - 0.5 * turn)
        depths.append(vehicle.depth)
        headings.append(vehicle.heading)
    return depths, headings


@pytest.mark.parametrize("coefficients", [CALIBRATED, TABLE_A2_1], ids=["calibrated", "table"])
def test_the_autonomous_schedule_with_waves_and_current_agrees(core, coefficients):
    kwargs = dict(coefficients=coefficients, initial_depth=5.0, disturbances=WAVES_AND_CURRENT,
                  starboard=ThrusterParameters(forward_setpoint_error=0.5))
    python = fly_autonomous_schedule(SixDofVehicle(**kwargs))
    compiled = fly_autonomous_schedule(SixDofVehicle(core=core, **kwargs))
    depth_error = max(abs(a - b) for a, b in zip(python[0], compiled[0]))
    heading_error = max(abs(wrap_deg(a - b)) for a, b in zip(python[1], compiled[1]))
    assert depth_error <= 1e-12 and heading_error <= 1e-10, (depth_error, heading_error)
    assert compiled == python  # in fact the same floats
    assert max(python[0]) - min(python[0]) > 2.0  # the vehicle did fly the depth steps


def test_two_vehicles_on_one_library_share_no_state(core):
    # two vehicles, different coefficients and events, interleaved on the same code
    other = DisturbanceParameters(buoyancy_events=((3.0, -0.8),), current_speed=0.2)
    twins = [(SixDofVehicle(coefficients=c, initial_depth=8.0, disturbances=d, core=core),
              SixDofVehicle(coefficients=c, initial_depth=8.0, disturbances=d))
             for c, d in ((CALIBRATED, WAVES_AND_CURRENT), (TABLE_A2_1, other))]
    for k in range(150):
        for compiled, python in twins:
            for vehicle in (compiled, python):
                vehicle.advance(k * T, T, 2.0 * math.sin(0.1 * k), 1.5, 1.0)
    for compiled, python in twins:
        assert compiled.state == python.state
    assert twins[0][0].state != twins[1][0].state


def test_a_pickled_vehicle_keeps_its_compiled_core_and_its_floats(core):
    vehicle = SixDofVehicle(initial_depth=6.0, disturbances=WAVES_AND_CURRENT, core=core,
                            vertical=ThrusterParameters(time_constant=0.4))
    for k in range(20):
        vehicle.advance(k * T, T, 1.0, 2.0, 1.0)
    restored = pickle.loads(pickle.dumps(vehicle))
    assert restored.core is core  # the library is opened once per process
    for k in range(20, 60):
        for each in (vehicle, restored):
            each.advance(k * T, T, -1.0, 1.0, 2.0)
    assert restored.state == vehicle.state and restored.thrust_actual == vehicle.thrust_actual


def test_a_nan_reaching_the_core_gives_the_same_non_finite_state_as_python(core):
    # The plant slave refuses a NaN input before it reaches a core, and the thruster
    # maps a NaN command to no thrust in both; a NaN state (a diverged vehicle)
    # propagates in C as in Python, so the slave's finiteness check fires for both.
    python, compiled = SixDofVehicle(initial_depth=5.0), SixDofVehicle(initial_depth=5.0, core=core)
    for vehicle in (python, compiled):
        vehicle.advance(0.0, T, math.nan, 1.0, 1.0)
    assert compiled.state == python.state and compiled.thrust_actual[0] == 0.0
    for vehicle in (python, compiled):
        vehicle.state[2] = math.nan  # w
        vehicle.advance(T, T, 1.0, 1.0, 1.0)
    assert [math.isnan(x) for x in compiled.state] == [math.isnan(x) for x in python.state]
    assert math.isnan(compiled.depth)


def test_the_generated_c_compiles_without_a_warning(tmp_path):
    compiler = shutil.which("cc")
    if compiler is None:
        pytest.skip("no C compiler")
    source = tmp_path / "core.c"
    source.write_text(sixdof_c.c_source())
    completed = subprocess.run([compiler, "-c", "-std=c99", "-Wall", "-Wextra", "-Werror",
                                *sixdof_c.C_FLAGS, "-o", str(tmp_path / "core.o"), str(source)],
                               capture_output=True, text=True)
    assert completed.returncode == 0, completed.stderr


def test_the_library_names_what_it_reads(core):
    assert core.coefficient_names == sixdof_c.COEFFICIENTS
    assert set(core.coefficient_names) <= set(rhs_values(TABLE_A2_1, (0.0, 0.0)))
    assert core.input_names[:len(VARYING)] == VARYING
    assert {"dt", "constants_v", "self._buoyancy", "depth_quantization"} <= set(core.input_names)
    assert dict(core.input_layout)["constants_v"] == 7  # static_thrust_constants' length
    assert core.output_names[:4] == ("tv0", "tp0", "ts0", "depth")
    assert core.carried_names[:12] == ("u", "v", "w", "p", "q", "r", "n", "e", "d", "phi",
                                       "theta", "psi")


def test_a_missing_or_foreign_library_is_refused_with_its_path(tmp_path):
    with pytest.raises(CoreUnavailable, match="no compiled core at .*missing.so"):
        CompiledCore(tmp_path / "missing.so")
    (tmp_path / "junk.so").write_text("not a library")
    with pytest.raises(CoreUnavailable, match="junk.so is not a loadable six-dof core"):
        CompiledCore(tmp_path / "junk.so")
    # the source tree ships no library: the plant runs the Python core there
    core, reason = default_core()
    assert core is None and "no compiled core at" in reason


def test_a_coefficient_the_python_core_lacks_is_named(core):
    values = rhs_values(CALIBRATED, (0.0, 0.0))
    del values["m_uw"]
    with pytest.raises(CoreUnavailable, match=r"\['m_uw'\].*rebuild the FMU"):
        core.bind(values, ())


def test_replaced_coefficients_change_the_compiled_vehicle_as_the_python_one(core):
    heavier = replace(CALIBRATED, net_buoyancy=-1.0, M_ww=-0.2, y_g=0.01)
    python = SixDofVehicle(coefficients=heavier, initial_depth=2.0)
    compiled = SixDofVehicle(coefficients=heavier, initial_depth=2.0, core=core)
    for vehicle in (python, compiled):
        for k in range(100):
            vehicle.advance(k * T, T, 0.0, 1.0, 1.0)
    assert compiled.state == python.state and compiled.depth > 3.0  # it sank
