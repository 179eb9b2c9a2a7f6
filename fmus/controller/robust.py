"""The fixed-gain robust law of the safety net, Section 5.1 and 6.2.2.

The thesis's robust controller fed back the raw measurement (heading) and its
derivative, not the Kalman estimates (Section 6.2.2), with gains fixed from the
a priori model, and had a steady-state error when the thrusters were
miscalibrated (no bias estimate). This law does the same: it uses only the
plant's ``measurement`` and its first difference over T, computed here, and
tracks the estimator's reference-model trajectory (``desired``,
``desired_rate``). It needs no parameter estimate, so it is also what every
adaptive law falls back to when its design is degenerate.

Gains: pole placement (:func:`.pole_placement.pole_placement_gains`) on the
channel's nominal reduced model (``DEPTH_IDENTIFIED`` or ``HEADING_NOMINAL``)
with slow poles, default .85 and .9. Because the rate is a backward difference
of the measurement, the true loop has a third state (the previous
measurement); :func:`robust_closed_loop_matrix` gives it, and the unit tests
check its eigenvalues across the uncertainty box.
"""

import math

from ..common.angles import wrap_period
from ..common.reduced_model import DEPTH_IDENTIFIED, HEADING_NOMINAL
from .law_common import all_finite, position_error, saturate, validate_limit, validate_pole
from .pole_placement import pole_placement_gains

__all__ = ["NOMINAL_MODELS", "robust_gains", "robust_closed_loop_matrix", "RobustLaw"]

# The a priori model of each channel the robust gains are designed for.
NOMINAL_MODELS = {"depth": DEPTH_IDENTIFIED, "heading": HEADING_NOMINAL}


def robust_gains(nominal, poles=(0.85, 0.9), sample_time=0.2) -> tuple:
    """Fixed gains (kp, kd) for a nominal :class:`ReducedParameters`.

    Pole placement of the nominal (a1, b1, b2) at ``poles``, treating the
    measured first difference as the rate. Depth (a1 = .9, b1 = .002,
    b2 = .02): kp = 3.571 lbf/ft, kd = 7.143 lbf s/ft. Heading
    (HEADING_NOMINAL): kp = .03049 lbf/deg, kd = .08028 lbf s/deg.
    """
    return pole_placement_gains(nominal.a1, nominal.b1, nominal.b2, poles, sample_time)


def robust_closed_loop_matrix(a1, b1, b2, kp, kd, sample_time=0.2):
    """Closed loop of the robust law on the linear part of eq. 3.2.4 (noise-free).

    State [d(N), w(N), d(N-1)], regulation to zero:
    u(N) = -kp d(N) - kd (d(N) - d(N-1)) / T. Returns a 3x3 nested list.
    """
    k_position = kp + kd / sample_time
    k_previous = -kd / sample_time
    return [[1.0 - b1 * k_position, sample_time, -b1 * k_previous],
            [-b2 * k_position, a1, -b2 * k_previous],
            [1.0, 0.0, 0.0]]


class RobustLaw:
    """Fixed-gain law on the measured output and its first difference.

    Parameters
    ----------
    kp : float
        Position gain [lbf/ft] (heading: lbf/deg), > 0.
    kd : float
        Rate gain [lbf s/ft] (heading: lbf s/deg), >= 0.
    sample_time : float
        T [s].
    limit : float
        Output limit [lbf], default 5.
    wrap : bool
        Heading: wrap errors and differences to (-180, 180] deg.

    Notes
    -----
    .. math::

        \\dot y(N) = \\frac{y(N) - y(N-1)}{T}, \\qquad
        u(N) = \\operatorname{sat}_{\\pm L}\\left(k_p (y_d(N) - y(N))
               + k_d (\\dot y_d(N) - \\dot y(N))\\right)

    with y the plant's measurement and y_d, y_d' the reference-model
    trajectory. There is no bias term (the thesis's law), so a thrust bias c
    leaves a steady-state error -c / kp (.14 ft for the identified depth
    c = -.5 lbf). ``bias`` subtracts a bias estimate from the result
    (:meth:`control`), which removes that error when the estimate is right.

    Why the controllers pass the estimator's c by default: the safety net
    releases only below half its envelope (9 deg on heading), and a
    steady-state error above that keeps it engaged for good. On Monte Carlo
    vehicles with a 0.7-0.9 lbf starboard deficit the robust heading law
    held a 30 deg error (hc 0.92 lbf over kp 0.0305 lbf/deg) for the rest of
    the mission after one turn lagged out of the envelope. c is the
    estimate the supervisor keeps best (FBI, Section 4.1) and needs no
    design, so cancelling it keeps the fallback fixed-gain.
    On the first sample (no previous measurement) the rate is taken as 0.
    A non-finite measurement or target gives 0 thrust and leaves the memory
    unchanged (the FMU rejects such inputs before they get here); so does a
    result that is not a number (inf - inf from inputs near the float limit).

    References
    ----------
    Clauberg (1991), Sections 5.1, 6.2.2 (Table 6.1 discussion).
    """

    def __init__(self, kp, kd, sample_time=0.2, limit=5.0, wrap=False):
        if not (math.isfinite(kp) and kp > 0.0):
            raise ValueError(f"robust kp = {kp!r} must be finite and > 0")
        if not (math.isfinite(kd) and kd >= 0.0):
            raise ValueError(f"robust kd = {kd!r} must be finite and >= 0")
        if not (math.isfinite(sample_time) and sample_time > 0.0):
            raise ValueError(f"sample_time = {sample_time!r} must be finite and > 0")
        self.kp, self.kd = float(kp), float(kd)
        self.sample_time = float(sample_time)
        self.limit = validate_limit("thrust_limit", limit)
        self.wrap = bool(wrap)
        self.previous_measurement = math.nan  # y(N-1); NaN until the first sample
        self.measured_rate = 0.0

    @classmethod
    def for_channel(cls, channel, poles=(0.85, 0.9), sample_time=0.2, limit=5.0):
        """The law designed for a channel's nominal model ("depth" or "heading")."""
        if channel not in NOMINAL_MODELS:
            raise ValueError(f"channel = {channel!r} is not one of {sorted(NOMINAL_MODELS)}")
        poles = (validate_pole("robust_pole_1", poles[0]),
                 validate_pole("robust_pole_2", poles[1]))
        kp, kd = robust_gains(NOMINAL_MODELS[channel], poles, sample_time)
        return cls(kp, kd, sample_time, limit, wrap=(channel == "heading"))

    def observe(self, measurement, elapsed_samples=1):
        """Update the first difference with this sample's measurement; return it.

        Every controller calls this at every sample, whichever law it applies,
        so the difference is current the moment the safety net switches here.
        ``elapsed_samples`` is the number of periods T since the previous call
        (more than 1 only when a host steps by more than T).
        """
        if not math.isfinite(measurement):
            return self.measured_rate
        if math.isfinite(self.previous_measurement):
            change = measurement - self.previous_measurement
            if self.wrap:
                change = wrap_period(change, 360.0)  # wrap_deg's, one call fewer
            self.measured_rate = change / (self.sample_time * elapsed_samples)
        self.previous_measurement = measurement
        return self.measured_rate

    def control(self, measurement, desired, desired_rate, bias=0.0):
        """Thrust u(N) [lbf] within the limit; call :meth:`observe` first this sample.

        ``bias``: an estimate of c to cancel (-c is added); a non-finite one
        is ignored.
        """
        return self.control_state(measurement, self.measured_rate, desired, desired_rate, bias)

    def control_state(self, position, rate, desired, desired_rate, bias=0.0):
        """The same fixed gains on a given position and rate (e.g. the estimator's).

        .. math:: u(N) = \\operatorname{sat}_{\\pm L}\\left(k_p (y_d - \\hat x)
                  + k_d (\\dot y_d - \\hat w) - \\hat c\\right)

        With the estimator's state, rate and c this is a fixed PD on the
        adaptive loop's own estimates: the baseline every adaptive law must beat.
        """
        if not all_finite(position, rate, desired, desired_rate):
            return 0.0
        raw = (self.kp * position_error(desired, position, self.wrap)
               + self.kd * (desired_rate - rate))
        if math.isfinite(bias):
            raw -= bias
        if math.isnan(raw):  # inf - inf from inputs near the float limit: no thrust
            return 0.0
        return saturate(raw, self.limit)
