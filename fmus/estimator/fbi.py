"""Fast buoyancy identification (Section 4.1, "Fast Buoyancy Identification")."""

from collections import deque
import math

import numpy as np

from ..common.thrust_map import forward_active

__all__ = ["FastBuoyancyIdentification", "NumpyFastBuoyancyIdentification", "thrust_regime"]


def thrust_regime(control: float, forward_error: float, reverse_error: float) -> int:
    """The regime a window's commands must share: +1 past the forward dead-band edge,
    -1 reverse, 0 inside the dead band (class notes, "Dead band").

    With no dead band (both errors <= 0) every command is one regime.
    """
    if forward_error <= 0.0 and reverse_error <= 0.0:
        return 1
    if forward_active(control, forward_error):
        return 1
    if control < 0.0 and control < -reverse_error:
        return -1
    return 0


class FastBuoyancyIdentification:
    """Set c to minus the delivered-thrust average over a quiet window.

    Parameters
    ----------
    window : int
        Samples averaged: 80 (16 s at 5 Hz).
    stillness_limit : float
        Bound on (max d - min d over the window) + |w2 - w1| (0.5 for depth,
        in ft + ft/s); the depth range bounds |d2 - d1| and the drag term.
    min_change : float
        Only corrections larger than this are applied (0.2 lbf), "to avoid
        changing the buoyancy estimate too often".
    thrust_spread_limit : float
        Windows whose delivered-thrust estimates span more than this [lbf]
        (max - min) are rejected (see "Dead band" below).

    Notes
    -----
    Why the ends must satisfy d2 ~ d1 *and* w2 ~ w1 (the thesis prints
    |w1 + w2|, see docs/design.md's errata). Summing eq. 2.2.2b over the n samples
    of the window and using sum_k T w(k) = d2 - d1 - b1 sum (u + c) ~ d2 - d1::

        mean(u) + c = [ (w2 - w1) + (1 - a1)(d2 - d1) / T - a2 sum w|w| ] / (b2 n)

    so the thrust average equals -c only if the net momentum change w2 - w1
    and the net displacement d2 - d1 over the window both vanish *and* the
    drag sum a2 sum w|w| is negligible, i.e. the vehicle stayed at a nearly
    constant depth throughout ("it would also require that the vehicle
    remained at a constant (or nearly constant) depth", Section 4.1). For the
    identified vehicle (a1 .9, b2 .02, a2 -.2, n 80) the error is
    0.63 (w2 - w1) + 0.31 (d2 - d1) + 10 max w^2 lbf. Ends alone are not
    enough: a window holding a whole up-and-down command cycle has equal ends
    but a drag sum worth ~0.2 lbf (measured on the reduced model: FBI then
    set c to -0.68 instead of -0.5). So the test is on the depth *range*
    over the window plus the end rates' difference:
    (max d - min d) + |w2 - w1| < 0.5 keeps the error near or below the 0.2
    lbf minimum change. |w1 + w2| as printed would accept a vehicle crossing
    the window at opposite rates and reject one moving steadily, neither of
    which tells anything about the balance.

    A quiet window also needs a constant reference: the supervisor restarts
    the window whenever the reference (command plus excitation) changes, so a
    window never straddles a step (measured: a window whose last 0.8 s held
    the saturated thrust of a new step passed the stillness test and set c to
    -0.73 instead of -0.5).

    The window holds (u(k), d(k), w(k)) for the thrust u(k) held over
    [k, k+1] and the state at its start; the window's end state is the
    current estimate. After a correction the window restarts, so each
    correction uses fresh data.

    When FBI may act (Table 5.1 and Fig. 6.12). The thesis's sequence is: t3
    excitation and adaptation restart, t4 FBI re-adjusts c, t5 both stop. A
    window that spans excitation half-periods is not quiet (the reference
    moves +-1 ft), and half-periods are at most 5 s (periods 1-10 s), so no
    16 s window of constant reference exists during excitation. Two ways out
    were measured on the six-dof ``autonomous`` plant:

    * accept windows spanning whole excitation cycles whose ends match
      (|d2 - d1| + |w2 - w1|, the thesis's end-point test): their thrust
      averages were .83 and 1.09 lbf against the ~1.9 lbf that holds depth,
      and one such window moved c from -1.41 to -1.04. With a 2 lbf bias and a
      5 lbf limit the up and down strokes are asymmetric, so the drag sum does
      not cancel. Rejected. (A 2 s window inside one half-period, with the
      bound scaled, never found the vehicle still.)
    * let FBI act on any quiet window, adapting or not. Chosen
      (``fbi_when_frozen`` in the supervisor): "once the FBI occurs, c is
      optimized by the Kalman Filter" holds whenever the filter next adapts.
      The order becomes t3 (excitation) - t4 (FBI, at the start of the
      adaptation when the preceding window was quiet, as on the reduced model,
      or on the first still window after t5, as on the six-dof plant, whose
      effective buoyancy during excitation is ~1 lbf smaller than when holding
      depth) - t5.

    While frozen, no filter follows a correction, so the supervisor passes a
    stricter bound (depth .15 instead of .5): at .5 a slow limit cycle of the
    corrupted loop (+-.15 ft on the reduced model) let FBI toggle c by +-.25
    lbf every 16 s. An FBI correction restarting adaptation for t seconds was
    tried too and is off by default: on the six-dof plant the filter then
    pulled c away from the FBI value (final c -1.60 against -1.89).

    Dead band. The average is of the *delivered* thrust that the identified
    map (:mod:`..common.thrust_map`) gives for each command, not of the
    commands: with a 1.8 lbf forward set-point error the commands of a hold
    near the dead band's edge sit partly inside it (41-64 % of the samples
    of the windows FBI accepted on the six-dof ``autonomous`` mission before
    the map existed), so their average said 0.93-1.95 lbf where the thrust
    delivered plus the deficit was 1.88-2.02 lbf. The delivered thrust is only
    as good as the map, and the map is least certain where commands cross the
    dead band, so a window is used only when every command lies on one side
    of it (all past the forward edge, or all reverse) and the delivered
    thrust spread stays under ``thrust_spread_limit``: then F = u - e_f (or
    u + e_r) exactly, and the average states -c in the same terms as the
    filter's model.

    Cost. :meth:`check` runs at every sample once the window is full, so
    the window's extremes are kept by monotonic deques (O(1) amortised per
    sample) and the regime test by the length of the run of equal regimes;
    only the average is a sum over the window, numpy's, taken over the same
    ring in the same slot order as :class:`NumpyFastBuoyancyIdentification`
    (the test oracle, the former implementation) so it is the same float:
    numpy sums pairwise, a running sum would differ in the last bits, and
    the average becomes c.

    References
    ----------
    Clauberg (1991), Section 4.1 and Figs. 4.3, 6.4, 6.12.
    """

    def __init__(self, window=80, stillness_limit=0.5, min_change=0.2,
                 thrust_spread_limit=math.inf):
        if window < 2:
            raise ValueError(f"FBI window = {window} must be >= 2 samples")
        if not (math.isfinite(stillness_limit) and stillness_limit > 0):
            raise ValueError(f"FBI stillness limit = {stillness_limit!r} must be > 0")
        if not (math.isfinite(min_change) and min_change >= 0):
            raise ValueError(f"FBI minimum change = {min_change!r} must be >= 0")
        if not thrust_spread_limit > 0:
            raise ValueError(f"FBI thrust spread limit = {thrust_spread_limit!r} must be > 0")
        self.window = int(window)
        self.stillness_limit = float(stillness_limit)
        self.min_change = float(min_change)
        self.thrust_spread_limit = float(thrust_spread_limit)
        self.index = 0
        self.filled = 0
        self.count = 0
        self.last_average = math.nan  # of the last window that passed the tests (_decide)
        self.last_stillness = math.nan
        self.last_rejection = ""  # why the last full window was not used ("" = used or quiet)
        self.last_regime = 0  # +1 / -1: the side of the dead band of the last window used
        self._allocate()

    def _allocate(self) -> None:
        # The thrust ring stays a numpy array: the average is its numpy sum
        # (class notes, "Cost"); the end rate is read from a ring of floats.
        self.thrust = np.zeros(self.window)
        self.start_rate = [0.0] * self.window
        self.pushes = 0  # samples pushed since construction: the deques' time stamps
        # (push number, value), values decreasing (highs) or increasing (lows)
        # from the oldest: the front is the extreme of the window.
        self._position_highs = deque()
        self._position_lows = deque()
        self._thrust_highs = deque()
        self._thrust_lows = deque()
        # push number of the latest NaN: a NaN in the window makes numpy's
        # max and min NaN, which the deques (ordered by comparisons) cannot say
        self._position_nan = -1
        self._thrust_nan = -1
        self._regime = 0  # the latest regime pushed
        self._regime_run = 0  # how many of the latest pushes since a clear had it

    def clear(self) -> None:
        self.index = 0
        self.filled = 0
        self._position_highs.clear()
        self._position_lows.clear()
        self._thrust_highs.clear()
        self._thrust_lows.clear()
        self._regime_run = 0

    def push(self, thrust: float, position: float, rate: float, regime: int = 1) -> None:
        """Record the thrust delivered over [N-1, N] with the state estimate at N-1.

        ``regime``: +1 the command was past the forward dead-band edge, -1
        reverse, 0 inside the dead band (or zero).
        """
        i = self.index
        self.thrust[i] = thrust
        self.start_rate[i] = rate
        self.index = i + 1 if i + 1 < self.window else 0
        if self.filled < self.window:
            self.filled += 1
        number = self.pushes
        self.pushes = number + 1
        # Each push moves the window by one sample, so at most the entry pushed
        # ``window`` samples ago leaves each deque, and only from its front. Each
        # value enters its window's monotonic deques (written out for the two
        # windows: this runs every sample).
        leaving = number - self.window
        highs, lows = self._position_highs, self._position_lows
        entry = (number, position)
        while highs and highs[-1][1] <= position:
            highs.pop()
        highs.append(entry)
        if highs[0][0] == leaving:
            highs.popleft()
        while lows and lows[-1][1] >= position:
            lows.pop()
        lows.append(entry)
        if lows[0][0] == leaving:
            lows.popleft()
        highs, lows = self._thrust_highs, self._thrust_lows
        entry = (number, thrust)
        while highs and highs[-1][1] <= thrust:
            highs.pop()
        highs.append(entry)
        if highs[0][0] == leaving:
            highs.popleft()
        while lows and lows[-1][1] >= thrust:
            lows.pop()
        lows.append(entry)
        if lows[0][0] == leaving:
            lows.popleft()
        if position != position:
            self._position_nan = number
        if thrust != thrust:
            self._thrust_nan = number
        if regime == self._regime:
            self._regime_run += 1
        else:
            self._regime = regime
            self._regime_run = 1

    def check(self, position: float, rate: float, c_estimate: float, stillness_limit=None):
        """Return the corrected c, or None. ``position``, ``rate``: state at N.

        ``stillness_limit`` overrides the constructor's bound for this check
        (the supervisor's stricter bound while the parameters are frozen).
        """
        limit = self.stillness_limit if stillness_limit is None else float(stillness_limit)
        if self.filled < self.window:
            return None
        first = self.pushes - self.window  # push number of the window's oldest sample
        if self._position_nan >= first:
            highest = lowest = math.nan
        else:
            highest = self._position_highs[0][1]
            lowest = self._position_lows[0][1]
        # max(highest, position) - min(lowest, position), written out: the builtins'
        # calls cost several times the comparison they make
        depth_range = ((position if position > highest else highest)
                       - (position if position < lowest else lowest))
        # the ring is full: the next slot is the oldest
        stillness = depth_range + abs(rate - self.start_rate[self.index])
        return self._decide(stillness, c_estimate, limit)

    def _average(self) -> float:
        # numpy's mean is its sum divided by the count, in double precision
        return float(self.thrust.sum()) / self.window

    def _spread(self) -> float:
        if self._thrust_nan >= self.pushes - self.window:
            return math.nan
        return self._thrust_highs[0][1] - self._thrust_lows[0][1]

    def _uniform_regime(self) -> int:
        """The window's regime if every sample had the same one, else 0."""
        return self._regime if self._regime_run >= self.window else 0

    def _decide(self, stillness: float, c_estimate: float, limit: float):
        """The tests after the window's statistics: the same for the fast path and the oracle.

        The average, the one sum over the window, is taken only for a window that
        passed the tests (most windows are not still): ``last_average`` is that of
        the last such window.
        """
        self.last_stillness = stillness
        if stillness >= limit:
            self.last_rejection = "not still"
            return None
        regime = self._uniform_regime()
        if regime == 0:
            self.last_rejection = "commands cross the dead band"
            return None
        if self._spread() > self.thrust_spread_limit:
            self.last_rejection = "thrust spread"
            return None
        self.last_rejection = ""
        self.last_regime = regime
        self.last_average = average = self._average()
        c_new = -average
        if abs(c_new - c_estimate) <= self.min_change:
            return None
        self.count += 1
        self.clear()
        return c_new


class NumpyFastBuoyancyIdentification(FastBuoyancyIdentification):
    """The former implementation, numpy rings reduced at every check: the test oracle.

    Same parameters and results as :class:`FastBuoyancyIdentification`
    (tests/unit/test_estimator_fbi.py compares them bit for bit over
    recorded missions); benchmarks/bench_estimator.py measures the two side
    by side.
    """

    def _allocate(self) -> None:
        self.thrust = np.zeros(self.window)
        self.regime = np.zeros(self.window, dtype=np.int8)
        self.start_position = np.zeros(self.window)
        self.start_rate = np.zeros(self.window)

    def clear(self) -> None:
        self.index = 0
        self.filled = 0

    def push(self, thrust: float, position: float, rate: float, regime: int = 1) -> None:
        i = self.index
        self.thrust[i] = thrust
        self.regime[i] = regime
        self.start_position[i] = position
        self.start_rate[i] = rate
        self.index = (i + 1) % self.window
        self.filled = min(self.filled + 1, self.window)

    def check(self, position: float, rate: float, c_estimate: float, stillness_limit=None):
        limit = self.stillness_limit if stillness_limit is None else float(stillness_limit)
        if self.filled < self.window:
            return None
        oldest = self.index  # the ring is full: the next slot is the oldest
        positions = self.start_position
        depth_range = max(float(positions.max()), position) - min(float(positions.min()), position)
        stillness = depth_range + abs(rate - self.start_rate[oldest])
        return self._decide(stillness, c_estimate, limit)

    def _average(self) -> float:
        return float(self.thrust.mean())

    def _spread(self) -> float:
        return float(self.thrust.max() - self.thrust.min())

    def _uniform_regime(self) -> int:
        regimes = self.regime
        first = int(regimes[0])
        return first if bool(np.all(regimes == first)) else 0
