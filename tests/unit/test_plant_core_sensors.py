"""The compiled core's one call against the Python it replaces: thrust map, RK4, outputs, sensors.

``SixDofVehicle.advance_and_read`` runs in C what the plant's Python path does
with ``advance``, ``true_outputs`` and ``SensorSuite.sample``: the thrust map
(dead zone, set-point errors, saturation, voltage), the RK4 steps, the true
outputs (depth rate, heading wrap, degrees) and the sensors' deterministic part
(noise scaling, gauge clip, quantization, compass wrap). The draws and the
random walks stay in Python. The claim tested: the same floats, bit for bit,
over a mission flown with noise and gyro drift on.
"""

import ast
import ctypes
import math
import pickle
import random

import numpy as np
import pytest

from seasquirt.fmu_runtime import compile_library, library_identity
from seasquirt_fmus.common.angles import wrap_deg
from seasquirt_fmus.plant import sixdof_c
from seasquirt_fmus.plant.c_translation import Call, function_to_c
from seasquirt_fmus.plant.disturbances import DisturbanceParameters
from seasquirt_fmus.plant.sensors import SensorParameters, SensorSuite
from seasquirt_fmus.plant.sixdof import CALIBRATED, TABLE_A2_1, SixDofVehicle
from seasquirt_fmus.plant.thrusters import ThrusterParameters

from .test_plant_compiled_core import (CRUISE, SCHEDULE, WAVES_AND_CURRENT, bits,  # noqa: F401
                                       core)
from tests.support import T

NOISY = SensorParameters(depth_noise_std=0.1, heading_noise_std=0.5, pitch_noise_std=0.2,
                         roll_noise_std=0.2, yaw_rate_noise_std=0.3, yaw_rate_bias=0.4,
                         yaw_rate_drift=0.05)
# dead zones, set-point errors both ways, a weak battery, one lagged thruster
THRUSTERS = dict(vertical=ThrusterParameters(forward_setpoint_error=1.8, time_constant=0.3),
                 port=ThrusterParameters(reverse_setpoint_error=-0.4, voltage_scale=0.8),
                 starboard=ThrusterParameters(forward_setpoint_error=0.5, max_thrust=5.0))


class Python:
    """The plant's Python path: advance, true outputs, then the sensors."""

    def __init__(self, vehicle, sensors):
        self.vehicle, self.sensors = vehicle, sensors

    def step(self, time, duration, thrusts):
        self.vehicle.advance(time, duration, *thrusts)
        true = self.vehicle.true_outputs()
        depth, depth_rate, heading, yaw_rate, pitch, roll = true[:6]
        self.sensors.sample(depth, heading, pitch, roll, yaw_rate, depth_rate)
        s = self.sensors
        return true + (s.depth, s.heading, s.pitch, s.roll, s.yaw_rate)


class Compiled(Python):
    """The compiled path: one call, the draws and the random walks in Python."""

    def __init__(self, vehicle, sensors):
        super().__init__(vehicle, sensors)
        vehicle.bind_sensors(sensors.reading_constants)

    def step(self, time, duration, thrusts):
        draws = self.sensors.next_draws()
        outputs = self.vehicle.advance_and_read(time, duration, *thrusts,
                                                self.sensors.gyro_bias, draws[:5])
        self.sensors.record(outputs[9:], draws[5], outputs[1])
        return outputs


def fly(path, *, steps=round(480.0 / T)):
    """Every output of a PD flight of the autonomous schedule; the commands feed back."""
    rows = []
    for k in range(steps):
        time = k * T
        _, depth_command, heading_command = [row for row in SCHEDULE if row[0] <= time][-1]
        depth, depth_rate, heading, yaw_rate = path.vehicle.true_outputs()[:4]
        vertical = 4.0 * (depth_command - depth) - 6.0 * depth_rate - 0.25
        turn = 0.08 * wrap_deg(heading_command - heading) - 0.05 * yaw_rate
        vertical, turn = (max(-8.0, min(8.0, x)) for x in (vertical, turn))  # past saturation
        rows.append(path.step(time, T, (vertical, CRUISE + 0.5 * turn, CRUISE - 0.5 * turn)))
        rows[-1] += path.vehicle.thrust_actual + (path.sensors.gyro_bias,)
    return rows


def pair(core, sensor_parameters, seed=7, **kwargs):
    return [kind(SixDofVehicle(core=c, **kwargs),
                 SensorSuite(sensor_parameters, np.random.default_rng(seed), T))
            for kind, c in ((Python, None), (Compiled, core))]


@pytest.mark.parametrize("coefficients", [CALIBRATED, TABLE_A2_1], ids=["calibrated", "table"])
@pytest.mark.parametrize("sensor_parameters", [SensorParameters(), NOISY],
                         ids=["noiseless", "noisy"])
def test_a_mission_reads_the_same_sensors_and_true_outputs(core, coefficients,
                                                           sensor_parameters):
    python, compiled = pair(core, sensor_parameters, coefficients=coefficients,
                            initial_depth=5.0, disturbances=WAVES_AND_CURRENT, **THRUSTERS)
    expected, got = fly(python), fly(compiled)
    depth_error = max(abs(a[0] - b[0]) for a, b in zip(expected, got))
    heading_error = max(abs(wrap_deg(a[2] - b[2])) for a, b in zip(expected, got))
    assert depth_error <= 1e-12 and heading_error <= 1e-10, (depth_error, heading_error)
    for k, (row, other) in enumerate(zip(expected, got)):
        assert bits(other) == bits(row), f"step {k}"  # in fact the same floats, signs too
    measured = np.array(expected)[:, 9:14]
    assert np.ptp(measured[:, 0]) > 2.0 and np.ptp(measured[:, 1]) > 90.0  # it flew


def test_random_states_and_commands_read_the_same(core):
    # surfaced, past +-180 deg, astern, commands inside the dead bands and saturated
    generator = random.Random(5)
    for case in range(40):
        python, compiled = pair(core, NOISY, seed=case, initial_depth=0.0, **THRUSTERS)
        state = [generator.uniform(-2.0, 3.0), generator.uniform(-0.5, 0.5),
                 generator.uniform(-1.0, 1.0), *(generator.uniform(-0.5, 0.5) for _ in range(3)),
                 generator.uniform(-50.0, 50.0), generator.uniform(-50.0, 50.0),
                 generator.uniform(-0.4, 70.0), generator.uniform(-0.7, 0.7),
                 generator.uniform(-0.7, 0.7), generator.uniform(-12.0, 12.0)]
        for path in (python, compiled):
            path.vehicle.state = list(state)
        for k in range(5):
            thrusts = tuple(generator.choice((0.0, -0.0, 0.3, -0.3, 1.9, -9.0, 9.0,
                                              generator.uniform(-8.0, 8.0))) for _ in range(3))
            duration = generator.choice((T, 0.05, 0.013))
            rows = [path.step(k * T, duration, thrusts) for path in (python, compiled)]
            assert bits(rows[1]) == bits(rows[0]), (case, k, state, thrusts)
            assert bits(compiled.vehicle.state) == bits(python.vehicle.state)
            assert compiled.vehicle.thrust_actual == python.vehicle.thrust_actual


def test_the_thrust_map_in_c_is_the_python_one_at_its_edges(core):
    # through advance (no sensors): the thrusts it ends with are the static map's
    for command in (0.0, -0.0, 1e-300, -1e-300, 0.5, 1.8, 1.80000001, 6.5, 8.3, 1e9, -1e9,
                    math.inf, -math.inf, math.nan):
        vehicles = [SixDofVehicle(core=c, **THRUSTERS) for c in (None, core)]
        for vehicle in vehicles:
            vehicle.advance(0.0, T, command, command, command)
        assert bits(vehicles[1].thrust_actual) == bits(vehicles[0].thrust_actual), command


def test_a_restored_vehicle_reads_with_its_sensors_bound(core):
    python, compiled = pair(core, NOISY, initial_depth=6.0,
                            disturbances=DisturbanceParameters(buoyancy_events=((4.0, -0.3),)))
    fly(python, steps=40)
    fly(compiled, steps=40)
    restored = Compiled.__new__(Compiled)
    restored.vehicle, restored.sensors = pickle.loads(pickle.dumps(
        (compiled.vehicle, compiled.sensors)))
    assert restored.vehicle.sensor_constants == compiled.sensors.reading_constants
    for k in range(40, 80):
        thrusts = (1.0, 2.0 + math.sin(k), 1.0)
        assert bits(restored.step(k * T, T, thrusts)) == bits(python.step(k * T, T, thrusts))


PYTHON_BUILTINS = '''
def larger(a, b):
    return max(a, b)


def smaller(a, b):
    return min(a, b)


def degrees(x):
    return math.degrees(x)
'''


def test_max_min_and_degrees_in_c_are_pythons(tmp_path):
    # max and min pick the first argument unless the second is strictly beyond it:
    # max(-0.0, 0.0) is -0.0 and max(nan, 1.0) is nan, where C's fmax gives 0.0 and 1.0
    if library_identity() == "none":
        pytest.skip("no C compiler")
    calls = {"max": Call("py_max", arity=2), "min": Call("py_min", arity=2),
             "math.degrees": Call("py_degrees", arity=1)}
    functions = [function_to_c(node, c_name=node.name, calls=calls)
                 for node in ast.parse(PYTHON_BUILTINS).body]
    exports = [f'__attribute__((visibility("default"))) double c_{name}(double a, double b) '
               f'{{ return {name}(a{", b" if name != "degrees" else ""}); }}'
               for name in ("larger", "smaller", "degrees")]
    source = "\n".join(["#include <math.h>", *sixdof_c._python_semantics(), *functions,
                        *exports])
    compiled = compile_library(source, "test-builtins", tmp_path, sixdof_c.C_FLAGS)
    library = ctypes.CDLL(str(compiled.path))
    for name in ("larger", "smaller", "degrees"):
        getattr(library, f"c_{name}").restype = ctypes.c_double
        getattr(library, f"c_{name}").argtypes = (ctypes.c_double, ctypes.c_double)
    values = (0.0, -0.0, 1.0, -1.0, 1e-310, math.inf, -math.inf, math.nan, 0.3, 2.0 ** 60)
    for a in values:
        for b in values:
            assert bits([library.c_larger(a, b)]) == bits([max(a, b)]), (a, b)
            assert bits([library.c_smaller(a, b)]) == bits([min(a, b)]), (a, b)
    generator = random.Random(11)
    for x in values + tuple(generator.uniform(-1e3, 1e3) for _ in range(2000)):
        assert bits([library.c_degrees(x, 0.0)]) == bits([math.degrees(x)]), x
