"""Angle helpers shared by the plant, the estimator and the controllers."""

import math

__all__ = ["wrap_deg", "wrap_rad"]


def wrap_deg(angle_deg: float) -> float:
    """Wrap an angle to (-180, 180] deg.

    The compass, the heading errors and the heading residuals all use this
    interval, so that 170 deg to -170 deg is a 20 deg turn clockwise
    (Section 6.2.1).
    """
    wrapped = math.fmod(angle_deg + 180.0, 360.0)
    if wrapped <= 0.0:
        wrapped += 360.0
    return wrapped - 180.0


def wrap_rad(angle_rad: float) -> float:
    """Wrap an angle to (-pi, pi] rad."""
    wrapped = math.fmod(angle_rad + math.pi, 2.0 * math.pi)
    if wrapped <= 0.0:
        wrapped += 2.0 * math.pi
    return wrapped - math.pi
