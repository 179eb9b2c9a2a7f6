"""SeaSquirtPlant's parameters and tables: the one declaration of each (common/parameters.py).

The slave (:mod:`.slave`) lists them as its ``parameters`` and ``tables``; the
FMI variables, their checks, the readme's parameter table and the master's
``--set`` checking all come from here.
"""

from dataclasses import fields

from ..common.parameters import Choice, Column, Parameter, Table
from ..common.reduced_model import DEPTH_IDENTIFIED, HEADING_NOMINAL
from .disturbances import parse_buoyancy_events
from .sixdof import COEFFICIENT_SETS, DEFAULT_COEFFICIENT_SET, DEFAULT_INTERNAL_STEP, TABLE_A2_1
from .sixdof_coefficients import OVERRIDE_LIMIT, SixDofCoefficients, parse_overrides
from .thrusters import MAX_THRUST

__all__ = ["MODELS", "PARAMETERS", "COEFFICIENT", "BUOYANCY_EVENTS", "COEFFICIENT_OVERRIDES"]

MODELS = ("sixdof", "reduced")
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
              "Six-dof model: run each sample's thrust map, RK4 steps, true outputs and sensor "
              "quantization in C, compiled by the build from the Python core's own code, with "
              "the same floats (readme, Compiled core); false, or an FMU built "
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
