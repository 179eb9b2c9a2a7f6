"""Reference model: the desired trajectory, second order, poles .7 and .8, unit DC gain."""

import math

from ..common.angles import wrap_period

__all__ = ["ReferenceModel"]


class ReferenceModel:
    """Desired position and rate driven by the reference (command plus excitation).

    Notes
    -----
    The model has the structure of the vehicle model (position integrates the
    rate) so that ``desired_rate`` is exactly the desired position's rate::

        d_d(N+1) = d_d(N) + T w_d(N)
        w_d(N+1) = alpha w_d(N) + beta (r(N) - d_d(N))

    Its characteristic polynomial z^2 - (1 + alpha) z + alpha + T beta equals
    (z - p1)(z - p2) for alpha = p1 + p2 - 1, beta = (p1 p2 - alpha) / T
    (poles .7, .8: alpha = .5, beta = .3 1/s); at rest w_d = 0 and d_d = r,
    so the DC gain is one. These are the poles of the pole-placement design
    (Section 3.2.1), so the desired trajectory is what the adaptive loop
    achieves with correct parameters.

    Heading: the model runs unwrapped and is driven by d_d + wrap(r - d_d), so
    the desired trajectory turns the short way; outputs are wrapped by the
    caller.

    References
    ----------
    Clauberg (1991), Section 3.2 and Fig. 5.1 (desired trajectory).
    """

    def __init__(self, pole1=0.7, pole2=0.8, sample_time=0.2, wrap_period=0.0):
        for name, pole in (("pole1", pole1), ("pole2", pole2)):
            if not (math.isfinite(pole) and 0.0 <= pole < 1.0):
                raise ValueError(f"reference model {name} = {pole!r} is not in [0, 1)")
        self.T = float(sample_time)
        self.alpha = pole1 + pole2 - 1.0
        self.beta = (pole1 * pole2 - self.alpha) / self.T
        self.wrap_period = float(wrap_period)
        self.position = 0.0
        self.rate = 0.0
        self.next_position = 0.0
        self.next_rate = 0.0

    def _local(self, reference: float) -> float:
        if not self.wrap_period:
            return reference
        return self.position + wrap_period(reference - self.position, self.wrap_period)

    def reset(self, position: float, reference: float) -> None:
        """Start at rest at ``position``; compute N+1 from ``reference`` = r(0)."""
        self.position = float(position)
        self.rate = 0.0
        self._look_ahead(reference)

    def _look_ahead(self, reference: float) -> None:
        r = self._local(reference)
        self.next_position = self.position + self.T * self.rate
        self.next_rate = self.alpha * self.rate + self.beta * (r - self.position)

    def advance(self, reference: float) -> None:
        """Move to sample N (the look-ahead made at N-1 with r(N-1)), then look ahead with r(N)."""
        # _look_ahead and _local written out: this runs every sample
        position = self.position = self.next_position
        rate = self.rate = self.next_rate
        if self.wrap_period:
            reference = position + wrap_period(reference - position, self.wrap_period)
        self.next_position = position + self.T * rate
        self.next_rate = self.alpha * rate + self.beta * (reference - position)
