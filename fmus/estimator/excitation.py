"""Excitation added to the command (Section 5.3): a square wave of random period."""

__all__ = ["SquareWaveExcitation"]


class SquareWaveExcitation:
    """+-amplitude square wave whose period is drawn uniformly in [period_min, period_max].

    Each full period P ~ U[period_min, period_max] (numpy Generator held by the
    caller, so state pickling restores it) is spent half at +amplitude and half
    at -amplitude (rounded to whole samples, at least one each): every cycle
    has zero mean, so the excitation does not bias the vehicle's mean depth or
    heading. "The period was changed randomly within some limits based on the
    time constant of the system dynamics": 1 and 10 s for depth.
    """

    def __init__(self, amplitude, period_min, period_max, sample_time):
        if not (amplitude > 0):
            raise ValueError(f"excitation amplitude = {amplitude!r} must be > 0")
        if not (0 < period_min <= period_max):
            raise ValueError(f"excitation periods [{period_min!r}, {period_max!r}] "
                             "must satisfy 0 < min <= max")
        self.amplitude = float(amplitude)
        self.period_min = float(period_min)
        self.period_max = float(period_max)
        self.T = float(sample_time)
        self.sign = 1.0
        self.remaining = 0
        self.half_samples = 1
        self.periods_drawn = 0

    def start(self, rng) -> None:
        self.sign = 1.0
        self._draw(rng)

    def _draw(self, rng) -> None:
        period = rng.uniform(self.period_min, self.period_max)
        self.half_samples = max(1, int(round(0.5 * period / self.T)))
        self.remaining = self.half_samples
        self.periods_drawn += 1

    def next(self, rng) -> float:
        """The excitation value for this sample."""
        if self.remaining <= 0:
            if self.sign < 0:  # a cycle (+ then -) is complete: new period
                self.sign = 1.0
                self._draw(rng)
            else:
                self.sign = -1.0
                self.remaining = self.half_samples
        self.remaining -= 1
        return self.sign * self.amplitude
