"""Disturbances: wave-like thrust sinusoid, current, cross-flow yaw torque, buoyancy events.

Notes
-----
- Thrust disturbance (Section 4.2.2): ``A sin(2 pi t / P)`` [lbf] added to the
  vertical thruster's force after the thruster physics (so a dead zone or a
  set-point error does not eat it), positive down.
- Current: constant and horizontal in the inertial frame, ``speed`` [ft/s]
  flowing TOWARDS ``direction`` [deg, clockwise from north]. The hydrodynamics
  see the water-relative velocity; the vehicle drifts with the water.
- Cross-flow yaw torque [ft lbf], constant, positive clockwise seen from above
  (the cross-flow moment the heading bias hc absorbs, Section 6.2.1).
- Buoyancy events (a payload change): the String ``"t1:dB1; t2:dB2; ..."``
  with times [s] and step changes of the net buoyancy B - W [lbf], cumulative,
  each effective from its time on. Empty string = no events.

References
----------
Clauberg (1991), Sections 4.2.2, 6.2.1, 6.2.2 (thruster mismatch and cross flow).
"""

from dataclasses import dataclass
import math

__all__ = ["DisturbanceParameters", "parse_buoyancy_events", "buoyancy_change_at",
           "thrust_disturbance_at"]


def parse_buoyancy_events(text: str, parameter: str = "buoyancy_events") -> tuple:
    """Parse ``"t1:dB1; t2:dB2"`` into a time-sorted tuple of (time [s], change [lbf]).

    Raises
    ------
    ValueError
        Naming ``parameter`` and the offending text when an entry is malformed,
        not finite, or has a negative time.
    """
    events = []
    for entry in text.split(";"):
        entry = entry.strip()
        if not entry:
            continue
        fields = entry.split(":")
        if len(fields) != 2:
            raise ValueError(f"{parameter} = {text!r}: entry {entry!r} is not 'time:change'")
        try:
            time, change = float(fields[0]), float(fields[1])
        except ValueError:
            raise ValueError(f"{parameter} = {text!r}: entry {entry!r} is not two numbers") from None
        if not (math.isfinite(time) and math.isfinite(change)) or time < 0.0:
            raise ValueError(f"{parameter} = {text!r}: entry {entry!r} needs a finite time >= 0 "
                             f"and a finite change")
        events.append((time, change))
    return tuple(sorted(events))


def buoyancy_change_at(events: tuple, time: float) -> float:
    """Sum [lbf] of the buoyancy changes with event time <= ``time``."""
    total = 0.0
    for event_time, change in events:
        if event_time > time:
            break
        total += change
    return total


@dataclass(frozen=True)
class DisturbanceParameters:
    """All disturbance settings (defaults: none)."""

    thrust_amplitude: float = 0.0  # [lbf] sinusoid on the vertical force (4.2.2: 1 lbf)
    thrust_period: float = 20.0  # [s] its period
    current_speed: float = 0.0  # [ft/s] horizontal current
    current_direction: float = 0.0  # [deg] direction the current flows towards
    yaw_torque: float = 0.0  # [ft lbf] constant cross-flow yaw moment
    buoyancy_events: tuple = ()  # ((time [s], change of B - W [lbf]), ...)

    def validate(self) -> None:
        """Raise ValueError naming the first bad field."""
        for name in ("thrust_amplitude", "thrust_period", "current_speed",
                     "current_direction", "yaw_torque"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"disturbance {name} = {value!r} is not finite")
        if self.thrust_period <= 0.0:
            raise ValueError(f"thrust_disturbance_period = {self.thrust_period!r} must be > 0")
        if self.current_speed < 0.0:
            raise ValueError(f"current_speed = {self.current_speed!r} must be >= 0")

    def current_ned(self) -> tuple:
        """(north, east) components [ft/s] of the current."""
        direction = math.radians(self.current_direction)
        return (self.current_speed * math.cos(direction),
                self.current_speed * math.sin(direction))


def thrust_disturbance_at(parameters: DisturbanceParameters, time: float) -> float:
    """The sinusoidal thrust disturbance [lbf] at ``time`` [s]."""
    if parameters.thrust_amplitude == 0.0:
        return 0.0
    return parameters.thrust_amplitude * math.sin(2.0 * math.pi * time / parameters.thrust_period)
