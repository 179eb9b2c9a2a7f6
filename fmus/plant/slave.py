"""SeaSquirtPlant: the FMI face of the Sea Squirt plant (six-dof or reduced model).

A thin adapter: FMI parameters are validated and turned into the algorithm
objects of this package (:mod:`.sixdof`, :mod:`.reduced_vehicle`,
:mod:`.thrusters`, :mod:`.sensors`, :mod:`.disturbances`); ``doStep`` advances
them over [t, t+h) with the commanded thrusts held and copies the results to
the output variables. See readme.md for the timing of the discrete reduced
model and of the sensors when h is not T.
"""

from dataclasses import replace
import math

import numpy as np
from pythonfmu.enums import Fmi2Status, Fmi2Variability

from ..common.fmi import SlaveBase
from ..common.ports import PLANT_INPUTS, PLANT_OUTPUTS
from ..common.reduced_model import ReducedParameters
from .compiled_core import default_core
from .declarations import BUOYANCY_EVENTS, COEFFICIENT, COEFFICIENT_OVERRIDES, PARAMETERS
from .disturbances import DisturbanceParameters
from .reduced_vehicle import ReducedVehicle
from .sensors import SensorParameters, SensorSuite
from .sixdof import COEFFICIENT_SETS, SixDofVehicle
from .thrusters import ThrusterParameters

__all__ = ["SeaSquirtPlant", "PARAMETERS"]

TIME_TOLERANCE = 1e-6  # [-] fraction of T within which a time counts as a sample instant
ACCELEROMETER_STREAM = 1  # [-] second entropy word of the accelerometer's generator


class SeaSquirtPlant(SlaveBase):
    """The Sea Squirt AUV: thrusters, vehicle dynamics, sensors, disturbances."""

    description = ("Sea Squirt AUV plant (Clauberg 1991): six-degree-of-freedom equations of "
                   "motion or the reduced eqs. 2.2.2/6.2.1, thrusters, sensors, disturbances. "
                   "Default vehicle: the one the thesis flew, Table A2.1 with the Munk moments "
                   "calibrated (M_uw = 0.29, N_uv = -0.05); coefficient_set = 'table_a2_1' "
                   "gives the table as printed. Needs numpy in the host Python.")
    input_variability = Fmi2Variability.continuous
    output_variability = Fmi2Variability.continuous

    parameters = PARAMETERS
    tables = (COEFFICIENT_OVERRIDES, BUOYANCY_EVENTS)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare_parameters()
        self.add_ports(PLANT_INPUTS, "input")
        self.add_ports(PLANT_OUTPUTS, "output")
        self.start_time = 0.0  # [s] from fmi2SetupExperiment
        self.vehicle = None
        self.sensor_suite = None
        self.rng = None
        self.latched_index = None  # reduced model: sample whose input is latched
        self.latched_command = (0.0, 0.0, 0.0)  # [lbf] T_v, T_p, T_s at that sample
        self.read_in_core = False  # six-dof, compiled: _advance_and_sample

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self.start_time = float(start_time)

    # -- parameters -> algorithm objects ---------------------------------------
    def _thruster(self, prefix):
        parameters = ThrusterParameters(
            max_thrust=self.max_thrust,
            dead_zone_forward=self.thruster_dead_zone_forward,
            dead_zone_reverse=self.thruster_dead_zone_reverse,
            forward_setpoint_error=getattr(self, f"{prefix}_forward_setpoint_error"),
            reverse_setpoint_error=getattr(self, f"{prefix}_reverse_setpoint_error"),
            voltage_scale=(self.battery_voltage / self.battery_voltage_nominal) ** 2,
            time_constant=self.thrust_time_constant)
        parameters.validate(f"{prefix} thruster:")
        return parameters

    def initialize(self):
        events = tuple(sorted(self.table_rows(BUOYANCY_EVENTS)))
        disturbances = DisturbanceParameters(
            thrust_amplitude=self.thrust_disturbance_amplitude,
            thrust_period=self.thrust_disturbance_period,
            current_speed=self.current_speed,
            current_direction=self.current_direction,
            yaw_torque=self.yaw_torque_disturbance,
            buoyancy_events=events)
        disturbances.validate()
        thrusters = dict(vertical=self._thruster("vertical"), port=self._thruster("port"),
                         starboard=self._thruster("starboard"))
        sensor_parameters = SensorParameters(
            depth_range=self.depth_gauge_range,
            depth_quantization=(self.depth_quantization if self.dynamics == "sixdof"
                                else self.reduced_depth_quantization),
            depth_noise_std=self.depth_noise_std,
            heading_quantization=self.heading_quantization,
            heading_noise_std=self.heading_noise_std,
            attitude_quantization=self.attitude_quantization,
            pitch_noise_std=self.pitch_noise_std,
            roll_noise_std=self.roll_noise_std,
            yaw_rate_quantization=self.yaw_rate_quantization,
            yaw_rate_noise_std=self.yaw_rate_noise_std,
            yaw_rate_bias=self.yaw_rate_bias,
            yaw_rate_drift=self.yaw_rate_drift,
            accelerometer_noise_std=self.accelerometer_noise_std,
            accelerometer_bias=self.accelerometer_bias,
            accelerometer_bias_drift=self.accelerometer_bias_drift)
        sensor_parameters.validate()
        if self.dynamics == "reduced":
            depth = ReducedParameters(self.depth_b1, self.depth_a1, self.depth_a2,
                                      self.depth_b2, self.depth_c)
            heading = ReducedParameters(self.heading_b1, self.heading_a1, self.heading_a2,
                                        self.heading_b2, self.heading_c)
            self.vehicle = ReducedVehicle(depth, heading, self.sample_time,
                                          self.initial_depth, self.initial_heading,
                                          disturbances=disturbances, **thrusters)
        else:
            self.vehicle = self._build_sixdof(disturbances, thrusters)
        self.rng = np.random.default_rng(self.seed)
        # its own stream: the other sensors read the same with it on or off
        accelerometer_rng = np.random.default_rng((self.seed, ACCELEROMETER_STREAM))
        self.sensor_suite = SensorSuite(sensor_parameters, self.rng, self.sample_time,
                                        accelerometer_rng)
        self.latched_index = None
        self.latched_command = (0.0, 0.0, 0.0)
        # a compiled core reads the sensors in the same call as it advances
        self.read_in_core = self.dynamics == "sixdof" and self.vehicle.core is not None
        if self.read_in_core:
            self.vehicle.bind_sensors(self.sensor_suite.reading_constants)
        self._copy_true_outputs()
        self._sample_sensors()

    def _build_sixdof(self, disturbances, thrusters):
        rows = self.table_rows(COEFFICIENT_OVERRIDES)
        if not self.coefficient_overrides:
            self._check_distinct_overrides(rows)
        coefficients = replace(COEFFICIENT_SETS[self.coefficient_set], mass=self.mass,
                               weight=self.weight, net_buoyancy=self.net_buoyancy)
        coefficients = replace(coefficients, **dict(rows))
        # as the host gave them: the text, or the numeric form's rows
        overrides = self.coefficient_overrides or rows
        try:
            coefficients.validate()
        except ValueError as error:
            raise ValueError(f"{error} (parameters mass = {self.mass!r}, weight = "
                             f"{self.weight!r}, net_buoyancy = {self.net_buoyancy!r}, "
                             f"coefficient_set = {self.coefficient_set!r}, "
                             f"coefficient_overrides = {overrides!r})") from None
        return SixDofVehicle(coefficients, self.internal_step, disturbances=disturbances,
                             initial_depth=self.initial_depth,
                             initial_heading=self.initial_heading,
                             initial_speed=self.initial_speed,
                             initial_pitch=self.initial_pitch,
                             initial_roll=self.initial_roll, core=self._core(), **thrusters)

    @staticmethod
    def _check_distinct_overrides(rows):
        """The numeric form names each coefficient once (a host that could not set the
        names would otherwise override the first item, silently, several times)."""
        first = {}
        for row, (name, _) in enumerate(rows, start=1):
            if name in first:
                cell = COEFFICIENT_OVERRIDES.cell_name
                raise ValueError(f"parameter {cell(row, 1)} = {COEFFICIENT.value(name)} "
                                 f"({name}) repeats {cell(first[name], 1)}: each of the "
                                 f"coefficient_overrides_rows = {len(rows)} rows needs its own "
                                 f"coefficient")
            first[name] = row

    def _core(self):
        """The compiled core unless compiled_core is false or the FMU carries none; logged."""
        if not self.compiled_core:
            self.log(f"{self.instance_name}: six-dof core: Python (compiled_core = false)")
            return None
        core, reason = default_core(self.resources)
        if core is None:
            self.log(f"{self.instance_name}: compiled_core = true, but {reason} (an FMU built "
                     f"without a C compiler has none): the six-dof model runs its Python core, "
                     f"same results, slower", Fmi2Status.warning)
            return None
        self.log(f"{self.instance_name}: six-dof core: compiled C ({core.path.name})")
        return core

    # -- stepping ---------------------------------------------------------------
    def step(self, current_time, step_size):
        period = self.sample_time
        begin = (current_time - self.start_time) / period
        end = (current_time + step_size - self.start_time) / period
        first = math.ceil(begin - TIME_TOLERANCE)
        last = math.floor(end + TIME_TOLERANCE)
        command = (self.thrust_vertical, self.thrust_port, self.thrust_starboard)
        if self.dynamics == "reduced":
            # its state changes only at a sample, where _step_reduced copies it
            self._step_reduced(first, last, end, command)
        elif not self._step_sixdof(current_time, step_size, first, last, begin, command):
            self._copy_true_outputs()

    def _step_reduced(self, first, last, end, command):
        """Latch the input at each k T in [t, t+h); update the state at (k+1) T <= t+h."""
        for index in range(first, last + 1):
            if self.latched_index == index - 1:
                self.vehicle.sample_step(self.start_time + (index - 1) * self.sample_time,
                                         *self.latched_command)
                self.latched_index = None
                self._copy_true_outputs()
                self._sample_sensors()
            if index < end - TIME_TOLERANCE:
                self.latched_index = index
                self.latched_command = command
        self.thrust_vertical_held = self.latched_command[0]
        self.thrust_differential_held = self.latched_command[1] - self.latched_command[2]

    def _step_sixdof(self, current_time, step_size, first, last, begin, command):
        """Integrate continuously; sample the sensors at each k T in (t, t+h].

        Returns whether the true outputs already hold the state at t + h (the last
        sample instant was the end of the step, as with h = T), so they need no copy.
        """
        time = current_time
        stop = current_time + step_size
        copied = False
        for index in range(first, last + 1):
            if index <= begin + TIME_TOLERANCE:
                continue  # sampled at the end of the previous step
            instant = self.start_time + index * self.sample_time
            if stop < instant:  # min(instant, stop), without builtin min's cost per step
                instant = stop
            if instant > time and self.read_in_core:
                self._advance_and_sample(time, instant - time, command)
                time = instant
            else:
                if instant > time:
                    self.vehicle.advance(time, instant - time, *command)
                    time = instant
                self._copy_true_outputs()
                self._sample_sensors()
            copied = True
        if stop > time + TIME_TOLERANCE * self.sample_time:
            self.vehicle.advance(time, stop - time, *command)
            copied = False
        self.thrust_vertical_held = command[0]
        self.thrust_differential_held = command[1] - command[2]
        return copied

    def _advance_and_sample(self, time, duration, command):
        """``vehicle.advance``, :meth:`_copy_true_outputs` and :meth:`_sample_sensors` with
        the sensors' arithmetic in the compiled core's one call: the same floats, the
        same draws in the same order (only they, and the copies, stay in Python)."""
        sensors = self.sensor_suite
        draws = sensors.next_draws()
        outputs = self.vehicle.advance_and_read(time, duration, *command, sensors.gyro_bias,
                                                draws[:5])
        depth, depth_rate, heading, yaw_rate, pitch, roll = outputs[:6]
        if not math.isfinite(depth + depth_rate + heading + yaw_rate + pitch + roll):
            # rare: the Python copies say which, or read the sensors as ever
            sensors.unread_draws()
            self._copy_true_outputs()
            self._sample_sensors()
            return
        self._hold_true_outputs(outputs[:9])
        measured = outputs[9:]
        sensors.record(measured, draws[5], depth_rate)
        (self.depth_measured, self.heading_measured, self.pitch_measured, self.roll_measured,
         self.yaw_rate_measured) = measured
        self.vertical_acceleration_measured = sensors.vertical_acceleration

    def _copy_true_outputs(self):
        values = self.vehicle.true_outputs()
        depth, depth_rate, heading, yaw_rate = values[:4]
        # A diverged state (an extreme but accepted parameter set) must never
        # reach an output: fail the step, keep the last finite outputs.
        if not (math.isfinite(depth) and math.isfinite(heading)
                and math.isfinite(yaw_rate) and math.isfinite(depth_rate)):
            raise FloatingPointError(
                f"the {self.dynamics} vehicle state is no longer finite (depth {depth!r}, "
                f"heading {heading!r}); the parameters drive it out of range")
        self._hold_true_outputs(values)

    def _hold_true_outputs(self, values):
        """The true outputs: ``vehicle.true_outputs()``'s values and the actual thrusts."""
        (self.depth, self.depth_rate, self.heading, self.yaw_rate, self.pitch, self.roll,
         self.surge_speed, self.north, self.east) = values
        (self.thrust_vertical_actual, self.thrust_port_actual,
         self.thrust_starboard_actual) = self.vehicle.thrust_actual

    def _sample_sensors(self):
        sensors = self.sensor_suite
        sensors.sample(self.depth, self.heading, self.pitch, self.roll, self.yaw_rate,
                       self.depth_rate)
        self.depth_measured = sensors.depth
        self.heading_measured = sensors.heading
        self.pitch_measured = sensors.pitch
        self.roll_measured = sensors.roll
        self.yaw_rate_measured = sensors.yaw_rate
        self.vertical_acceleration_measured = sensors.vertical_acceleration
