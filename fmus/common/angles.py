"""Angle helpers shared by the plant, the estimator and the controllers."""

import math

__all__ = ["wrap_deg", "wrap_rad", "wrap_period"]


def wrap_period(value: float, period: float) -> float:
    """Wrap ``value`` to (-period/2, period/2].

    The one wrap of the project: the heading innovation, residual, reference
    model and every heading error go through it (period 360 deg), so they all
    agree on which way a half turn goes.

    Examples
    --------
    >>> wrap_period(190.0, 360.0), wrap_period(-180.0, 360.0), wrap_period(180.0, 360.0)
    (-170.0, 180.0, 180.0)
    """
    half = 0.5 * period
    wrapped = math.fmod(value + half, period)
    if wrapped <= 0.0:
        wrapped += period
    return wrapped - half


def wrap_deg(angle_deg: float) -> float:
    """Wrap an angle to (-180, 180] deg.

    The compass, the heading errors and the heading residuals all use this
    interval, so that 170 deg to -170 deg is a 20 deg turn clockwise
    (Section 6.2.1).
    """
    return wrap_period(angle_deg, 360.0)


def wrap_rad(angle_rad: float) -> float:
    """Wrap an angle to (-pi, pi] rad."""
    wrapped = math.fmod(angle_rad + math.pi, 2.0 * math.pi)
    if wrapped <= 0.0:
        wrapped += 2.0 * math.pi
    return wrapped - math.pi
