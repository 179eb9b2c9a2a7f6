"""Integral action in the holds: a slow trim of the position the law sees.

The adaptive laws cancel the estimated bias c and otherwise act on the
position and rate errors; none integrates. In a hold the estimator's
parameters are frozen (Table 5.1), so whatever they miss (c, the pitch term,
the thrust map's set point) the law holds as a steady position offset,
K1 e = delta c. On the six-dof Monte Carlo vehicles the failing 1 ft holds
sat 0.016-0.017 ft (median) off the command against 0.006-0.007 ft for the
passing ones, while the state estimate itself was unbiased to 0.003 ft:
against a 0.05 ft band, that offset adds to the gauge noise's wander, the
other cause, which no trim removes.
"""

import math

from .law_common import position_error

__all__ = ["HoldIntegral", "SETTLE_TIME"]

# [s] z integrates only once the reference has been constant this long. The
# estimator's reference model (poles .7/.8) needs longer than that to bring any
# change above 0.35 ft within the 0.01 band, so in the designed loop the band
# decides alone; a host that wires desired = reference (no reference model)
# would otherwise integrate the step's whole transient into z. The first
# reference counts as settled.
SETTLE_TIME = 4.0


class HoldIntegral:
    r"""Position trim integrated while the reference model rests at the reference.

    Parameters
    ----------
    integral_time : float
        :math:`\tau_I` [s]; 0 turns the trim off (the thesis's laws).
    sample_time : float
        T [s].
    band : float
        The reference model counts as at rest when
        :math:`|r(N) - x_d(N)| \le` ``band`` (channel units): about 5 s
        after a 1 ft step for the reference model's poles .7/.8. The
        reference must also have been constant for ``SETTLE_TIME``.
    limit : float
        Bound on :math:`|z|` (channel units).
    wrap : bool
        Heading channel: differences wrapped to (-180, 180] deg.

    Notes
    -----
    The law is given :math:`\hat x(N) - z(N)` in place of the state
    estimate, with

    .. math::

        z(N) = \operatorname{clip}_{\pm z_{max}}\left(
               z(N-1) + \frac{T}{\tau_I}\,(x_d(N) - \hat x(N))\right)

    (updated with this sample's inputs before the law acts) while at rest
    and the law's previous thrust was not saturated (no wind-up), and
    :math:`z` held otherwise. A law that holds :math:`\hat x = x_d + b`
    without the trim holds :math:`\hat x = x_d + b + z`, so z converges to
    -b with time constant :math:`\tau_I` once the inner loop has settled:
    an integrator around a closed loop of unit static gain, stable for
    :math:`\tau_I` well above the loop's own time constant (about 1 s at
    poles .7/.8). Through a step's transient (and the excitation, which
    moves the reference) z is held and carried into the next hold: what the
    frozen parameters miss at one depth they mostly miss at the next.
    Restarting z at zero at every reference change was measured too and
    flew the same (319 against 318 of 400 late depth steps on 100
    ``autonomous-mc`` vehicles).

    It is the same for every law because it acts on the position the law
    sees, not on the law's gains.
    """

    def __init__(self, integral_time=0.0, sample_time=0.2, band=0.01, limit=0.2, wrap=False):
        if not (math.isfinite(integral_time) and integral_time >= 0.0):
            raise ValueError(f"hold_integral_time = {integral_time!r} must be finite and >= 0")
        if 0.0 < integral_time < sample_time:
            raise ValueError(f"hold_integral_time = {integral_time!r} must be 0 (off) or >= "
                             f"sample_time = {sample_time!r}")
        if not (math.isfinite(band) and band > 0.0):
            raise ValueError(f"hold_integral_band = {band!r} must be finite and > 0")
        if not (math.isfinite(limit) and limit > 0.0):
            raise ValueError(f"hold_integral_limit = {limit!r} must be finite and > 0")
        self.gain = sample_time / integral_time if integral_time > 0.0 else 0.0  # [-] T / tau_I
        self.band = float(band)
        self.limit = float(limit)
        self.wrap = bool(wrap)
        self.settle_samples = max(1, int(round(SETTLE_TIME / sample_time)))
        self.trim = 0.0  # z [ft] or [deg]
        self.integrating = False
        self.reference = math.nan  # the reference of the last sample
        self.constant_samples = 0  # samples since the reference last changed

    def update(self, reference: float, desired: float, state: float, free: bool) -> float:
        """Advance z with this sample's inputs; return the trim to subtract from ``state``.

        ``free``: the law's previous thrust was unsaturated and the adaptive law
        (not the robust fallback) acted, so integrating cannot wind up.
        """
        if not self.gain:
            return 0.0
        if reference == self.reference:
            self.constant_samples += 1
        elif math.isnan(self.reference):
            # the first reference is no step: the reference model starts at rest at
            # the first measurement, so the band alone decides, as at rest
            self.reference = reference
            self.constant_samples = self.settle_samples
        else:
            self.reference = reference
            self.constant_samples = 0
        # a non-finite desired fails the band (its error is not finite), so only the
        # state, which the band does not see, is checked
        self.integrating = (free and self.constant_samples >= self.settle_samples
                            and math.isfinite(state)
                            and abs(position_error(reference, desired, self.wrap)) <= self.band)
        if self.integrating:
            trim = self.trim + self.gain * position_error(desired, state, self.wrap)
            self.trim = min(self.limit, max(-self.limit, trim))
        return self.trim
