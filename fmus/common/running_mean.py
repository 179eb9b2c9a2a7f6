"""The mean of the samples so far until a time constant has passed, then a low-pass."""

__all__ = ["RunningMean"]


class RunningMean:
    r"""Mean of the first samples, then a first-order low-pass of time constant tau.

    Parameters
    ----------
    sample_time : float
        T [s].
    time_constant : float
        tau [s].

    Notes
    -----
    After the k-th sample x(k),

    .. math::

        m(k) = m(k-1) + \max\left(\frac{1}{k}, \frac{T}{\tau}\right) (x(k) - m(k-1))

    which is the plain mean while k <= tau / T, so a start far from the
    steady value is forgotten as soon as the samples allow, and then follows
    slow changes with time constant tau.
    """

    def __init__(self, sample_time: float, time_constant: float):
        self.low_pass_weight = float(sample_time) / float(time_constant)
        self.count = 0
        self.mean = 0.0

    def update(self, sample: float) -> float:
        """Take one sample; returns the new mean."""
        self.count += 1
        mean_weight, weight = 1.0 / self.count, self.low_pass_weight
        # max(mean_weight, weight), written out: the builtin's call costs several times this
        weight = weight if weight > mean_weight else mean_weight
        self.mean += weight * (sample - self.mean)
        return self.mean
