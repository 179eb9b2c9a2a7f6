"""Performance metrics of a run: per channel and per command step (Section 3.2's specification).

The thesis specifies (Section 3.2): a 1 ft step settles to within 5 % in about
5 s, with under 5 % overshoot, low output variance and low thrust variance.
These functions measure exactly those on any recorded run (each command step
with :func:`seasquirt.step_response.step_metrics`), and are what the studies
and campaigns reuse.

Heading is an angle: every difference on the heading channel is wrapped to
(-180, 180] deg so a step from 170 to -170 deg is a 20 deg step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .holds import HOLD_SETTLE, holds_std
# One step's response is measured in step_response.py; its names stay importable from here.
from .step_response import StepMetrics, command_steps, step_metrics, wrap_deg_array

__all__ = ["StepMetrics", "command_steps", "step_metrics", "channel_metrics",
           "supervisor_metrics", "turn_coupling", "summarize", "CHANNELS", "wrap_deg_array",
           "SpecCompliance", "allowed_settling_time", "meets_spec", "spec_compliance",
           "envelope_exceedance", "late_std", "learning_metrics", "LEARNING_COLUMNS",
           "LATE_START", "SPEC_UNITS", "SAFETY_NET_LIMITS", "segment_compliance",
           "segment_columns", "segment_metrics", "SEGMENT_METRICS", "holds_std", "HOLD_SETTLE"]

# The learning study: the specification of a step, per channel.
LATE_START = 200.0  # [s] steps whose previous sample is at or after this count as "late"
SPEC_OVERSHOOT_PERCENT = 5.0  # [%] Section 3.2
SPEC_SETTLING_PER_UNIT = 5.0  # [s] per unit of step size: 5 s per ft (Section 3.2)
# One "unit" of step per channel: 1 ft of depth, 18 deg of heading (the project's
# depth-to-heading scale, fmus/estimator/config.py `_K`).
SPEC_UNITS = {"depth": 1.0, "heading": 18.0}  # [ft], [deg]
# Default safety-net envelope half-widths (the estimator's `safety_net_limit`).
SAFETY_NET_LIMITS = {"depth": 1.0, "heading": 18.0}  # [ft], [deg]
_SPEC_TOLERANCE = 1e-9  # [s] settling times are multiples of T: 25 * 0.2 must equal 5.0
_SIZE_TOLERANCE = 1e-9  # [ft | deg] a 1 ft step read as 6 - 5 ft

# channel -> (output, command, control, desired) column names in the standard wiring
CHANNELS = {
    "depth": ("plant.depth", "mission.depth_command", "plant.thrust_vertical_held",
              "estimator_depth.desired"),
    "heading": ("plant.heading", "mission.heading_command", "plant.thrust_differential_held",
                "estimator_heading.desired"),
}


def channel_metrics(result, channel):
    """Step metrics of one standard channel of a result, or None if not recorded."""
    output, command, control, desired = CHANNELS[channel]
    if output not in result or command not in result:
        return None
    control_values = result[control] if control in result else None
    desired_values = result[desired] if desired in result else None
    return step_metrics(result.time, result[output], result[command], control_values,
                        angle=(channel == "heading"), desired=desired_values)


def turn_coupling(result, window=15.0, baseline=10.0):
    """Depth excursion during each heading change (the coupling of Fig. 6.8).

    For every heading command step: the largest signed depth deviation from the
    depth command (positive = deeper) within ``window`` s after the step, and
    the same over the ``baseline`` s before it, so the turn's own effect is
    ``excursion - baseline``. Windows that contain a depth command change or
    depth excitation are skipped (their excursion is not the coupling).
    """
    names = ("plant.depth", "mission.depth_command", "mission.heading_command")
    if not all(n in result for n in names):
        return []
    time = result.time
    depth_error = result["plant.depth"] - result["mission.depth_command"]
    depth_steps = {i for i, _, _ in command_steps(time, result["mission.depth_command"])}
    if "estimator_depth.exciting" in result:
        depth_steps |= set(np.flatnonzero(result["estimator_depth.exciting"] > 0.5).tolist())
    dt = float(time[1] - time[0])
    n_window, n_base = int(round(window / dt)), int(round(baseline / dt))
    report = []
    for index, before, after in command_steps(time, result["mission.heading_command"], angle=True):
        span = range(max(index - n_base, 0), min(index + n_window, len(time)))
        if any(i in depth_steps for i in span) or index < n_base:
            continue
        during = depth_error[index:index + n_window]
        prior = depth_error[index - n_base:index]
        peak = int(np.argmax(np.abs(during)))
        report.append({"time": float(time[index]),
                       "heading_step": float(wrap_deg_array(np.array([after - before]))[0]),
                       "depth_excursion": float(during[peak]),
                       "baseline": float(np.max(np.abs(prior))),
                       "peak_after": peak * dt})
    return report


def supervisor_metrics(result):
    """Per estimator: share of time adapting / exciting / in the safety net, FBI count,
    final parameter estimates."""
    report = {}
    components = sorted({n.split(".", 1)[0] for n in result.names
                         if n.endswith(".buoyancy_identifications")})
    for component in components:
        entry = {}
        for flag in ("adapting", "exciting", "safety_net_active"):
            name = f"{component}.{flag}"
            if name in result:
                entry[f"{flag}_share"] = float(np.mean(result[name] > 0.5))
        entry["buoyancy_identifications"] = int(result[f"{component}.buoyancy_identifications"][-1])
        entry["final_parameters"] = {
            p: float(result[f"{component}.{p}"][-1])
            for p in ("b1", "a1", "a2", "b2", "c", "forward_setpoint_error")
            if f"{component}.{p}" in result}
        report[component] = entry
    return report


def summarize(result):
    """Every metric of a run as plain JSON-able data."""
    summary = {"channels": {}, "supervisors": supervisor_metrics(result),
               "turn_coupling": turn_coupling(result)}
    for channel in CHANNELS:
        metrics = channel_metrics(result, channel)
        if metrics is not None:
            summary["channels"][channel] = [m.as_dict() for m in metrics]
    finite = np.isfinite(result.data)
    summary["non_finite_values"] = int(finite.size - np.count_nonzero(finite))
    return summary


# -- the learning study's specification ------------------------------------------
@dataclass
class SpecCompliance:
    """Which late command steps of one channel meet the specification.

    Attributes
    ----------
    starts : list of float
        Start time [s] of each counted step (the sample at which the command changed).
    met : list of bool
        Whether each counted step meets the specification.
    sizes : list of float
        Each counted step's size (command after minus before; ft or deg).
    """

    starts: list
    met: list
    sizes: list = field(default_factory=list)

    def steps_up_to(self, size: float) -> tuple:
        """(steps, steps meeting the spec) among those of at most ``size`` in magnitude."""
        small = [met for met, step in zip(self.met, self.sizes)
                 if abs(step) <= size + _SIZE_TOLERANCE]
        return len(small), int(sum(small))

    @property
    def steps(self) -> int:
        """Number of counted steps."""
        return len(self.met)

    @property
    def steps_met(self) -> int:
        """Number of counted steps that meet the specification."""
        return int(sum(self.met))

    @property
    def all_met(self) -> float:
        """1.0 if every counted step meets it, 0.0 if one does not, NaN if there is none."""
        return math.nan if not self.met else float(all(self.met))

    @property
    def learned_by(self) -> float:
        """Start [s] of the first step from which on every step meets the specification.

        NaN if the last counted step fails or there is no step.
        """
        first = None
        for start, met in zip(reversed(self.starts), reversed(self.met)):
            if not met:
                break
            first = start
        return math.nan if first is None else float(first)


def allowed_settling_time(size, unit=1.0):
    """Settling time [s] the specification allows a step of ``size``.

    Parameters
    ----------
    size : float
        Step size, in the channel's unit (ft or deg).
    unit : float
        Step size that is allowed the base 5 s: 1 ft for depth, 18 deg for heading.

    Returns
    -------
    float
        ``5 * max(1, |size| / unit)`` s: 5 s per unit, never less than 5 s.
    """
    return SPEC_SETTLING_PER_UNIT * max(1.0, abs(float(size)) / unit)


def meets_spec(step, unit=1.0, overshoot_limit=SPEC_OVERSHOOT_PERCENT):
    """Whether one :class:`StepMetrics` meets Section 3.2's specification.

    Parameters
    ----------
    step : StepMetrics
        Measured with the 5 % band (the default of :func:`step_metrics`).
    unit : float
        The channel's step unit (see :func:`allowed_settling_time`).
    overshoot_limit : float
        Largest overshoot [% of the step] allowed.

    Returns
    -------
    bool
        True if the output stays in the band from at most
        :func:`allowed_settling_time` after the step until the next one, and the
        overshoot is at most ``overshoot_limit``.
    """
    return (step.settling_time is not None
            and step.settling_time <= allowed_settling_time(step.size, unit) + _SPEC_TOLERANCE
            and step.overshoot_percent <= overshoot_limit)


def spec_compliance(time, output, command, angle=False, unit=1.0, after=LATE_START):
    """Late command steps of one channel and whether each meets the specification.

    Parameters
    ----------
    time, output, command : array_like
        Samples at the communication points; ``output`` should be the true output.
    angle : bool
        Heading channel: differences wrapped to (-180, 180] deg.
    unit : float
        The channel's step unit: 1 ft (depth), 18 deg (heading).
    after : float
        A step at sample i counts if ``time[i - 1] >= after`` [s].

    Returns
    -------
    SpecCompliance
        The counted steps' start times and verdicts.
    """
    time = np.asarray(time, dtype=float)
    steps = command_steps(time, command, angle)
    metrics = step_metrics(time, output, command, angle=angle)
    starts, met, sizes = [], [], []
    for (index, _, _), step in zip(steps, metrics):
        if time[index - 1] >= after:
            starts.append(float(time[index]))
            met.append(bool(meets_spec(step, unit)))
            sizes.append(float(step.size))
    return SpecCompliance(starts, met, sizes)


def envelope_exceedance(output, desired, limit, angle=False):
    """How far the output left the safety-net envelope, over the whole run.

    Parameters
    ----------
    output, desired : array_like
        True output and the estimator's reference-model trajectory.
    limit : float
        The envelope's half-width (the estimator's ``safety_net_limit``).
    angle : bool
        Wrap the difference to (-180, 180] deg.

    Returns
    -------
    float
        ``max(0, max |output - desired| - limit)``; NaN if no sample is finite.
    """
    difference = np.asarray(output, dtype=float) - np.asarray(desired, dtype=float)
    if angle:
        difference = wrap_deg_array(difference)
    finite = np.abs(difference[np.isfinite(difference)])
    if not finite.size:
        return math.nan
    return max(0.0, float(np.max(finite)) - float(limit))


def late_std(time, signal, after=LATE_START):
    """Standard deviation of ``signal`` over the samples at ``time >= after``.

    Returns
    -------
    float
        Population standard deviation; NaN if no sample is that late.
    """
    time = np.asarray(time, dtype=float)
    values = np.asarray(signal, dtype=float)[time >= after]
    return float(np.std(values)) if values.size else math.nan


# Column names of learning_metrics, in table order.
LEARNING_COLUMNS = tuple(
    [f"{channel}.{m}" for channel in ("depth", "heading")
     for m in ("late_steps", "late_steps_in_spec", "late_all_in_spec", "learned_by",
               "envelope_exceedance")]
    + ["depth.late_unit_steps", "depth.late_unit_steps_in_spec",
       "depth.thrust_held_std_late", "depth.thrust_actual_std_late",
       "depth.thrust_actual_std_holds",
       "estimator_depth.final_c", "estimator_depth.final_forward_setpoint_error"])


def learning_metrics(result, safety_net_limits=None, after=LATE_START):
    """The learning study's per-run columns (:data:`LEARNING_COLUMNS`) of a result.

    Parameters
    ----------
    result : Result
        A recorded run with the standard component names (``plant``, ``mission``,
        ``estimator_depth``, ``estimator_heading``).
    safety_net_limits : dict, optional
        {channel: envelope half-width}; default :data:`SAFETY_NET_LIMITS`.
    after : float
        Start [s] of the late part of the run (default 200 s).

    Returns
    -------
    dict
        Every column of :data:`LEARNING_COLUMNS`; NaN where the signals it needs
        were not recorded. Per channel, on the true output: ``late_steps`` (steps
        whose previous sample is at or after ``after``), ``late_steps_in_spec``,
        ``late_all_in_spec`` (1/0, NaN without steps), ``learned_by`` [s] (see
        :attr:`SpecCompliance.learned_by`) and ``envelope_exceedance``
        (:func:`envelope_exceedance` against ``estimator_<channel>.desired``).
        ``depth.late_unit_steps`` and ``depth.late_unit_steps_in_spec``: the
        same count over the late depth steps of at most 1 ft, whose band (5 % of
        the step) is at most 0.05 ft.
        Depth thrust: standard deviations after ``after`` of the held command
        and of the delivered thrust; ``depth.thrust_actual_std_holds``: the
        delivered thrust's in the late holds, more than :data:`HOLD_SETTLE` s
        after the last depth command change, around each hold's mean
        (:func:`holds_std`). Final depth estimates of c and of the forward
        set-point error.
    """
    limits = dict(SAFETY_NET_LIMITS, **(safety_net_limits or {}))
    row = {column: math.nan for column in LEARNING_COLUMNS}
    if len(result.time) < 2:
        return row
    for channel in ("depth", "heading"):
        output, command, _, desired = CHANNELS[channel]
        angle = channel == "heading"
        if output in result and command in result:
            compliance = spec_compliance(result.time, result[output], result[command], angle,
                                         SPEC_UNITS[channel], after)
            row[f"{channel}.late_steps"] = compliance.steps
            row[f"{channel}.late_steps_in_spec"] = compliance.steps_met
            row[f"{channel}.late_all_in_spec"] = compliance.all_met
            row[f"{channel}.learned_by"] = compliance.learned_by
            if channel == "depth":  # the band at its narrowest: 5 % of 1 ft
                row["depth.late_unit_steps"], row["depth.late_unit_steps_in_spec"] = \
                    compliance.steps_up_to(SPEC_UNITS["depth"])
        if output in result and desired in result:
            row[f"{channel}.envelope_exceedance"] = envelope_exceedance(
                result[output], result[desired], limits[channel], angle)
    for column, name in (("depth.thrust_held_std_late", "plant.thrust_vertical_held"),
                         ("depth.thrust_actual_std_late", "plant.thrust_vertical_actual")):
        if name in result:
            row[column] = late_std(result.time, result[name], after)
    if "plant.thrust_vertical_actual" in result and "mission.depth_command" in result:
        row["depth.thrust_actual_std_holds"] = holds_std(
            result.time, result["plant.thrust_vertical_actual"], result["mission.depth_command"],
            after=after)
    for column, name in (("estimator_depth.final_c", "estimator_depth.c"),
                         ("estimator_depth.final_forward_setpoint_error",
                          "estimator_depth.forward_setpoint_error")):
        if name in result:
            row[column] = float(result[name][-1])
    return row


# Per segment of a run made of repeated missions (a campaign's ``segment_length``),
# per channel: the segment's late steps and how many meet the spec.
SEGMENT_METRICS = ("late_steps", "late_steps_in_spec")


def segment_compliance(result, length, after=LATE_START):
    """:func:`spec_compliance` of each segment of ``length`` seconds, on the true outputs.

    A run made of repeated missions (``autonomous-speeds``: the ``autonomous``
    schedule at four speeds, 480 s each) is judged segment by segment with the
    late rule restarted in each: segment k holds the samples before
    (k + 1) ``length``, and its steps count from k ``length`` + ``after`` on.

    Returns
    -------
    list of dict
        One {channel: SpecCompliance} per segment the run reaches, in order.
    """
    if not length > 0:
        raise ValueError(f"segment length = {length!r} must be > 0 s")
    time = np.asarray(result.time, dtype=float)
    count = int(math.ceil(time[-1] / length - 1e-9)) if time.size else 0
    segments = []
    for k in range(count):
        inside = time < (k + 1) * length
        segment = {}
        for channel, (output, command, _, _) in CHANNELS.items():
            if output in result and command in result:
                segment[channel] = spec_compliance(
                    time[inside], np.asarray(result[output])[inside],
                    np.asarray(result[command])[inside], angle=channel == "heading",
                    unit=SPEC_UNITS[channel], after=k * length + after)
        segments.append(segment)
    return segments


def segment_columns(count):
    """Column names of :func:`segment_metrics` for ``count`` segments, in table order."""
    return tuple(f"segment{k + 1}.{channel}.{m}" for k in range(count)
                 for channel in CHANNELS for m in SEGMENT_METRICS)


def segment_metrics(result, length, count, after=LATE_START):
    """Per segment and channel, the late steps and those in spec (:func:`segment_compliance`).

    Returns
    -------
    dict
        Every column of :func:`segment_columns` (``count``); NaN for a segment
        the run did not reach or a channel it did not record.
    """
    row = {column: math.nan for column in segment_columns(count)}
    if len(result.time) < 2:
        return row
    for k, segment in enumerate(segment_compliance(result, length, after)[:count]):
        for channel, compliance in segment.items():
            row[f"segment{k + 1}.{channel}.late_steps"] = compliance.steps
            row[f"segment{k + 1}.{channel}.late_steps_in_spec"] = compliance.steps_met
    return row
