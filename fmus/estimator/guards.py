"""Guards shared by every identification algorithm: bounds, events, divergence.

None of the thesis's anchors has all of these; they keep an on-line estimator
from handing NaN or nonsense to a controller:

* :class:`ParameterBounds` projects the physical parameters (b1, a1, a2, b2, c)
  onto a box after every update (a1 in (0, 1): a stable rate pole; b2 > 0: the
  thrust pushes the vehicle the way the sign convention says; a2 <= 0: drag
  dissipates; b1 >= 0; |c| bounded by what the thrusters can balance).
* :class:`EventLog` counts guard events and queues messages that the FMU's
  slave drains and logs as warnings (the algorithms never log themselves).
* :class:`RingMean` is the windowed mean on a list that the EKF's divergence
  monitor (the normalised innovation squared, NIS, over a window; a mean far
  above its chi-square bound means the covariance no longer describes the
  errors) and Table 5.1's residual average both use.
"""

from dataclasses import dataclass
import math

import numpy as np

__all__ = ["ParameterBounds", "DEPTH_BOUNDS", "HEADING_BOUNDS", "bounds_for",
           "EventLog", "RingMean", "all_finite"]


@dataclass(frozen=True)
class ParameterBounds:
    """Inclusive box for (b1, a1, a2, b2, c), in the order of eq. 4.1.3."""

    low: tuple
    high: tuple

    def __post_init__(self):
        object.__setattr__(self, "_low", np.asarray(self.low, dtype=float))
        object.__setattr__(self, "_high", np.asarray(self.high, dtype=float))

    def project(self, values):
        """Clip ``values[:5]`` (a numpy array) in place; return the clipped indices."""
        head = values[:5]
        outside = (head < self._low) | (head > self._high)
        if not outside.any():
            return []
        np.clip(head, self._low, self._high, out=head)
        return [int(i) for i in np.flatnonzero(outside)]

    def contains(self, values) -> bool:
        return all(lo <= v <= hi for lo, v, hi in zip(self.low, values, self.high))


# Depth: b1 [ft/lbf], a1 [-], a2 [s/ft], b2 [ft/s/lbf], c [lbf]. The identified
# vehicle (b1 .002, a1 .9, a2 -.2, b2 .02, c -.5) sits well inside. b2 >= .001
# (5 % of the identified value) keeps pole-placement gains finite; |c| <= 10 lbf
# is twice the 5 lbf thrust limit.
DEPTH_BOUNDS = ParameterBounds(low=(0.0, 0.01, -2.0, 1e-3, -10.0),
                               high=(0.05, 0.999, 0.0, 0.5, 10.0))
# Heading: hb1 [deg/lbf], ha1 [-], ha2 [s/deg], hb2 [deg/s/lbf], hc [lbf]. The
# nominal vehicle (.24, .95, -.0073, 2.4, 0) sits well inside; hb2 >= .05 is 2 %
# of the nominal; |hc| <= 5 lbf, the differential-thrust limit.
HEADING_BOUNDS = ParameterBounds(low=(0.0, 0.01, -0.5, 0.05, -5.0),
                                 high=(5.0, 0.999, 0.0, 50.0, 5.0))


def bounds_for(channel: str) -> ParameterBounds:
    if channel == "depth":
        return DEPTH_BOUNDS
    if channel == "heading":
        return HEADING_BOUNDS
    raise ValueError(f"channel = {channel!r} is not 'depth' or 'heading'")


class EventLog:
    """Counters per event kind plus a queue of messages for the slave to log.

    The queue is drained every step by the slave, so it stays short; the
    counters are kept for the whole run (tests and diagnostics read them).
    """

    def __init__(self, quiet_samples: int = 300):
        self.counts = {}
        self.pending = []
        # A recurring event (a parameter hitting its bound again and again) is
        # logged at most once per key every quiet_samples samples (60 s at
        # T = 0.2 s); the counters still count every one. pythonfmu keeps every
        # logged message in memory, and one day of unthrottled clipping
        # warnings was 88 % of a soak's messages.
        self.quiet_samples = quiet_samples
        self._last_logged = {}

    def record(self, kind: str, sample: int, message: str, key=None) -> None:
        self.counts[kind] = self.counts.get(kind, 0) + 1
        if key is not None:
            last = self._last_logged.get((kind, key))
            if last is not None and sample - last < self.quiet_samples:
                return
            self._last_logged[(kind, key)] = sample
        self.pending.append((sample, kind, message))

    def drain(self):
        drained, self.pending = self.pending, []
        return drained

    def count(self, kind: str) -> int:
        return self.counts.get(kind, 0)


class RingMean:
    """Mean of the last ``window`` values (of the values so far until it fills).

    A running sum on a list ring, re-summed once per window by ``resum`` so
    round-off cannot accumulate. ``resum`` is the summation the caller's
    decisions were made with (Python's ``sum`` or numpy's pairwise sum: they
    differ in the last bits), so sharing the ring changes no result.
    """

    def __init__(self, window: int, resum=sum, what: str = "window", unit: str = ""):
        if window < 1:
            raise ValueError(f"{what} = {window} must be >= 1{unit}")
        self.window = int(window)
        self.resum = resum
        self.buffer = [0.0] * self.window
        self.index = 0
        self.filled = 0
        self.total = 0.0

    def reset(self) -> None:
        self.buffer = [0.0] * self.window
        self.index = 0
        self.filled = 0
        self.total = 0.0

    @property
    def full(self) -> bool:
        return self.filled >= self.window

    def push(self, value: float) -> float:
        """Add one value; return the mean."""
        buffer, index = self.buffer, self.index
        old = buffer[index]
        buffer[index] = value
        index += 1
        if index == self.window:
            index = 0
            self.total = float(self.resum(buffer))
        else:
            self.total += value - old
        self.index = index
        if self.filled < self.window:
            self.filled += 1
        return self.total / self.filled

    @property
    def mean(self) -> float:
        return self.total / self.filled if self.filled else 0.0


def all_finite(*arrays) -> bool:
    """True when every entry is finite (one sum per array: NaN and inf propagate)."""
    for array in arrays:
        if not math.isfinite(float(np.add.reduce(array, axis=None))):
            return False
    return True

