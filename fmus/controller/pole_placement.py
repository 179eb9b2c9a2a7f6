"""Adaptive pole placement, Section 3.2.1 (eqs. 3.2.5, 3.2.6) and 6.2.1 (eq. 6.2.2).

The gains come from the characteristic polynomial of A - B K in closed form,
recomputed from the estimates at every sample. Eq. 3.2.6 as transcribed in the
thesis is wrong (it gives K1 = 595 for the identified depth model); the
correct closed form is derived in :func:`pole_placement_gains`.
"""

import math

from ..common.thrust_lag import lag_factor, mean_fraction
from .law_common import (design_is_usable, reference_feedforward, saturate, state_feedback,
                         validate_limit, validate_pole)

__all__ = ["pole_placement_gains", "lagged_pole_placement_gains", "PolePlacementLaw"]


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


def _from_roots(roots):
    """Coefficients, highest power first, of the monic polynomial with these roots."""
    coefficients = [1.0]
    for root in roots:
        coefficients = [a - root * b for a, b in zip(coefficients + [0.0], [0.0] + coefficients)]
    return coefficients


def lagged_pole_placement_gains(a1: float, b1: float, b2: float, alpha: float,
                                poles=(0.7, 0.8), lag_pole=None,
                                sample_time: float = 0.2):
    r"""Gains (K1, K2, K3) placing the poles of eq. 3.2.4 with a thruster lag in the loop.

    Parameters
    ----------
    a1, b1, b2 : float
        Parameters of eq. 3.2.4 (estimates in the adaptive law).
    alpha : float
        The lag's decay factor exp(-T / tau) over one sample, 0 < alpha < 1.
    poles : pair of float
        The closed-loop poles p1, p2 of the depth (heading) motion.
    lag_pole : float, optional
        The third pole p3; default ``alpha``, the thruster's own.
    sample_time : float
        T [s].

    Returns
    -------
    (k1, k2, k3) : tuple of float, or None
        K1 [lbf/ft], K2 [lbf s/ft], K3 [-] on x = [d, w, F]; None when the
        lagged model is uncontrollable for these estimates.

    Notes
    -----
    With the lag of :mod:`..common.thrust_lag` (F the thrust at N, F_s the
    thrust the map delivers for this sample's command, beta = beta(alpha))
    the model is x(N+1) = A x + B F_s with

    .. math::

        A = \begin{bmatrix} 1 & T & b_1\beta \\ 0 & a_1 & b_2\beta \\
            0 & 0 & \alpha \end{bmatrix}, \qquad
        B = \begin{bmatrix} b_1(1-\beta) \\ b_2(1-\beta) \\ 1-\alpha \end{bmatrix}

    and det(zI - A + B K) = D(z) + K N(z), D = (z - 1)(z - a1)(z - alpha),
    N = adj(zI - A) B. At z = 1 only N_1 is nonzero,
    N_1(1) = (1 - alpha)(b1 (1 - a1) + T b2), so

    .. math::

        K_1 = \frac{(1 - p_1)(1 - p_2)(1 - p_3)}{(1 - \alpha)(b_1 (1 - a_1) + T b_2)}

    (with p3 = alpha, the gain of :func:`pole_placement_gains`); the rest,
    Phi - D - K1 N1 = (z - 1)(q1 z + q0), is linear in K2 and K3::

        K2 b2 (1 - beta) + K3 (1 - alpha) = q1
        K2 (b2 beta (1 - alpha) - b2 (1 - beta) alpha) - K3 (1 - alpha) a1 = q0

    Placing p3 at alpha leaves the thruster as fast as it is (the law asks
    no lead of it, so the command is not amplified) and moves the two
    motion poles back to p1, p2, which the lag, ignored, would drag to a
    lightly damped pair (0.83 +- 0.30j for tau = 0.5 s on the identified
    depth model). As alpha -> 0 the gains tend to those of
    :func:`pole_placement_gains` and K3 to 0.

    References
    ----------
    Clauberg (1991), eqs. 3.2.4, 3.2.5 and Section 7.2 (the thruster
    dynamics in the plant model).

    Examples
    --------
    >>> k1, k2, k3 = lagged_pole_placement_gains(a1=0.9, b1=0.002, b2=0.02,
    ...                                          alpha=math.exp(-0.4))
    >>> round(k1, 2), round(k2, 2), round(k3, 3)
    (14.29, 21.21, 0.972)
    """
    p3 = alpha if lag_pole is None else lag_pole
    beta = mean_fraction(alpha)
    T = sample_time
    g1, g2 = b1 * beta, b2 * beta  # A's third column
    h1, h2, h3 = b1 * (1.0 - beta), b2 * (1.0 - beta), 1.0 - alpha  # B
    margin = b1 * (1.0 - a1) + T * b2
    if h3 * margin == 0.0:
        return None
    p1, p2 = poles
    k1 = (1.0 - p1) * (1.0 - p2) * (1.0 - p3) / (h3 * margin)
    desired = _from_roots((p1, p2, p3))
    open_loop = _from_roots((1.0, a1, alpha))
    # N1 = h1 (z - a1)(z - alpha) + T (h2 (z - alpha) + g2 h3) + g1 h3 (z - a1)
    n1 = [h1, -h1 * (a1 + alpha) + T * h2 + g1 * h3,
          h1 * a1 * alpha + T * (g2 * h3 - h2 * alpha) - g1 * h3 * a1]
    rest = [desired[i + 1] - open_loop[i + 1] - k1 * n1[i] for i in range(3)]  # r2 z^2 + r1 z + r0
    q1, q0 = rest[0], rest[1] + rest[0]  # divided by (z - 1)
    # [[h2, h3], [g2 h3 - h2 alpha, -h3 a1]] [K2, K3] = [q1, q0]
    m21 = g2 * h3 - h2 * alpha
    determinant = -h2 * h3 * a1 - h3 * m21
    if determinant == 0.0:
        return None
    k2 = (-q1 * h3 * a1 - h3 * q0) / determinant
    k3 = (h2 * q0 - m21 * q1) / determinant
    return k1, k2, k3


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

    With a thruster lag (``thrust_time_constant`` tau > 0 from the estimator,
    its lag model's thrust F_hat = ``thrust_lagged``), the gains are
    :func:`lagged_pole_placement_gains` and the law adds the feedback of the
    thrust state towards the thrust the law wants held, F* = u_ff (model
    following) or -c_hat (eq. 3.2.5)::

        u(N) = sat(... + K3 (F* - F_hat))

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
                desired_rate=0.0, desired_rate_next=0.0, thrust_time_constant=0.0,
                thrust_lagged=0.0):
        """Thrust u(N) [lbf] within the limit, or None when the design is degenerate.

        ``a2`` and the reference model's ``desired``, ``desired_rate``,
        ``desired_rate_next`` are used only with ``feedforward``;
        ``thrust_time_constant`` [s] and ``thrust_lagged`` [lbf] only when
        the former is > 0 (the lagged design).
        Degenerate (estimates not finite, b2 too small, uncontrollable, or a
        non-finite result): returns None and the caller applies the robust law.
        """
        if not design_is_usable(a1, b1, b2, self.sample_time, self.min_b2):
            return None
        lagged = thrust_time_constant > 0.0
        if lagged:
            gains = lagged_pole_placement_gains(
                a1, b1, b2, lag_factor(thrust_time_constant, self.sample_time), self.poles,
                sample_time=self.sample_time)
            if gains is None:
                return None
            k1, k2, k3 = gains
            self.gains = gains
        else:
            k1, k2 = pole_placement_gains(a1, b1, b2, self.poles, self.sample_time)
            self.gains = (k1, k2)
        raw = state_feedback(k1, k2, state=state, rate=rate, c=c, reference=reference,
                             wrap=self.wrap, feedforward=self.feedforward, a1=a1, a2=a2, b2=b2,
                             desired=desired, desired_rate=desired_rate,
                             desired_rate_next=desired_rate_next)
        if lagged:
            held = (reference_feedforward(a1, a2, b2, c, desired_rate, desired_rate_next)
                    if self.feedforward else -c)
            raw += k3 * (held - thrust_lagged)
        if not math.isfinite(raw):
            return None
        return saturate(raw, self.limit)
