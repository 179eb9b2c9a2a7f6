"""The thruster lag identified on line: output error over a bank of candidate time constants.

Why not in the EKF: with alpha = exp(-T / tau) appended to its state (tried:
the Jacobian of :mod:`..common.thrust_lag`), the filter moved tau from a
0.2 s start to 0.36 s in 480 s on the nominal mission, truth 0.5 s. Its R
is the thesis's design weight of 10 ft^2, 25 000 times the gauge's
variance, so a parameter whose effect on the depth is a few hundredths of a
foot per thrust change learns only as fast as its random walk lets it
wander. A lag is instead plain in a few seconds of depth after a thrust
change, so it is fitted there, with the EKF's other parameters.
"""

import math

from ..common.angles import wrap_period
from ..common.reduced_model import reduced_model_step
from ..common.thrust_lag import LAG_TIME_CONSTANT_RANGE, lag_factor, mean_fraction

__all__ = ["ThrustLagIdentifier"]


class ThrustLagIdentifier:
    """Least output error of the depth (heading) after thrust changes, over candidate lags.

    Parameters
    ----------
    initial_time_constant : float
        tau [s] held until the first informative windows, within
        :data:`..common.thrust_lag.LAG_TIME_CONSTANT_RANGE`.
    sample_time : float
        T [s].
    window : int
        Samples per window (default 15: 3 s, about the depth loop's rise).
    memory : float
        Time constant [s] of the forgetting of old windows' costs.
    min_thrust_change : float
        A window counts only when the thrust the map delivers moved by more
        than this [lbf] inside it or against its start: with a steady thrust
        every candidate predicts the same.
    min_windows : int
        Informative windows before the fit replaces ``initial_time_constant``.
    candidates : int
        Candidate time constants, log-spaced over the range.
    wrap_period : float
        360 on the heading channel: the output error is wrapped.
    error_floor : float
        The rms output error [unit of y] below which a window's fit is not
        believed better (about the gauge's noise and A/D step).

    Attributes
    ----------
    time_constant : float
        The identified tau [s].
    cost : list of float
        Each candidate's discounted sum of the windows' log squared output errors.
    windows : int
        Informative windows seen.
    taus : list of float
        The candidates [s].

    Notes
    -----
    Every candidate i carries its own lagged thrust F_i (alpha_i, beta_i of
    :mod:`..common.thrust_lag`). At the start of a window the EKF's
    posterior (d, w) is taken; at its end each candidate is simulated over
    the window from that state and its own F_i with eq. 2.2.2 on the EKF's
    current (b1, a1, a2, b2, c), the delivered thrusts F_s and the known
    position inputs (the pitch term)::

        m = F_s + beta_i (F_i - F_s),  (d, w) <- eq. 2.2.2 (m + c),
        F_i <- F_s + alpha_i (F_i - F_s)
        J_i = sum_k (y_k - d_k)^2

    and, for an informative window, the costs are discounted by
    exp(-W T / memory) and log(J_i + W e^2) added (e the error floor). The
    log is the likelihood of a window whose error variance is unknown: a
    window the model fits badly for every lag (early, while the other
    parameters are still being learned) moves all candidates alike instead of
    outweighing the windows that tell the lags apart. The estimate is the minimum of the costs
    over log tau, refined by the parabola through it and its neighbours.
    This is the thesis's output-error method (Section 3.1.3) on one
    parameter, evaluated on a grid instead of by gradient, so it has no step
    size to tune and cannot be trapped by the strong curvature near tau = 0.

    References
    ----------
    Clauberg (1991), Sections 3.1.3 (output error) and 7.2 (thruster dynamics
    in the model).
    """

    def __init__(self, initial_time_constant: float, sample_time: float, *, window: int = 15,
                 memory: float = 300.0, min_thrust_change: float = 0.3, min_windows: int = 3,
                 candidates: int = 25, wrap_period: float = 0.0, error_floor: float = 0.01):
        low, high = LAG_TIME_CONSTANT_RANGE
        if not (math.isfinite(initial_time_constant) and low <= initial_time_constant <= high):
            raise ValueError(f"initial time constant = {initial_time_constant!r} s is outside "
                             f"{low:g}-{high:g} s")
        if window < 2 or candidates < 3:
            raise ValueError(f"window = {window!r} must be >= 2 and candidates = "
                             f"{candidates!r} >= 3")
        if not (math.isfinite(memory) and memory > 0.0):
            raise ValueError(f"memory = {memory!r} s must be finite and > 0")
        self.T = float(sample_time)
        self.window = int(window)
        self.discount = math.exp(-self.window * self.T / memory)
        self.min_thrust_change = float(min_thrust_change)
        self.min_windows = int(min_windows)
        self.wrap_period = float(wrap_period)
        self._floor = self.window * error_floor * error_floor
        step = math.log(high / low) / (candidates - 1)
        # clipped: exp(log) round-off put the last candidate a hair above the range
        self.taus = [min(max(low * math.exp(i * step), low), high) for i in range(candidates)]
        self._alphas = [lag_factor(tau, self.T) for tau in self.taus]
        self._betas = [mean_fraction(alpha) for alpha in self._alphas]
        self.time_constant = float(initial_time_constant)
        self.cost = [0.0] * candidates
        self.windows = 0
        self._lagged = [0.0] * candidates  # each candidate's thrust now [lbf]
        self._start = None  # (d, w, candidates' thrusts) at the window's start
        self._samples = []  # (delivered thrust, position input, measurement) in the window

    def push(self, delivered: float, position_input: float, measurement: float,
             parameters, posterior) -> bool:
        """One sample: the interval's delivered thrust and pitch move, then y(N) and the EKF's
        (b1, a1, a2, b2, c) and posterior (d, w) at N. Returns True when tau changed."""
        alphas = self._alphas
        lagged = self._lagged
        for i, alpha in enumerate(alphas):
            lagged[i] = delivered + alpha * (lagged[i] - delivered)
        if self._start is None:
            self._start = (posterior[0], posterior[1], lagged[:])
            return False
        self._samples.append((delivered, position_input, measurement))
        if len(self._samples) < self.window:
            return False
        start, samples = self._start, self._samples
        self._start = (posterior[0], posterior[1], lagged[:])
        self._samples = []
        thrusts = [s[0] for s in samples]
        first = start[2]
        spread = max(max(thrusts), max(first)) - min(min(thrusts), min(first))
        if spread <= self.min_thrust_change:
            return False
        b1, a1, a2, b2, c = parameters
        for i, (alpha, beta) in enumerate(zip(alphas, self._betas)):
            d, w, thrust = start[0], start[1], first[i]
            cost = 0.0
            for delivered_k, position_input_k, measurement_k in samples:
                mean = delivered_k + beta * (thrust - delivered_k)
                d, w, _ = reduced_model_step(d, w, mean + c, b1=b1, a1=a1, a2=a2, b2=b2,
                                             sample_time=self.T)
                d += position_input_k
                thrust = delivered_k + alpha * (thrust - delivered_k)
                error = measurement_k - d
                if self.wrap_period:
                    error = wrap_period(error, self.wrap_period)
                cost += error * error
            self.cost[i] = self.discount * self.cost[i] + math.log(cost + self._floor)
        self.windows += 1
        if self.windows < self.min_windows:
            return False
        previous = self.time_constant
        self.time_constant = self._minimum()
        return self.time_constant != previous

    def _minimum(self) -> float:
        """The cost's minimum over log tau: the best candidate, refined by a parabola."""
        cost = self.cost
        best = min(range(len(cost)), key=cost.__getitem__)
        if 0 < best < len(cost) - 1:
            left, middle, right = cost[best - 1], cost[best], cost[best + 1]
            curvature = left - 2.0 * middle + right
            if curvature > 0.0:
                shift = 0.5 * (left - right) / curvature  # in grid steps, within +-0.5
                step = math.log(self.taus[1] / self.taus[0])
                return self.taus[best] * math.exp(shift * step)
        return self.taus[best]
