"""Adaptation gating and excitation, exactly Table 5.1 (Sections 5.2, 5.3)."""

import math

import numpy as np

from ..common.angles import wrap_period
from .excitation import SquareWaveExcitation
from .guards import RingMean

__all__ = ["ResidualAverage", "AdaptationGate"]


class ResidualAverage(RingMean):
    """Mean of the last ``window`` residuals (p = 20 s = 100 samples).

    Before the window has filled it is the mean of the residuals so far. The
    running sum is recomputed once per window so round-off cannot accumulate;
    the recomputation is numpy's (pairwise) sum of the ring, the float the
    decisions have always been made with. The ring itself is a list
    (:class:`.guards.RingMean`): reading and writing a numpy array element per
    sample costs more than the sum saves, and its elements would turn the
    running sum into a numpy scalar.
    """

    def __init__(self, window: int):
        super().__init__(window, resum=np.sum, what="residual averaging window",
                         unit=" sample")

    def clear(self) -> None:
        self.reset()


class AdaptationGate:
    """Table 5.1: when to adapt and when to add excitation.

    =========================  ==================  ===============================
    command changed in last t  yes                 no
    =========================  ==================  ===============================
    |residual avg (p)| > limit -                   adapt, add excitation
    |residual avg (p)| < limit -                   do not adapt, no excitation
    (either)                   adapt, no excitation
    =========================  ==================  ===============================

    Decisions at sample N use the command at N and the residual average
    including the residual of N. Choices the thesis leaves open:

    * The first sample counts as a command change (the vehicle has just been
      given its first command), so adaptation runs for the first t seconds.
    * A change is |command(N) - command(N-1)| > ``change_tolerance``
      (heading: the wrapped difference).
    * Excitation, once started, is kept for at least t seconds; after that it
      stops at the first sample whose |residual average| is below the limit.
      A command change ends it at once: the table adds no excitation while the
      command itself excites, and adaptation then stays on for t anyway.
    * ``settle_time`` > 0 (the supervisor's ``residual_settle_time``, default
      t): the residual average restarts at every command change, at the end
      of an excitation episode and at :meth:`restart_average` (an FBI
      correction), counts only samples at least ``settle_time`` later, and
      can trigger only once it spans a whole p of them. A commanded step's
      transient (thrust saturation, the controller's zero) is not a parameter
      error; the thesis's "it takes about 20 seconds ... to settle".
    * :meth:`force_adaptation` adapts (without excitation) for t from a given
      sample (the optional FBI restart).
    * Beyond the table, ``rms_limit`` > 0 also counts the residual as too large
      when its RMS over the same p exceeds it: a loop oscillating about the
      command (a model far off, high gains) has a signed average near zero
      while it swings by several times the limit, and the table alone would
      never adapt. 0 (the default) is the table as printed.
    * With ``enabled`` False the gate always adapts and never excites (for
      Chapter 4 style runs); with ``excitation_enabled`` False (Section 6.1.2)
      the residual condition still turns adaptation on, without excitation.
    """

    def __init__(self, sample_time=0.2, hold_time=20.0, average_time=20.0,
                 residual_limit=0.05, excitation=None, enabled=True,
                 excitation_enabled=True, change_tolerance=1e-9, wrap_period=0.0,
                 settle_time=0.0, rms_limit=0.0):
        if not (hold_time > 0 and average_time > 0):
            raise ValueError(f"t = {hold_time!r} and p = {average_time!r} must be > 0")
        if not (math.isfinite(residual_limit) and residual_limit > 0):
            raise ValueError(f"residual limit = {residual_limit!r} must be > 0")
        self.T = float(sample_time)
        self.hold_samples = max(1, int(round(hold_time / self.T)))
        if not (math.isfinite(settle_time) and settle_time >= 0):
            raise ValueError(f"residual settle time = {settle_time!r} must be >= 0")
        self.settle_samples = int(round(settle_time / self.T))
        self.settle_start = 0  # the residual average counts from settle_samples after this
        self.forced_until = -1  # adapt (without excitation) up to this sample (FBI restart)
        self.residual_limit = float(residual_limit)
        self.average = ResidualAverage(max(1, int(round(average_time / self.T))))
        if not (math.isfinite(rms_limit) and rms_limit >= 0):
            raise ValueError(f"residual RMS limit = {rms_limit!r} must be >= 0")
        self.rms_limit = float(rms_limit)
        # the squared residuals over the same p, kept only when the RMS condition is on
        self.square_average = ResidualAverage(self.average.window) if rms_limit else None
        self.excitation = excitation or SquareWaveExcitation(1.0, 1.0, 10.0, self.T)
        self.enabled = bool(enabled)
        self.excitation_enabled = bool(excitation_enabled)
        self.change_tolerance = float(change_tolerance)
        self.wrap_period = float(wrap_period)
        self.previous_command = math.nan
        self.last_change = 0
        self.excitation_start = -1
        self.adapting = True
        self.exciting = False
        self.excitation_value = 0.0
        self.excitation_starts = 0

    def _difference(self, a: float, b: float) -> float:
        delta = a - b
        if self.wrap_period:
            delta = wrap_period(delta, self.wrap_period)
        return delta

    def restart_average(self, sample: int) -> None:
        """Clear the residual average; count again from ``settle_samples`` after ``sample``."""
        if self.settle_samples:
            self.average.clear()
            if self.square_average is not None:
                self.square_average.clear()
            self.settle_start = sample

    def force_adaptation(self, sample: int) -> None:
        """Adapt (no excitation added) for ``hold_time`` from ``sample`` on (FBI restart)."""
        self.forced_until = max(self.forced_until, sample + self.hold_samples)

    def decide(self, sample: int, command: float, residual: float, rng):
        """Return (adapt, exciting, excitation value) for sample N."""
        previous = self.previous_command
        if math.isnan(previous):
            changed = True
        else:  # (_difference written out: this runs every sample)
            change = command - previous
            if self.wrap_period:
                change = wrap_period(change, self.wrap_period)
            changed = abs(change) > self.change_tolerance
        self.previous_command = command
        if changed:
            self.last_change = sample
            self.restart_average(sample)
        ring = self.average
        squares = self.square_average
        if (sample - self.settle_start) >= self.settle_samples:
            average = ring.push(residual)
            if squares is not None:
                squares.push(residual * residual)
        else:
            average = ring.mean
        if not self.enabled:
            self.adapting, self.exciting, self.excitation_value = True, False, 0.0
            return self.adapting, self.exciting, self.excitation_value
        recent = (sample - self.last_change) < self.hold_samples
        # With a settle time the average only speaks once it spans a whole
        # p of settled samples; without one, the mean of what is there.
        ready = ring.filled >= ring.window or not self.settle_samples
        too_large = ready and (abs(average) > self.residual_limit or (
            squares is not None and squares.mean > self.rms_limit * self.rms_limit))
        if recent:
            self.exciting = False
            self.adapting = True
        else:
            if self.exciting:
                held = (sample - self.excitation_start) >= self.hold_samples
                if held and not too_large:
                    self.exciting = False
                    # the reference steps back to the command: a transient
                    # like a command step's, so the average restarts too
                    self.restart_average(sample)
            elif too_large and self.excitation_enabled:
                self.exciting = True
                self.excitation_start = sample
                self.excitation_starts += 1
                self.excitation.start(rng)
            self.adapting = self.exciting or too_large or sample < self.forced_until
        self.excitation_value = self.excitation.next(rng) if self.exciting else 0.0
        return self.adapting, self.exciting, self.excitation_value
