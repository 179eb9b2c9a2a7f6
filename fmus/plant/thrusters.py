"""Thruster physics of Figs. 2.2 and 2.3: dead zone, set points, saturation, battery, lag.

Notes
-----
The real thruster (Fig. 2.2) gives no thrust while its drive stays inside a dead
zone [-reverse edge, +forward edge] and, outside it, thrust proportional to how
far the drive is past the edge. The on-board driver (Fig. 2.3) inverts the dead
zone by jumping to an experimentally found set point: for a command c > 0 it
drives ``forward_setpoint + c``, for c < 0 ``-reverse_setpoint + c``, for c = 0
nothing. With

    forward_setpoint = dead_zone_forward - forward_setpoint_error

the static thrust is (all quantities in lbf of thrust-equivalent drive)

    c > 0:  F = clip(c - forward_setpoint_error, 0, F_max)
    c < 0:  F = clip(c + reverse_setpoint_error, -F_max, 0)

so a correct calibration (error 0) gives F = c up to the 6.5 lbf limit, the dead
zone width cancels, and a positive error is a thrust deficit that also acts as
a command dead band of that width (Section 6.1.1: a 1.8 lbf forward error made
the depth loop settle at 2 lbf for 0.25 lbf of buoyancy). The drive is limited
to full duty, so F_max = max_thrust whatever the dead zone.

The PWM amplitude is the battery voltage V (Section 2.1.2), while the driver's
duty ratio assumes the nominal voltage, so the thrust scales with
``(V / V_nominal)^2`` (propeller thrust ~ rpm^2, motor rpm ~ applied voltage).

An optional first-order lag ``tau dF/dt = F_static - F`` models the motor and
propeller spin-up; tau = 0 means the thrust follows the command at once.

References
----------
Clauberg (1991), Section 2.1.2, Figs. 2.2 and 2.3, Sections 6.1.1 and 6.2.2.
"""

from dataclasses import dataclass
import math

__all__ = ["ThrusterParameters", "static_thrust", "static_thrust_constants",
           "static_thrust_of"]

MAX_THRUST = 6.5  # [lbf] per thruster (Section 2.1.2)


@dataclass(frozen=True)
class ThrusterParameters:
    """One thruster's characteristic; all thrusts in lbf."""

    max_thrust: float = MAX_THRUST  # [lbf] saturation at full duty, nominal voltage
    dead_zone_forward: float = 0.5  # [lbf] true forward dead-zone edge (drive units)
    dead_zone_reverse: float = 0.5  # [lbf] true reverse dead-zone edge, magnitude
    forward_setpoint_error: float = 0.0  # [lbf] true edge minus the driver's set point
    reverse_setpoint_error: float = 0.0  # [lbf] same, reverse side, magnitude
    voltage_scale: float = 1.0  # [-] (V / V_nominal)^2
    time_constant: float = 0.0  # [s] first-order lag, 0 = none

    def validate(self, prefix: str) -> None:
        """Raise ValueError naming the first bad field (``prefix`` names the thruster)."""
        for name in ("max_thrust", "dead_zone_forward", "dead_zone_reverse",
                     "forward_setpoint_error", "reverse_setpoint_error",
                     "voltage_scale", "time_constant"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"{prefix} {name} = {value!r} is not finite")
        for name in ("max_thrust", "voltage_scale"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"{prefix} {name} = {getattr(self, name)!r} must be > 0")
        for name in ("dead_zone_forward", "dead_zone_reverse", "time_constant"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"{prefix} {name} = {getattr(self, name)!r} must be >= 0")


def static_thrust(command: float, thruster: ThrusterParameters) -> float:
    """Steady thrust [lbf] the thruster produces for a commanded thrust [lbf].

    Follows the drive chain of the module Notes literally: driver set point,
    full-duty drive limit, true dead zone, voltage scaling (:func:`static_thrust_of`
    on the thruster's :func:`static_thrust_constants`).
    """
    return static_thrust_of(command, static_thrust_constants(thruster))


def static_thrust_constants(thruster: ThrusterParameters) -> tuple:
    """:func:`static_thrust`'s constants of one thruster.

    (forward set point, forward drive limit, forward edge, reverse set point,
    reverse drive limit, reverse edge, voltage scale), for :func:`static_thrust_of`;
    a vehicle forms them once rather than at every call.
    """
    return (thruster.dead_zone_forward - thruster.forward_setpoint_error,
            thruster.dead_zone_forward + thruster.max_thrust, thruster.dead_zone_forward,
            -thruster.dead_zone_reverse + thruster.reverse_setpoint_error,
            -thruster.dead_zone_reverse - thruster.max_thrust, thruster.dead_zone_reverse,
            thruster.voltage_scale)


def static_thrust_of(command: float, constants: tuple) -> float:
    """:func:`static_thrust` from :func:`static_thrust_constants`."""
    setpoint, limit, edge, reverse_setpoint, reverse_limit, reverse_edge, scale = constants
    if command > 0.0:  # driver set point, full-duty drive limit, true dead zone
        thrust = max(min(setpoint + command, limit) - edge, 0.0)
    elif command < 0.0:
        thrust = min(max(reverse_setpoint + command, reverse_limit) + reverse_edge, 0.0)
    else:
        thrust = 0.0
    return thrust * scale  # voltage scaling
