"""Protected b2 (readme "Protected b2"): b2 kept >= a share of its value at the window's start.

On the six-dof vehicle b2 dips during the first seconds after a step
and comes back by the window's end (0.059 -> 0.025 -> 0.059 on a
Monte Carlo vehicle even with the thruster map known): the heave
response to a thrust step starts slower than eq. 2.2.2's first-order
rate, through the pitch the thrust induces at speed, which the
reduced model lacks. The controller designs its gains from b2 at
every sample (K1 ~ 1 / b2), so the dip doubles the gains exactly when
the vehicle arrives at the target, and the quantized depth then
drives a limit cycle. A floor tied to the estimate the window started
from keeps each window's learning (b2 can still halve per window, so
a genuine loss of thrust is followed within a few command steps, and
rises are unbounded) without the transient collapse.

Measured, and therefore off by default: with the thrust map and the
feedforward, 3 nominal missions and 12 Monte Carlo vehicles met the
    spec on 9/12 and 26/48 late depth steps without a floor, 8/12 and
    27/48 with 0.5, 8/12 and 22/48 with 0.75. The dip partly fits the
    transient the reduced model cannot follow; a smaller Q on b2 (the
    default, CHANNEL_DEFAULTS) protects it better: 10/12 and 33/48.
"""

__all__ = ["protect_b2"]


def protect_b2(identifier, fraction: float, window_start: float, sample: int) -> bool:
    """Raise the identifier's b2 to ``fraction`` x ``window_start`` if below; True when it was.

    ``window_start`` is b2 when the adaptation window opened; ``fraction`` is
    ``b2_floor_fraction`` (0: off).
    """
    if fraction <= 0.0:
        return False
    floor = fraction * window_start
    theta = identifier.theta
    if theta[3] < floor:
        theta[3] = floor
        identifier.set_parameters(theta, sample)
        return True
    return False
