"""Adaptive discrete sliding mode with a boundary layer, Section 3.2.3 (eq. 3.2.24).

The sliding variable is s = lambda (d - d_d) + (w - w_d); the control drives
s(N+1) = mu s(N) - eta sat(s(N) / Phi) for the estimated model, so inside the
boundary layer |s| < Phi the s dynamics have the pole mu - eta / Phi (eq.
3.2.18; .9 - .1/.5 = .7 with the thesis's constants) and on the surface s = 0
the position error decays with the pole 1 - lambda T (.8 for lambda = 1).
The desired state x_d(N+1) comes from the estimator's reference model
(``desired_next``, ``desired_rate_next``).
"""

import math

from ..common.reduced_model import reduced_model_step
from .law_common import all_finite, position_error, saturate, validate_limit

__all__ = ["SlidingModeLaw", "boundary_layer_pole", "sat"]


def sat(value: float) -> float:
    """The saturation function of Fig. 3.3: value clipped to [-1, 1]."""
    return saturate(value, 1.0)


def boundary_layer_pole(mu: float, eta: float, phi: float) -> float:
    """The pole of the s dynamics inside the boundary layer, mu - eta / Phi (eq. 3.2.18).

    Examples
    --------
    The thesis's constants mu = .9, eta = .1, Phi = .5 give the pole .7 that pole
    placement also uses:

    >>> from seasquirt_fmus.controller.sliding_mode import boundary_layer_pole
    >>> round(boundary_layer_pole(mu=0.9, eta=0.1, phi=0.5), 12)
    0.7
    """
    return mu - eta / phi


class SlidingModeLaw:
    """Adaptive sliding-mode law of eq. 3.2.24.

    Parameters
    ----------
    lambda_slope : float
        Sliding-surface slope lambda [1/s], default 1 (surface pole 1 - lambda T
        = .8); 0 < lambda T < 2.
    mu : float
        Contraction of s per sample, default .9; 0 < mu < 1 (eq. 3.2.15).
    eta : float
        Reaching gain [ft/s] (heading: deg/s), default .1; >= 0.
    phi : float
        Boundary-layer thickness [ft/s] (heading: deg/s), default .5; > 0,
        and |mu - eta/phi| < 1 (stable s dynamics, eq. 3.2.18).
    include_b1 : bool
        False (default, the thesis): b1 is neglected and absorbed in eta, as
        eq. 3.2.24 does. True: the position row's b1 (u + c) term is kept,
        so the law divides by b2 + lambda b1 and the s dynamics of the
        estimated model are exact.
    sample_time, limit, min_b2, wrap
        As for :class:`.pole_placement.PolePlacementLaw`.

    Notes
    -----
    With :math:`\\tilde d = \\hat d - d_d`, :math:`\\tilde w = \\hat w - w_d`,
    :math:`s(N) = \\lambda \\tilde d(N) + \\tilde w(N)` and
    :math:`f = a_1 \\hat w + a_2 \\hat w |\\hat w| + b_2 \\hat c`, eq. 3.2.24 reads

    .. math::

        T_v(N) = \\frac{1}{b_2}\\Big\\{\\mu s(N) - \\eta\\,\\mathrm{sat}(s(N)/\\Phi)
                 - \\lambda(\\hat d + T \\hat w - d_d(N+1)) - f + w_d(N+1)\\Big\\}

    (the thesis's :math:`e^T A' x(N)` is :math:`e'^T A' x(N) = \\lambda(d + T w)`,
    and :math:`e^T x_d(N+1) = \\lambda d_d(N+1) + w_d(N+1)`). With
    ``include_b1`` the divisor is :math:`b_2 + \\lambda b_1` and
    :math:`\\lambda b_1 \\hat c` joins f. The result is limited to +-L.

    Degenerate estimates (not finite, or divisor below ``min_b2``) return None:
    the caller applies the robust law for that sample.

    References
    ----------
    Clauberg (1991), eqs. 3.2.10-3.2.24, Section 3.2.3.

    Examples
    --------
    On the desired trajectory at rest (s = 0) the law only cancels the estimated
    buoyancy, u = -c; a desired trajectory that moves on asks for more thrust:

    >>> from seasquirt_fmus.controller.sliding_mode import SlidingModeLaw
    >>> law = SlidingModeLaw()
    >>> estimates = dict(b1=0.002, a1=0.9, a2=-0.2, b2=0.02, c=-0.5)
    >>> round(law.control(5.0, 0.0, **estimates, desired=5.0, desired_rate=0.0,
    ...                   desired_next=5.0, desired_rate_next=0.0), 12)
    0.5
    >>> law.control(5.0, 0.0, **estimates, desired=5.0, desired_rate=0.0,
    ...             desired_next=5.1, desired_rate_next=0.1)
    5.0
    """

    def __init__(self, lambda_slope=1.0, mu=0.9, eta=0.1, phi=0.5, include_b1=False,
                 sample_time=0.2, limit=5.0, min_b2=2e-3, wrap=False):
        if not (math.isfinite(sample_time) and sample_time > 0.0):
            raise ValueError(f"sample_time = {sample_time!r} must be finite and > 0")
        if not (math.isfinite(lambda_slope) and 0.0 < lambda_slope * sample_time < 2.0):
            raise ValueError(f"lambda_slope = {lambda_slope!r} must satisfy "
                             f"0 < lambda_slope * sample_time < 2 (stable surface)")
        if not (math.isfinite(mu) and 0.0 < mu < 1.0):
            raise ValueError(f"mu = {mu!r} must satisfy 0 < mu < 1")
        if not (math.isfinite(eta) and eta >= 0.0):
            raise ValueError(f"eta = {eta!r} must be finite and >= 0")
        if not (math.isfinite(phi) and phi > 0.0):
            raise ValueError(f"phi = {phi!r} must be finite and > 0")
        if not abs(boundary_layer_pole(mu, eta, phi)) < 1.0:
            raise ValueError(f"eta = {eta!r}, phi = {phi!r}: the boundary-layer pole "
                             f"mu - eta/phi = {mu - eta / phi!r} must lie in (-1, 1)")
        self.lambda_slope = float(lambda_slope)
        self.mu, self.eta, self.phi = float(mu), float(eta), float(phi)
        self.include_b1 = bool(include_b1)
        self.sample_time = float(sample_time)
        self.limit = validate_limit("thrust_limit", limit)
        self.min_b2 = float(min_b2)
        self.wrap = bool(wrap)
        self.sliding_variable = 0.0  # s(N) of the last sample, for logging

    def control(self, state, rate, b1, a1, a2, b2, c, desired, desired_rate,
                desired_next, desired_rate_next):
        """Thrust u(N) [lbf] within the limit, or None when the estimates are degenerate."""
        if not all_finite(state, rate, b1, a1, a2, b2, c, desired, desired_rate,
                          desired_next, desired_rate_next):
            return None
        lam = self.lambda_slope
        effectiveness = b2 + lam * b1 if self.include_b1 else b2
        if not effectiveness >= self.min_b2:
            return None
        s = lam * -position_error(desired, state, self.wrap) + (rate - desired_rate)
        self.sliding_variable = s
        predicted_position = state + self.sample_time * rate
        position_term = lam * -position_error(desired_next, predicted_position, self.wrap)
        # w(N+1) of eq. 2.2.2 with u = 0 (common/reduced_model.py)
        _, drift, _ = reduced_model_step(0.0, rate, c, b1=0.0, a1=a1, a2=a2, b2=b2,
                                         sample_time=self.sample_time)
        if self.include_b1:
            drift += lam * b1 * c
        raw = (self.mu * s - self.eta * sat(s / self.phi) - position_term - drift
               + desired_rate_next) / effectiveness
        if not math.isfinite(raw):
            return None
        return saturate(raw, self.limit)
