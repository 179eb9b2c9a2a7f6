"""One command step's response: settling, overshoot, errors and variances (Section 3.2).

The thesis specifies (Section 3.2): a 1 ft step settles to within 5 % in about
5 s, with under 5 % overshoot, low output variance and low thrust variance.
:func:`step_metrics` measures exactly those for every command step of a
recorded channel; :mod:`seasquirt.metrics` builds a run's metrics on it.

Heading is an angle: every difference on the heading channel is wrapped to
(-180, 180] deg so a step from 170 to -170 deg is a 20 deg step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, asdict

import numpy as np

__all__ = ["SETTLING_BAND", "MIN_STEP", "wrap_deg_array", "StepMetrics", "command_steps",
           "step_metrics"]

SETTLING_BAND = 0.05  # fraction of the step size (Section 3.2)
MIN_STEP = 1e-9  # [ft] or [deg]: smaller command changes are not steps


def wrap_deg_array(angle):
    """Wrap angles [deg] to (-180, 180] elementwise."""
    wrapped = np.mod(np.asarray(angle, dtype=float) + 180.0, 360.0)
    wrapped[wrapped == 0.0] = 360.0
    return wrapped - 180.0


@dataclass
class StepMetrics:
    """Response to one command step, from ``start`` [s] to the next change."""

    start: float  # [s] time of the command change
    end: float  # [s] time of the next change or of the end of the run
    initial: float  # command before the step
    target: float  # command after the step
    size: float  # target - initial (wrapped for heading)
    settling_time: float | None  # [s] after start; None if it never stays in the band
    overshoot_percent: float  # beyond the target, in % of |size|
    steady_state_error: float  # mean(output - target) over the last quarter (>= 5 s)
    iae: float  # integral of |output - target| dt over the segment
    output_variance: float  # after settling (last quarter if it never settles)
    control_variance: float  # over the same window
    control_mean: float
    tracking_iae: float | None = None  # integral of |output - desired| dt (reference model)

    def as_dict(self):
        return asdict(self)


def command_steps(time, command, angle=False):
    """Indices where the command changes: list of (index, before, after)."""
    command = np.asarray(command, dtype=float)
    change = np.diff(command)
    if angle:
        change = wrap_deg_array(change)
    indices = np.flatnonzero(np.abs(change) > MIN_STEP) + 1
    return [(int(i), float(command[i - 1]), float(command[i])) for i in indices]


def step_metrics(time, output, command, control=None, angle=False, band=SETTLING_BAND,
                 desired=None):
    """:class:`StepMetrics` for every command step of a run.

    Parameters
    ----------
    time, output, command : array_like
        Samples at the communication points; ``output`` is the true (or
        measured) output, ``command`` the mission command.
    control : array_like, optional
        The applied control, for the control variance.
    angle : bool
        Wrap differences to (-180, 180] deg (heading channel).
    band : float
        Settling band as a fraction of the step size (0.05 in the thesis).
    desired : array_like, optional
        The reference-model trajectory the adaptive loop is designed to follow;
        gives ``tracking_iae``, which unlike ``iae`` does not count the lag the
        design asks for.
    """
    time = np.asarray(time, dtype=float)
    output = np.asarray(output, dtype=float)
    control = np.zeros_like(time) if control is None else np.asarray(control, dtype=float)
    steps = command_steps(time, command, angle)
    dt = float(time[1] - time[0]) if len(time) > 1 else 0.0
    metrics = []
    for k, (index, before, after) in enumerate(steps):
        stop = steps[k + 1][0] if k + 1 < len(steps) else len(time)
        segment = slice(index, stop)
        error = output[segment] - after
        size = after - before
        if angle:
            error = wrap_deg_array(error)
            size = float(wrap_deg_array(np.array([size]))[0])
        magnitude = abs(size)
        outside = np.flatnonzero(np.abs(error) > band * magnitude)
        if len(outside) == 0:
            settled_at = 0
        elif outside[-1] + 1 < len(error):
            settled_at = int(outside[-1] + 1)
        else:
            settled_at = None
        direction = math.copysign(1.0, size)
        overshoot = max(0.0, float(np.max(direction * error))) / magnitude * 100.0
        quarter = max(len(error) // 4, min(len(error), int(round(5.0 / dt)) if dt else 1))
        tail = slice(len(error) - quarter, len(error))
        window = slice(settled_at, len(error)) if settled_at is not None else tail
        if settled_at is not None and len(error) - settled_at < 2:
            window = tail
        control_window = control[segment][window]
        tracking_iae = None
        if desired is not None:
            tracking = np.asarray(output[segment], dtype=float) - np.asarray(desired, dtype=float)[segment]
            if angle:
                tracking = wrap_deg_array(tracking)
            tracking_iae = float(np.sum(np.abs(tracking)) * dt)
        metrics.append(StepMetrics(
            start=float(time[index]), end=float(time[stop - 1] + dt),
            initial=before, target=after, size=size,
            settling_time=None if settled_at is None else settled_at * dt,
            overshoot_percent=overshoot,
            steady_state_error=float(np.mean(error[tail])),
            iae=float(np.sum(np.abs(error)) * dt),
            output_variance=float(np.var(output[segment][window])),
            control_variance=float(np.var(control_window)),
            control_mean=float(np.mean(control_window)),
            tracking_iae=tracking_iae))
    return metrics
