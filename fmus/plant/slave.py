"""SeaSquirtPlant: the FMI face of the Sea Squirt plant (six-dof or reduced model).

A thin adapter: FMI parameters are validated and turned into the algorithm
objects of this package (:mod:`.sixdof`, :mod:`.reduced_vehicle`,
:mod:`.thrusters`, :mod:`.sensors`, :mod:`.disturbances`); ``doStep`` advances
them over [t, t+h) with the commanded thrusts held and copies the results to
the output variables. See readme.md for the timing of the discrete reduced
model and of the sensors when h is not T.
"""

from dataclasses import fields, replace
import math

import numpy as np
from pythonfmu.enums import Fmi2Status, Fmi2Variability

from ..common.fmi import SlaveBase
from ..common.parameters import Choice, Column, Parameter, Table
from ..common.ports import PLANT_INPUTS, PLANT_OUTPUTS
from ..common.reduced_model import DEPTH_IDENTIFIED, HEADING_NOMINAL, ReducedParameters
from .compiled_core import default_core
from .disturbances import DisturbanceParameters, parse_buoyancy_events
from .reduced_vehicle import ReducedVehicle
from .sensors import SensorParameters, SensorSuite
from .sixdof import (COEFFICIENT_SETS, DEFAULT_COEFFICIENT_SET, DEFAULT_INTERNAL_STEP,
                     TABLE_A2_1, SixDofVehicle)
from .sixdof_coefficients import OVERRIDE_LIMIT, SixDofCoefficients, parse_overrides
from .thrusters import MAX_THRUST, ThrusterParameters

__all__ = ["SeaSquirtPlant", "PARAMETERS"]

MODELS = ("sixdof", "reduced")
TIME_TOLERANCE = 1e-6  # [-] fraction of T within which a time counts as a sample instant
ACCELEROMETER_STREAM = 1  # [-] second entropy word of the accelerometer's generator
NOMINAL_VOLTAGE = 22.0  # [V] two 12-cell silver-zinc packs in parallel (Section 2.1.2)

DYNAMICS = Choice("Dynamics", MODELS, ("six degrees of freedom, Appendix 2",
                                       "eqs. 2.2.2 and 6.2.1, discrete at T"))
COEFFICIENT_SET = Choice("CoefficientSet", tuple(COEFFICIENT_SETS))
# mass, weight and net_buoyancy are parameters of their own
COEFFICIENT = Choice("SixDofCoefficient", tuple(
    f.name for f in fields(SixDofCoefficients)
    if f.name not in ("mass", "weight", "net_buoyancy")))

# Bounds are physical ranges, inclusive: wide enough for any study of this 80 lb
# vehicle, narrow enough that no accepted value overflows the six-dof state; a
# value outside is refused at the set, logged with its name (fmi2Error).
PARAMETERS = (
    Parameter("dynamics", "sixdof",
              "Plant model: sixdof (Appendix 2) or reduced (eqs. 2.2.2, 6.2.1)",
              choices=DYNAMICS, renamed_from=("model",)),
    Parameter("sample_time", 0.2,
              "Sampling period T: sensors sample and the reduced model steps at k T",
              unit="s", bounds=(1e-3, 10.0), valid="> 0"),
    Parameter("seed", 0, "Seed of the sensor-noise random generator", valid=">= 0"),
    Parameter("internal_step", DEFAULT_INTERNAL_STEP,
              "Fixed RK4 step of the six-dof model; the default T/8 keeps the depth and heading "
              "within 1/1000 of an A/D count (readme)",
              unit="s", bounds=(1e-4, 1.0), valid="> 0"),
    Parameter("compiled_core", True,
              "Six-dof model: run the RK4 steps in C, compiled by the build from the Python core's "
              "own equations, with the same floats (readme, Compiled core); false, or an FMU built "
              "without a C compiler: the Python core"),
    Parameter("mass", TABLE_A2_1.mass,
              "Rigid-body mass; default W/g (Table A2.1 prints 1.97, see readme)",
              unit="slug", bounds=(0.1, 100.0), valid="> 0"),
    Parameter("weight", TABLE_A2_1.weight,
              "Weight W",
              unit="lbf", bounds=(1.0, 2000.0), valid="> 0"),
    Parameter("net_buoyancy", TABLE_A2_1.net_buoyancy,
              "Net buoyancy B - W of the six-dof model, > 0 rises",
              unit="lbf", bounds=(-50.0, 50.0)),
    Parameter("coefficient_set", DEFAULT_COEFFICIENT_SET,
              "Six-dof vehicle: calibrated (Table A2.1 with M_uw = 0.29, N_uv = -0.05, the vehicle "
              "the thesis flew) or table_a2_1 (as printed)",
              choices=COEFFICIENT_SET),
    Parameter("initial_depth", 5.0,
              "Initial depth, positive down",
              unit="ft", bounds=(-5.0, 2000.0), valid="[0, 1000]"),
    Parameter("initial_heading", 0.0,
              "Initial heading",
              unit="deg", bounds=(-1e4, 1e4)),  # [deg] wrapped on use
    Parameter("initial_speed", 0.0,
              "Initial forward speed u (six-dof)",
              unit="ft/s", bounds=(-10.0, 10.0)),  # [ft/s] top speed is about 5
    Parameter("initial_pitch", 0.0,
              "Initial pitch, positive nose up (six-dof)",
              unit="deg", bounds=(-80.0, 80.0)),  # [deg] Euler angles singular at 90
    Parameter("initial_roll", 0.0,
              "Initial roll, positive starboard down (six-dof)",
              unit="deg", bounds=(-80.0, 80.0)),
    Parameter("depth_b1", DEPTH_IDENTIFIED.b1,
              "Reduced depth model b1 of eq. 2.2.2 [ft/lbf]",
              bounds=(-10.0, 10.0)),
    Parameter("depth_a1", DEPTH_IDENTIFIED.a1,
              "Reduced depth model a1 of eq. 2.2.2 [-]",
              bounds=(-10.0, 10.0)),  # reduced model, generous
    Parameter("depth_a2", DEPTH_IDENTIFIED.a2,
              "Reduced depth model a2 of eq. 2.2.2 [s/ft]",
              bounds=(-100.0, 100.0)),  # reduced model, generous
    Parameter("depth_b2", DEPTH_IDENTIFIED.b2,
              "Reduced depth model b2 of eq. 2.2.2 [ft/s/lbf]",
              bounds=(-10.0, 10.0)),
    Parameter("depth_c", DEPTH_IDENTIFIED.c,
              "Reduced depth model bias c = W - B of eq. 2.2.2",
              unit="lbf", bounds=(-50.0, 50.0)),
    Parameter("heading_b1", HEADING_NOMINAL.b1,
              "Reduced heading model hb1 of eq. 6.2.1 [deg/lbf]",
              bounds=(-100.0, 100.0)),
    Parameter("heading_a1", HEADING_NOMINAL.a1,
              "Reduced heading model ha1 of eq. 6.2.1 [-]",
              bounds=(-10.0, 10.0)),
    Parameter("heading_a2", HEADING_NOMINAL.a2,
              "Reduced heading model ha2 of eq. 6.2.1 [s/deg]",
              bounds=(-100.0, 100.0)),
    Parameter("heading_b2", HEADING_NOMINAL.b2,
              "Reduced heading model hb2 of eq. 6.2.1 [deg/s/lbf]",
              bounds=(-100.0, 100.0)),
    Parameter("heading_c", HEADING_NOMINAL.c,
              "Reduced heading model bias hc of eq. 6.2.1",
              unit="lbf", bounds=(-50.0, 50.0)),
    Parameter("reduced_depth_quantization", 0.05,
              "Depth A/D step of the reduced model (Section 4.1)",
              unit="ft", bounds=(0.0, 60.0), valid="> 0"),
    Parameter("max_thrust", MAX_THRUST,
              "Saturation of each thruster at full duty",
              unit="lbf", bounds=(0.0, 100.0), valid="> 0"),
    Parameter("thruster_dead_zone_forward", 0.5,
              "True forward dead-zone edge of each thruster (drive, Fig. 2.2)",
              unit="lbf", bounds=(0.0, 20.0), valid=">= 0"),
    Parameter("thruster_dead_zone_reverse", 0.5,
              "True reverse dead-zone edge of each thruster, magnitude",
              unit="lbf", bounds=(0.0, 20.0), valid=">= 0"),
    Parameter("vertical_forward_setpoint_error", 0.0,
              "Vertical thruster forward set-point error (6.1.1: 1.8)",
              unit="lbf", bounds=(-20.0, 20.0)),
    Parameter("vertical_reverse_setpoint_error", 0.0,
              "Vertical thruster reverse set-point error",
              unit="lbf", bounds=(-20.0, 20.0)),
    Parameter("port_forward_setpoint_error", 0.0,
              "Port thruster forward set-point error (6.2.2: 0.5 mismatch)",
              unit="lbf", bounds=(-20.0, 20.0)),
    Parameter("port_reverse_setpoint_error", 0.0,
              "Port thruster reverse set-point error",
              unit="lbf", bounds=(-20.0, 20.0)),
    Parameter("starboard_forward_setpoint_error", 0.0,
              "Starboard thruster forward set-point error",
              unit="lbf", bounds=(-20.0, 20.0)),
    Parameter("starboard_reverse_setpoint_error", 0.0,
              "Starboard thruster reverse set-point error",
              unit="lbf", bounds=(-20.0, 20.0)),
    Parameter("battery_voltage", NOMINAL_VOLTAGE,
              "Thruster battery voltage; thrust scales with (V/V_nominal)^2",
              unit="V", bounds=(0.1, 100.0), valid="> 0"),
    Parameter("battery_voltage_nominal", NOMINAL_VOLTAGE,
              "Voltage the thruster driver is calibrated for",
              unit="V", bounds=(0.1, 100.0), valid="> 0"),
    Parameter("thrust_time_constant", 0.0,
              "First-order thrust lag of every thruster, 0 = none (six-dof)",
              unit="s", bounds=(0.0, 100.0), valid=">= 0"),
    Parameter("depth_gauge_range", 60.0,
              "Depth gauge full scale (reading clipped to [0, range])",
              unit="ft", bounds=(0.0, 1e4), valid="> 0"),
    Parameter("depth_quantization", 60.0 / 1023.0,
              "Depth A/D step of the six-dof model (10 bits over 60 ft)",
              unit="ft", bounds=(0.0, 60.0), valid="> 0"),
    Parameter("depth_noise_std", 0.0,
              "Depth sensor noise STANDARD DEVIATION, added before quantization",
              unit="ft", bounds=(0.0, 100.0), valid=">= 0"),
    Parameter("heading_quantization", 360.0 / 1024.0,
              "Compass quantization step",
              unit="deg", bounds=(0.0, 90.0), valid="> 0"),
    Parameter("heading_noise_std", 0.0,
              "Compass noise standard deviation",
              unit="deg", bounds=(0.0, 180.0), valid=">= 0"),
    Parameter("attitude_quantization", 90.0 / 1023.0,
              "Pitch and roll sensor quantization step",
              unit="deg", bounds=(0.0, 90.0), valid="> 0"),
    Parameter("pitch_noise_std", 0.0,
              "Pitch sensor noise standard deviation",
              unit="deg", bounds=(0.0, 90.0), valid=">= 0"),
    Parameter("roll_noise_std", 0.0,
              "Roll sensor noise standard deviation",
              unit="deg", bounds=(0.0, 90.0), valid=">= 0"),
    Parameter("yaw_rate_quantization", 200.0 / 1023.0,
              "Yaw-rate gyro quantization step",
              unit="deg/s", bounds=(0.0, 1000.0), valid="> 0"),
    Parameter("yaw_rate_noise_std", 0.0,
              "Yaw-rate gyro noise standard deviation",
              unit="deg/s", bounds=(0.0, 1000.0), valid=">= 0"),
    Parameter("yaw_rate_bias", 0.0,
              "Initial yaw-rate gyro bias",
              unit="deg/s", bounds=(-1000.0, 1000.0)),
    Parameter("yaw_rate_drift", 0.0,
              "Gyro bias random-walk intensity [deg/s/sqrt(s)]",
              bounds=(0.0, 100.0), valid=">= 0"),
    Parameter("accelerometer_noise_std", 0.0,
              "Vertical accelerometer (beyond Table 2.1): noise standard deviation of one "
              "interval's mean acceleration",
              unit="ft/s2", bounds=(0.0, 1000.0), valid=">= 0"),
    Parameter("accelerometer_bias", 0.0,
              "Vertical accelerometer: initial bias, positive down",
              unit="ft/s2", bounds=(-1000.0, 1000.0)),
    Parameter("accelerometer_bias_drift", 0.0,
              "Vertical accelerometer: bias random-walk intensity [ft/s^2/sqrt(s)]",
              bounds=(0.0, 100.0), valid=">= 0"),
    Parameter("thrust_disturbance_amplitude", 0.0,
              "Sinusoidal vertical force disturbance amplitude (4.2.2: 1)",
              unit="lbf", bounds=(0.0, 50.0)),
    Parameter("thrust_disturbance_period", 20.0,
              "Period of the sinusoidal thrust disturbance",
              unit="s", bounds=(0.0, 1e6), valid="> 0"),
    Parameter("current_speed", 0.0,
              "Horizontal current speed (six-dof)",
              unit="ft/s", bounds=(0.0, 20.0), valid=">= 0"),
    Parameter("current_direction", 0.0,
              "Direction the current flows towards, clockwise from north",
              unit="deg", bounds=(-1e4, 1e4)),
    Parameter("yaw_torque_disturbance", 0.0,
              "Constant cross-flow yaw moment, positive clockwise",
              unit="ft.lbf", bounds=(-50.0, 50.0)),
)


def _events(text, parameter):
    return list(parse_buoyancy_events(text, parameter))


def _overrides(text, parameter):
    return list(parse_overrides(text, parameter).items())


BUOYANCY_EVENTS = Table(
    "buoyancy_events", "Net-buoyancy step changes (time, change of B - W) [s, lbf], cumulative",
    columns=(Column("time", "s", bounds=(0.0, None)), Column("change", "lbf")),
    parse=_events, max_rows=16, text_form="'t1:dB1; t2:dB2'")
COEFFICIENT_OVERRIDES = Table(
    "coefficient_overrides", "Six-dof coefficients (SixDofCoefficients names) set on top "
    "of coefficient_set", columns=(Column("name", choices=COEFFICIENT),
                                   Column("value", bounds=(-OVERRIDE_LIMIT, OVERRIDE_LIMIT))),
    parse=_overrides, max_rows=32, text_form="'Z_ww=-3.2; M_uq=-0.4'")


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
            instant = min(self.start_time + index * self.sample_time, stop)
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

    def _copy_true_outputs(self):
        vehicle = self.vehicle
        (depth, depth_rate, heading, yaw_rate, pitch, roll, surge_speed, north,
         east) = vehicle.true_outputs()
        # A diverged state (an extreme but accepted parameter set) must never
        # reach an output: fail the step, keep the last finite outputs.
        if not (math.isfinite(depth) and math.isfinite(heading)
                and math.isfinite(yaw_rate) and math.isfinite(depth_rate)):
            raise FloatingPointError(
                f"the {self.dynamics} vehicle state is no longer finite (depth {depth!r}, "
                f"heading {heading!r}); the parameters drive it out of range")
        self.depth = depth
        self.depth_rate = depth_rate
        self.heading = heading
        self.yaw_rate = yaw_rate
        self.pitch = pitch
        self.roll = roll
        self.surge_speed = surge_speed
        self.north = north
        self.east = east
        (self.thrust_vertical_actual, self.thrust_port_actual,
         self.thrust_starboard_actual) = vehicle.thrust_actual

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
