"""Adaptive pole placement, Section 3.2.1 (eqs. 3.2.5, 3.2.6) and 6.2.1 (eq. 6.2.2).

The gains come from the characteristic polynomial of A - B K in closed form,
recomputed from the estimates at every sample. Eq. 3.2.6 as transcribed in the
thesis is wrong (it gives K1 = 595 for the identified depth model); the
correct closed form is derived in :func:`pole_placement_gains`.
"""

import math

from .law_common import (design_is_usable, saturate, state_feedback, validate_limit,
                         validate_pole)

__all__ = ["pole_placement_gains", "PolePlacementLaw"]


def pole_placement_gains(a1: float, b1: float, b2: float, poles=(0.7, 0.8),
                         sample_time: float = 0.2) -> tuple:
    """State-feedback gains (K1, K2) placing the eigenvalues of A - B K at ``poles``.

    Parameters
    ----------
    a1, b1, b2 : float
        Parameters of eq. 3.2.4 (estimates in the adaptive law).
    poles : pair of float
        Desired closed-loop poles p1, p2 (real).
    sample_time : float
        T [s].

    Returns
    -------
    (k1, k2) : tuple of float
        K1 [lbf/ft] (heading: lbf/deg), K2 [lbf s/ft] (heading: lbf s/deg).

    Raises
    ------
    ZeroDivisionError
        When (A, B) is uncontrollable (b2 = 0 or b1 (1 - a1) + T b2 = 0);
        :class:`PolePlacementLaw` checks this before calling.

    Notes
    -----
    With :math:`A = \\begin{bmatrix} 1 & T \\\\ 0 & a_1 \\end{bmatrix}`,
    :math:`B = [b_1, b_2]^T`, :math:`K = [K_1, K_2]`,

    .. math::

        \\operatorname{tr}(A - BK) = 1 + a_1 - b_1 K_1 - b_2 K_2 = p_1 + p_2

        \\det(A - BK) = a_1 - b_2 K_2 + (T b_2 - a_1 b_1) K_1 = p_1 p_2

    Adding the two equations eliminates :math:`K_2`:

    .. math::

        K_1 = \\frac{(1 - p_1)(1 - p_2)}{b_1 (1 - a_1) + T b_2}, \\qquad
        K_2 = \\frac{1 + a_1 - p_1 - p_2 - b_1 K_1}{b_2}

    For a1 = .9, b1 = .002, b2 = .02, T = .2 and poles .7, .8 this gives
    K1 = 14.29 lbf/ft, K2 = 18.57 lbf s/ft. The denominator of K1 is the
    controllability margin (the determinant of [B, AB] is -b2 times it); the
    thesis's "det A" of eq. 3.2.6 is that same determinant, but its numerators
    are garbled.

    References
    ----------
    Clauberg (1991), eqs. 3.2.4, 3.2.5, 3.2.6 (corrected), 6.2.2.

    Examples
    --------
    The identified depth model of Section 3.2 with the poles .7 and .8:

    >>> from seasquirt_fmus.controller.pole_placement import pole_placement_gains
    >>> k1, k2 = pole_placement_gains(a1=0.9, b1=0.002, b2=0.02)
    >>> round(k1, 2), round(k2, 2)
    (14.29, 18.57)

    The closed loop A - B K has exactly the requested eigenvalues:

    >>> import numpy as np
    >>> A = np.array([[1.0, 0.2], [0.0, 0.9]])
    >>> B = np.array([[0.002], [0.02]])
    >>> sorted(np.linalg.eigvals(A - B @ [[k1, k2]]).real.round(12).tolist())
    [0.7, 0.8]
    """
    p1, p2 = poles
    pole_sum = p1 + p2
    pole_product = p1 * p2
    margin = b1 * (1.0 - a1) + sample_time * b2
    k1 = (1.0 - pole_sum + pole_product) / margin
    k2 = (1.0 + a1 - pole_sum - b1 * k1) / b2
    return k1, k2


class PolePlacementLaw:
    """Adaptive pole-placement law of eq. 3.2.5 (depth) and 6.2.2 (heading).

    Parameters
    ----------
    poles : pair of float
        Closed-loop poles, default (.7, .8) (Section 3.2.1); |p| < 1.
    sample_time : float
        T [s], default .2.
    limit : float
        Output limit [lbf], default 5 (Section 3.2.1).
    min_b2 : float
        Smallest b2 estimate trusted for a design (see
        :func:`.law_common.design_is_usable`); the default .002 ft/s/lbf is
        10 % of the identified depth b2. The FMUs set it per channel from
        ``min_b2_fraction``.
    wrap : bool
        Heading channel: wrap the position error to (-180, 180] deg.
    feedforward : bool
        True: follow the reference model (model-following form below);
        False: eq. 3.2.5 as the thesis writes it.

    Notes
    -----
    Eq. 3.2.5 (``feedforward=False``):

    .. math::

        u(N) = \\operatorname{sat}_{\\pm L}\\left(K_1 (\\mathrm{ref}(N) - \\hat d(N))
               - K_2 \\hat w(N) - \\hat c\\right)

    with K from :func:`pole_placement_gains` on the current estimates. The
    -c_hat term cancels the thrust bias of eq. 3.2.4, so with correct
    estimates the steady-state error is zero and the linear closed loop has
    exactly the requested poles.

    Model following (``feedforward=True``), with the reference model's
    trajectory d_d, w_d and :func:`.law_common.reference_feedforward`:

    .. math::

        u(N) = \\operatorname{sat}_{\\pm L}\\left(u_{ff}(N)
               + K_1 (d_d(N) - \\hat d(N)) + K_2 (w_d(N) - \\hat w(N))\\right)

    The same gains now place the poles of the tracking error; at rest at
    the target both forms give the same thrust.

    References
    ----------
    Clauberg (1991), eqs. 3.2.5, 6.2.2, Section 3.2.1.
    """

    def __init__(self, poles=(0.7, 0.8), sample_time=0.2, limit=5.0, min_b2=2e-3,
                 wrap=False, feedforward=False):
        self.poles = (validate_pole("pole_1", poles[0]), validate_pole("pole_2", poles[1]))
        if not (math.isfinite(sample_time) and sample_time > 0.0):
            raise ValueError(f"sample_time = {sample_time!r} must be finite and > 0")
        self.sample_time = float(sample_time)
        self.limit = validate_limit("thrust_limit", limit)
        self.min_b2 = float(min_b2)
        self.wrap = bool(wrap)
        self.feedforward = bool(feedforward)
        self.gains = (math.nan, math.nan)  # last design, for logging

    def control(self, state, rate, b1, a1, b2, c, reference, *, a2=0.0, desired=0.0,
                desired_rate=0.0, desired_rate_next=0.0):
        """Thrust u(N) [lbf] within the limit, or None when the design is degenerate.

        ``a2`` and the reference model's ``desired``, ``desired_rate``,
        ``desired_rate_next`` are used only with ``feedforward``.
        Degenerate (estimates not finite, b2 too small, uncontrollable, or a
        non-finite result): returns None and the caller applies the robust law.
        """
        if not design_is_usable(a1, b1, b2, self.sample_time, self.min_b2):
            return None
        k1, k2 = pole_placement_gains(a1, b1, b2, self.poles, self.sample_time)
        self.gains = (k1, k2)
        raw = state_feedback(k1, k2, state=state, rate=rate, c=c, reference=reference,
                             wrap=self.wrap, feedforward=self.feedforward, a1=a1, a2=a2, b2=b2,
                             desired=desired, desired_rate=desired_rate,
                             desired_rate_next=desired_rate_next)
        if not math.isfinite(raw):
            return None
        return saturate(raw, self.limit)
