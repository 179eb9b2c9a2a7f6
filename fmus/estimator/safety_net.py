"""Safety-net decision (Section 5.1) with hysteresis and a minimum hold."""

import math

__all__ = ["SafetyNet"]


class SafetyNet:
    """Active while the measurement is outside the envelope around the desired trajectory.

    Engages when |error| > ``limit`` (1 ft for depth, 18 deg for heading,
    Sections 5.1 and 6.2.2). Releases only when |error| < ``release_fraction``
    * limit *and* it has been active for at least ``min_hold`` samples.

    Why both: the measurement is quantized (0.05 ft, 5 % of the depth limit)
    and noisy, so a bare threshold toggles between laws on every sample while
    the vehicle sits near the envelope's edge, and each switch is a thrust
    step. Releasing at half the limit gives the adaptive law a margin of
    half the envelope before the net can engage again, ten quantization steps
    for depth. The minimum hold (1 s = 5 samples, about a fifth of the 5 s
    response time) lets the robust law actually move the vehicle before
    control is handed back, so one noisy sample cannot bounce control
    (Section 5.1 warns against limits so small that the robust controller
    pushes the vehicle through the envelope without the adaptive law ever
    acting). The error is wrapped on the heading channel (Section 6.2.1).
    """

    def __init__(self, limit, release_fraction=0.5, min_hold=5):
        if not (math.isfinite(limit) and limit > 0):
            raise ValueError(f"safety-net limit = {limit!r} must be > 0")
        if not (0.0 < release_fraction <= 1.0):
            raise ValueError(f"safety-net release fraction = {release_fraction!r} "
                             "is not in (0, 1]")
        if min_hold < 0:
            raise ValueError(f"safety-net minimum hold = {min_hold!r} must be >= 0")
        self.limit = float(limit)
        self.release_fraction = float(release_fraction)
        self.min_hold = int(min_hold)
        self.active = False
        self.held = 0
        self.engagements = 0

    def update(self, error: float) -> bool:
        magnitude = abs(error)
        if self.active:
            self.held += 1
            if self.held >= self.min_hold and magnitude < self.release_fraction * self.limit:
                self.active = False
        elif magnitude > self.limit:
            self.active = True
            self.held = 0
            self.engagements += 1
        return self.active
