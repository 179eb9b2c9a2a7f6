"""The port contract of docs/design.md: names, units, types and descriptions.

One table per FMU kind. The slave classes register their variables from these
tables and the orchestrator checks connections against them, so a port is
named in exactly one place.
"""

from dataclasses import dataclass

__all__ = ["Port", "PLANT_INPUTS", "PLANT_OUTPUTS", "ESTIMATOR_INPUTS",
           "ESTIMATOR_OUTPUTS", "CONTROLLER_INPUTS", "CONTROLLER_OUTPUTS",
           "MISSION_OUTPUTS", "ESTIMATOR_TO_CONTROLLER", "by_name"]


@dataclass(frozen=True)
class Port:
    name: str
    unit: str  # "" for dimensionless, Boolean and Integer ports
    description: str
    type: str = "Real"  # Real | Boolean | Integer


def by_name(ports) -> dict:
    return {p.name: p for p in ports}


PLANT_INPUTS = (
    Port("thrust_vertical", "lbf", "Commanded vertical thrust T_v, positive down"),
    Port("thrust_port", "lbf", "Commanded port thrust T_p, positive forward"),
    Port("thrust_starboard", "lbf", "Commanded starboard thrust T_s, positive forward"),
)

PLANT_OUTPUTS = (
    Port("depth_measured", "ft", "Depth gauge reading: 0-60 ft range, A/D quantized, with noise"),
    Port("heading_measured", "deg", "Compass heading in (-180, 180], with noise and quantization"),
    Port("pitch_measured", "deg", "Pitch sensor, positive nose up"),
    Port("roll_measured", "deg", "Roll sensor, positive starboard down"),
    Port("yaw_rate_measured", "deg/s", "Yaw-rate gyro, with drift"),
    Port("depth", "ft", "True depth, positive down"),
    Port("depth_rate", "ft/s", "True depth rate, positive down"),
    Port("heading", "deg", "True heading in (-180, 180], positive clockwise from above"),
    Port("yaw_rate", "deg/s", "True yaw rate, positive clockwise from above"),
    Port("pitch", "deg", "True pitch angle, positive nose up"),
    Port("roll", "deg", "True roll angle, positive starboard down"),
    Port("surge_speed", "ft/s", "True forward speed u"),
    Port("north", "ft", "True north position"),
    Port("east", "ft", "True east position"),
    Port("thrust_vertical_actual", "lbf", "Vertical thrust after the thruster physics"),
    Port("thrust_port_actual", "lbf", "Port thrust after the thruster physics"),
    Port("thrust_starboard_actual", "lbf", "Starboard thrust after the thruster physics"),
    Port("thrust_vertical_held", "lbf", "Commanded T_v held over the last step (echo for identification)"),
    Port("thrust_differential_held", "lbf", "Commanded T_p - T_s held over the last step (echo for identification)"),
    # last, so every port before it keeps its position
    Port("vertical_acceleration_measured", "ft/s2", "Vertical accelerometer (beyond Table 2.1): "
         "mean acceleration over the last sample interval, positive down, with bias and noise"),
)

ESTIMATOR_INPUTS = (
    Port("measurement", "", "Sensed output: depth [ft] or heading [deg] by channel"),
    Port("control", "lbf", "Control held by the plant over the last step: T_v or T_p - T_s"),
    Port("command", "", "Mission command: depth [ft] or heading [deg] by channel"),
    Port("pitch", "deg", "Pitch sensor; read by the depth channel when pitch_speed > 0"),
    Port("rate_measurement", "deg/s", "Yaw-rate gyro; read by the heading channel when "
         "gyro_noise > 0"),
    Port("acceleration", "ft/s2", "Vertical accelerometer; read by the depth channel when "
         "accelerometer_noise > 0"),
    Port("speed_command", "lbf", "Mission's forward thrust offset per horizontal thruster "
         "(eq. 6.2.3); read when speed_schedule is not 'off'"),
)

ESTIMATOR_OUTPUTS = (
    Port("state_estimate", "", "Filtered depth [ft] or heading [deg] at sample N"),
    Port("rate_estimate", "", "Filtered depth rate [ft/s] or yaw rate [deg/s] at sample N"),
    Port("b1", "", "Estimate of b1 (heading: hb1) of eq. 2.2.2"),
    Port("a1", "", "Estimate of a1 (heading: ha1) of eq. 2.2.2"),
    Port("a2", "", "Estimate of a2 (heading: ha2) of eq. 2.2.2"),
    Port("b2", "", "Estimate of b2 (heading: hb2) of eq. 2.2.2"),
    Port("c", "lbf", "Estimate of the thrust bias c (heading: hc)"),
    Port("reference", "", "Command plus any added excitation (Section 5.3)"),
    Port("desired", "", "Reference-model output at N (poles 0.7, 0.8)"),
    Port("desired_rate", "", "Reference-model rate at N"),
    Port("desired_next", "", "Reference-model output at N+1 (for sliding mode)"),
    Port("desired_rate_next", "", "Reference-model rate at N+1 (for sliding mode)"),
    Port("measurement_rate", "", "First difference of the measurement over T"),
    Port("safety_net_active", "", "The measurement left the envelope around the desired trajectory", "Boolean"),
    Port("adapting", "", "Parameters are being adapted this sample (Table 5.1)", "Boolean"),
    Port("exciting", "", "Excitation is being added to the command (Table 5.1)", "Boolean"),
    Port("residual", "", "Supervisor residual: measurement minus the estimated output (see the estimator readme)"),
    Port("residual_average", "", "Residual averaged over the last p seconds (Table 5.1)"),
    Port("buoyancy_identifications", "", "Count of fast buoyancy identification corrections", "Integer"),
    Port("forward_setpoint_error", "lbf", "Thrust map: the thruster's forward set-point error e_f (identified on the depth channel)"),
    Port("reverse_setpoint_error", "lbf", "Thrust map: the thruster's reverse set-point error e_r"),
    # last, so every port before them keeps its position
    Port("thrust_time_constant", "s", "Thruster lag tau the model holds (fitted on line when "
         "identify_thrust_lag; 0 = no lag modelled)"),
    Port("thrust_lagged", "lbf", "Thrust the lag model says the thrusters deliver at N "
         "(T_v or T_p - T_s; 0 when no lag is modelled)"),
)

CONTROLLER_INPUTS = tuple(
    p for p in ESTIMATOR_OUTPUTS
    if p.name in ("state_estimate", "rate_estimate", "b1", "a1", "a2", "b2", "c",
                  "reference", "desired", "desired_rate", "desired_next",
                  "desired_rate_next", "measurement_rate", "safety_net_active",
                  "forward_setpoint_error", "reverse_setpoint_error")
) + (
    Port("measurement", "", "Plant's sensed value: depth [ft] or heading [deg]"),
    Port("speed", "lbf", "Heading channel: forward thrust offset per thruster (eq. 6.2.3)"),
) + tuple(  # last, so every input before them keeps its position
    p for p in ESTIMATOR_OUTPUTS if p.name in ("thrust_time_constant", "thrust_lagged")
)

# The controller inputs an estimator output of the same name feeds (the
# ``estimator.* -> controller.*`` wiring of the scenarios).
ESTIMATOR_TO_CONTROLLER = tuple(p.name for p in CONTROLLER_INPUTS
                                if p.name in {q.name for q in ESTIMATOR_OUTPUTS})

CONTROLLER_OUTPUTS = (
    Port("control", "lbf", "Applied control after limits: T_v, or T_p - T_s after the mixing (mixing_priority)"),
    Port("thrust_port", "lbf", "Heading channel: port thrust command (eq. 6.2.3)"),
    Port("thrust_starboard", "lbf", "Heading channel: starboard thrust command (eq. 6.2.3)"),
    Port("robust_active", "", "This sample's control came from the safety-net fallback", "Boolean"),
)

MISSION_OUTPUTS = (
    Port("depth_command", "ft", "Commanded depth"),
    Port("heading_command", "deg", "Commanded heading in (-180, 180]"),
    Port("speed_command", "lbf", "Forward thrust offset per horizontal thruster"),
)
