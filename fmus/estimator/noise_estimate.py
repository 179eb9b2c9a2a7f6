"""A running estimate of a sensor's white-noise variance from its readings alone."""

from ..common.running_mean import RunningMean

__all__ = ["SecondDifferenceNoise"]


class SecondDifferenceNoise:
    r"""Variance of a sensor's white noise from the second difference of its readings.

    Parameters
    ----------
    sample_time : float
        T [s].
    time_constant : float
        tau [s]: the estimate is the mean of the samples so far until tau has
        passed, then a low-pass of time constant tau.
    floor : float
        Smallest variance returned (the quantization's q^2 / 12 for a sensor
        whose noise is below its A/D step).

    Notes
    -----
    With y(N) = x(N) + v(N), v white of variance sigma^2,

    .. math::

        \Delta^2 y(N) = y(N) - 2 y(N-1) + y(N-2), \qquad
        E[(\Delta^2 y)^2] = 6 \sigma^2 + E[(\Delta^2 x)^2]

    and the vehicle's own second difference, T times the change of its rate
    over one sample, stays under 0.01 ft (1e-4 ft^2, against 6 sigma^2 =
    2.4e-3 ft^2 at 0.02 ft), so v(N) = v(N-1) + max(1 / k, T / tau)
    ((Delta^2 y)^2 / 6 - v(N-1)) estimates sigma^2.
    """

    def __init__(self, sample_time: float, time_constant: float, floor: float = 0.0):
        self.T = float(sample_time)
        self.time_constant = float(time_constant)
        self.floor = float(floor)
        self.variance = self.floor
        self._mean = RunningMean(self.T, self.time_constant)
        self._previous = None
        self._before = None

    @property
    def settled(self) -> bool:
        """True once tau has passed: the estimate is the low-pass, no longer the mean of
        the first samples (which a poor start's own motion can dominate)."""
        mean = self._mean
        return mean.count * mean.low_pass_weight >= 1.0

    def observe(self, reading: float, expected_second_difference: float = 0.0) -> float:
        """Take one reading; returns the variance estimate (at least ``floor``).

        ``expected_second_difference`` [reading units] is what another sensor
        says the true value's second difference was (an accelerometer's T^2 a):
        it is taken out before the square.
        """
        if self._before is not None:
            second = reading - 2.0 * self._previous + self._before - expected_second_difference
            self.variance = max(self._mean.update(second * second / 6.0), self.floor)
        self._before, self._previous = self._previous, reading
        return self.variance
